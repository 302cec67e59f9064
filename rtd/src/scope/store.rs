//! What the scope keeps between two reads: the last `window` of buckets, the newest events,
//! the latency histogram and the counters. Every bucket and event gets the next serial number;
//! a reader's cursor is the highest serial it has seen.

use super::envelope::Bucket;
use super::traces::TraceMeta;
use crate::telemetry::bins::{EDGES_US, bin_of};
use std::collections::VecDeque;

/// One bin of the loop's wake-up latency histogram, µs.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HistBin {
    pub lo: f64,
    /// The last bin (from 1 ms on) ends at the largest latency seen.
    pub hi: f64,
    pub count: u64,
}

/// A state change, fault or command answer.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScopeEvent {
    /// Controller time of the event (its telemetry seq × the period), s.
    pub t: f64,
    /// `state_changed`, `fault`, `overrun`, `command_rejected`, `command_accepted`,
    /// `command_dropped`, `info` (as in rtd-log's events file), or `scope` (the scope's own:
    /// a new run).
    pub kind: String,
    pub text: String,
}

/// What [`super::Scope::frame_since`] returns.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScopeFrame {
    /// The serial of the newest bucket or event: pass it to the next call.
    pub cursor: u64,
    pub rig: String,
    /// The loop's state from the newest sample (`absent` before the first).
    pub state: String,
    pub signals: Vec<TraceMeta>,
    pub buckets: Vec<Bucket>,
    pub latency_us: Vec<HistBin>,
    pub events: Vec<ScopeEvent>,
    /// Samples received since attaching.
    pub samples_seen: u64,
    /// Samples lost (gaps in seq within a run) since attaching.
    pub samples_lost: u64,
}

/// Events kept for readers (the newest).
pub const EVENTS_KEPT: usize = 1000;

#[derive(Debug, Clone)]
pub struct Store {
    rig: String,
    serial: u64,
    max_buckets: usize,
    pub state: String,
    pub signals: Vec<TraceMeta>,
    buckets: VecDeque<(u64, Bucket)>,
    events: VecDeque<(u64, ScopeEvent)>,
    latency: [u64; EDGES_US.len() + 1],
    latency_max_ns: i64,
    pub samples_seen: u64,
    pub samples_lost: u64,
}

impl Store {
    pub fn new(rig: &str, max_buckets: usize) -> Self {
        Store {
            rig: rig.to_string(),
            serial: 0,
            max_buckets: max_buckets.max(1),
            state: super::ABSENT.to_string(),
            signals: Vec::new(),
            buckets: VecDeque::new(),
            events: VecDeque::new(),
            latency: [0; EDGES_US.len() + 1],
            latency_max_ns: 0,
            samples_seen: 0,
            samples_lost: 0,
        }
    }

    pub fn bucket(&mut self, b: Bucket) {
        self.serial += 1;
        self.buckets.push_back((self.serial, b));
        while self.buckets.len() > self.max_buckets {
            self.buckets.pop_front();
        }
    }

    pub fn event(&mut self, e: ScopeEvent) {
        self.serial += 1;
        self.events.push_back((self.serial, e));
        while self.events.len() > EVENTS_KEPT {
            self.events.pop_front();
        }
    }

    /// A new run: its buckets (another time axis, maybe other signals) replace the old ones;
    /// the histogram starts again.
    pub fn new_run(&mut self, signals: Vec<TraceMeta>) {
        self.buckets.clear();
        self.signals = signals;
        self.latency = [0; EDGES_US.len() + 1];
        self.latency_max_ns = 0;
    }

    pub fn latency(&mut self, ns: i64) {
        self.latency[bin_of(ns)] += 1;
        self.latency_max_ns = self.latency_max_ns.max(ns);
    }

    fn histogram(&self) -> Vec<HistBin> {
        let top = EDGES_US[EDGES_US.len() - 1] as f64;
        let mut lo = 0.0;
        let mut bins = Vec::with_capacity(self.latency.len());
        for (k, &count) in self.latency.iter().enumerate() {
            let hi = EDGES_US
                .get(k)
                .map_or((self.latency_max_ns as f64 / 1e3).max(top), |&e| e as f64);
            bins.push(HistBin { lo, hi, count });
            lo = hi;
        }
        bins
    }

    /// Everything with a serial above `cursor`; a cursor from the future (another scope's)
    /// gets everything kept.
    pub fn frame_since(&self, cursor: u64) -> ScopeFrame {
        let cursor = if cursor > self.serial { 0 } else { cursor };
        ScopeFrame {
            cursor: self.serial,
            rig: self.rig.clone(),
            state: self.state.clone(),
            signals: self.signals.clone(),
            buckets: self
                .buckets
                .iter()
                .filter(|(s, _)| *s > cursor)
                .map(|(_, b)| b.clone())
                .collect(),
            latency_us: self.histogram(),
            events: self
                .events
                .iter()
                .filter(|(s, _)| *s > cursor)
                .map(|(_, e)| e.clone())
                .collect(),
            samples_seen: self.samples_seen,
            samples_lost: self.samples_lost,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(t: f64) -> Bucket {
        Bucket {
            t,
            n: 1,
            min: vec![t],
            max: vec![t],
        }
    }

    fn ev(text: &str) -> ScopeEvent {
        ScopeEvent {
            t: 0.0,
            kind: "info".into(),
            text: text.into(),
        }
    }

    #[test]
    fn a_cursor_returns_each_bucket_and_event_once() {
        let mut s = Store::new("r", 3);
        s.bucket(b(0.0));
        s.event(ev("a"));
        s.bucket(b(0.01));
        let f = s.frame_since(0);
        assert_eq!((f.cursor, f.buckets.len(), f.events.len()), (3, 2, 1));
        let again = s.frame_since(f.cursor);
        assert!(again.buckets.is_empty() && again.events.is_empty());
        assert_eq!(again.cursor, 3);
        s.bucket(b(0.02));
        s.bucket(b(0.03));
        let f2 = s.frame_since(f.cursor);
        assert_eq!(
            f2.buckets.iter().map(|b| b.t).collect::<Vec<_>>(),
            [0.02, 0.03]
        );
        // Only the window is kept: 3 buckets.
        let all = s.frame_since(0);
        assert_eq!(
            all.buckets.iter().map(|b| b.t).collect::<Vec<_>>(),
            [0.01, 0.02, 0.03]
        );
        // A cursor this scope never gave: everything kept.
        assert_eq!(s.frame_since(99).buckets.len(), 3);
    }

    #[test]
    fn the_histogram_counts_every_latency_in_its_bin() {
        let mut s = Store::new("r", 1);
        for ns in [500, 1500, 1500, 7_000, 2_500_000] {
            s.latency(ns);
        }
        let h = s.frame_since(0).latency_us;
        assert_eq!(h.len(), EDGES_US.len() + 1);
        let count = |lo: f64| h.iter().find(|b| b.lo == lo).unwrap().count;
        assert_eq!(
            (count(0.0), count(1.0), count(5.0), count(1000.0)),
            (1, 2, 1, 1)
        );
        assert_eq!(h.iter().map(|b| b.count).sum::<u64>(), 5);
        assert_eq!(h.last().unwrap().hi, 2500.0);
        assert!(h.windows(2).all(|w| w[0].hi == w[1].lo));
        s.new_run(Vec::new());
        assert_eq!(
            s.frame_since(0)
                .latency_us
                .iter()
                .map(|b| b.count)
                .sum::<u64>(),
            0
        );
    }
}
