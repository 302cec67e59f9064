//! Routing samples and events into run files: one pair of files per daemon run.
//!
//! A daemon run is told apart by the iceoryx2 node that published the sample (every daemon
//! process creates its own node; iceoryx2 stamps each sample's header with it) and, within a
//! node, by its sequence number going back (`seq` counts cycles from 0 since arming). A sample
//! of a new run waits (≤ `schema_wait`) for that run's CSV header on the `schema` service when
//! one is published, so that the file's columns carry the controller's names.
//!
//! The newest run and the one before it stay open: a sample or event of the old daemon still
//! queued after the first of the new one (the two services are drained one after the other)
//! goes to the old run's files, not into a third file.

use super::linefile::FlushPolicy;
use super::runfiles::{RunFileSummary, RunLog};
use super::stats::SampleStats;
use super::{LogSummary, counts_of};
use crate::telemetry::sample::{Event, Sample};
use ctl::run::{Counts, RunSchema};
use std::collections::VecDeque;
use std::io;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Most samples held while a run's header is awaited (50 ms at 10 kHz is 500).
pub const MAX_PENDING: usize = 4096;
/// Most events held for a daemon run whose first sample has not arrived.
pub const MAX_PENDING_EVENTS: usize = 1024;

/// The logger's state between the iceoryx2 subscribers and the files.
pub struct Recorder {
    base: PathBuf,
    policy: FlushPolicy,
    schema_wait: Duration,
    next_index: u32,
    current: Option<RunLog>,
    previous: Option<RunLog>,
    closed: Vec<RunFileSummary>,
    pending: VecDeque<(u128, Sample)>,
    pending_since: Option<Instant>,
    pending_events: VecDeque<(u128, Event)>,
    /// The last header received, with the node that published it and its `#` lines.
    schema: Option<(u128, RunSchema, Vec<String>)>,
    stats: SampleStats,
    summary: LogSummary,
    /// Samples refused before any run took them (another version, counts above the maxima).
    malformed: u64,
    failure: Option<(PathBuf, io::Error)>,
}

impl Recorder {
    /// A recorder writing runs named from `base` ([`super::runfiles::names`]).
    pub fn new(base: &Path, policy: FlushPolicy, schema_wait: Duration) -> Recorder {
        Recorder {
            base: base.to_path_buf(),
            policy,
            schema_wait,
            next_index: 0,
            current: None,
            previous: None,
            closed: Vec::new(),
            pending: VecDeque::new(),
            pending_since: None,
            pending_events: VecDeque::new(),
            schema: None,
            stats: SampleStats::default(),
            summary: LogSummary::default(),
            malformed: 0,
            failure: None,
        }
    }

    pub fn set_rig(&mut self, rig: &str) {
        self.summary.rig = rig.to_string();
    }

    /// Whether a file could not be created or written: the logger must end.
    pub fn failed(&self) -> bool {
        self.failure.is_some()
    }

    pub fn samples(&self) -> u64 {
        self.summary.samples
    }

    /// Heap bytes the per-sample state holds: the statistics, the held samples and the
    /// files' buffers. Bounded whatever the number of samples.
    pub fn heap_bytes(&self) -> usize {
        let files = [&self.current, &self.previous]
            .into_iter()
            .flatten()
            .map(RunLog::buffer_capacity)
            .sum::<usize>();
        self.stats.heap_bytes()
            + self.pending.capacity() * std::mem::size_of::<(u128, Sample)>()
            + self.pending_events.capacity() * std::mem::size_of::<(u128, Event)>()
            + files
    }

    /// The CSV header a daemon (node `node`) publishes, and the `#` lines for after it.
    pub fn schema(&mut self, node: u128, schema: RunSchema, notes: Vec<String>) {
        self.schema = Some((node, schema, notes));
    }

    /// One telemetry sample from the daemon `node`.
    pub fn sample(&mut self, node: u128, s: &Sample, now: Instant) {
        let sum = &mut self.summary;
        sum.samples += 1;
        sum.first_seq.get_or_insert(s.seq);
        sum.last_seq = Some(s.seq);
        if counts_of(s).is_some() {
            self.stats.record(s.wakeup_latency_ns, s.compute_ns);
        }
        if self.pending.is_empty() && self.route(node, s) {
            return;
        }
        if self.pending.len() >= MAX_PENDING {
            // Waited long enough: decide the header now.
            self.settle(now, false);
        }
        if self.pending.is_empty() {
            self.pending_since = Some(now);
        }
        self.pending.push_back((node, *s));
    }

    /// Writes `s` into the open run it belongs to; `false` when it starts a new run.
    fn route(&mut self, node: u128, s: &Sample) -> bool {
        let run = [&mut self.current, &mut self.previous]
            .into_iter()
            .flatten()
            .find(|r| r.node == Some(node) && r.last_seq().is_none_or(|l| s.seq > l));
        let Some(run) = run else {
            return false;
        };
        if let Err(e) = run.record(s) {
            self.failure.get_or_insert(e);
        }
        true
    }

    /// One event from the daemon `node`.
    pub fn event(&mut self, node: u128, e: &Event) {
        let run = [&mut self.current, &mut self.previous]
            .into_iter()
            .flatten()
            .find(|r| r.node == Some(node));
        match run {
            Some(run) => {
                if let Err(err) = run.write_event(e) {
                    self.failure.get_or_insert(err);
                }
            }
            None if self.pending_events.len() < MAX_PENDING_EVENTS => {
                self.pending_events.push_back((node, *e));
            }
            None => self.summary.events_dropped += 1,
        }
    }

    /// Starts the runs that held samples wait for, once their header is known or no longer
    /// awaited (`header_may_come`: a header publisher exists and `schema_wait` has not passed).
    pub fn settle(&mut self, now: Instant, header_may_come: bool) {
        while let Some((node, s)) = self.pending.front().copied() {
            if self.failure.is_some() {
                break;
            }
            if self.route(node, &s) {
                self.pending.pop_front();
                continue;
            }
            let Some(counts) = counts_of(&s) else {
                self.malformed += 1;
                self.pending.pop_front();
                continue;
            };
            let published = match &self.schema {
                Some((n, sc, notes)) if *n == node => Some((sc, notes)),
                _ => None,
            };
            let waited = self
                .pending_since
                .is_some_and(|t| now.saturating_duration_since(t) >= self.schema_wait);
            let (schema, named, notes) = match published {
                Some((sc, notes)) if sc.counts() == counts => (sc.clone(), true, notes.clone()),
                Some(_) => (RunSchema::generic(counts), false, Vec::new()),
                None if header_may_come && !waited => return,
                None => (RunSchema::generic(counts), false, Vec::new()),
            };
            self.start_run(Some(node), schema, named, &notes);
        }
        self.pending_since = (!self.pending.is_empty()).then_some(now);
    }

    fn start_run(&mut self, node: Option<u128>, schema: RunSchema, named: bool, notes: &[String]) {
        let run = match RunLog::create(
            &self.base,
            &mut self.next_index,
            (schema, notes),
            named,
            node,
            self.policy,
        ) {
            Ok(r) => r,
            Err(e) => {
                self.failure.get_or_insert(e);
                return;
            }
        };
        if run.summary.csv != self.base && self.closed.is_empty() && self.current.is_none() {
            tracing::warn!(
                "{} exists: writing {} (rtd-log never overwrites a file)",
                self.base.display(),
                run.summary.csv.display()
            );
        }
        if self.current.is_some() {
            self.summary.restarts += 1;
        }
        if let Some(old) = self.previous.take() {
            self.close(old);
        }
        self.previous = self.current.replace(run);
        // The events this daemon run sent before its first sample.
        let mine: Vec<Event> = self
            .pending_events
            .iter()
            .filter(|(n, _)| Some(*n) == node)
            .map(|(_, e)| *e)
            .collect();
        self.pending_events.retain(|(n, _)| Some(*n) != node);
        for e in &mine {
            if let Some(run) = &mut self.current
                && let Err(err) = run.write_event(e)
            {
                self.failure.get_or_insert(err);
            }
        }
    }

    fn close(&mut self, run: RunLog) {
        let (summary, err) = run.close();
        if let Some(e) = err {
            self.failure.get_or_insert(e);
        }
        self.closed.push(summary);
    }

    /// Writes out what the flush policy says is due.
    pub fn tick(&mut self, now: Instant) {
        for run in [&mut self.current, &mut self.previous]
            .into_iter()
            .flatten()
        {
            if let Err(e) = run.tick(now) {
                self.failure.get_or_insert(e);
            }
        }
    }

    /// Starts the runs still waiting, gives events without a run a run file (a daemon that
    /// ended before its first sample), leaves a header-only file when nothing came, closes
    /// (fsyncs) every file and sums up.
    pub fn finish(mut self) -> LogSummary {
        let now = Instant::now();
        self.settle(now, false);
        while self.failure.is_none()
            && let Some(&(node, _)) = self.pending_events.front()
        {
            let (schema, named, notes) = match &self.schema {
                Some((n, sc, notes)) if *n == node => (sc.clone(), true, notes.clone()),
                _ => (RunSchema::generic(Counts::default()), false, Vec::new()),
            };
            self.start_run(Some(node), schema, named, &notes);
        }
        if self.failure.is_none() && self.current.is_none() && self.closed.is_empty() {
            // Nothing arrived: still leave a file with the header we know.
            let (schema, named, notes) = match self.schema.take() {
                Some((_, sc, notes)) => (sc, true, notes),
                None => (RunSchema::generic(Counts::default()), false, Vec::new()),
            };
            self.start_run(None, schema, named, &notes);
        }
        if let Some(old) = self.previous.take() {
            self.close(old);
        }
        if let Some(cur) = self.current.take() {
            self.close(cur);
        }
        let mut s = self.summary;
        s.rows = self.closed.iter().map(|r| r.rows).sum();
        s.rows_unwritten = self.closed.iter().map(|r| r.rows_unwritten).sum();
        s.events = self.closed.iter().map(|r| r.events).sum();
        s.events_unwritten = self.closed.iter().map(|r| r.events_unwritten).sum();
        s.lost = self.closed.iter().map(|r| r.lost).sum();
        s.malformed = self.malformed + self.closed.iter().map(|r| r.malformed).sum::<u64>();
        s.named_columns = !self.closed.is_empty() && self.closed.iter().all(|r| r.named_columns);
        // Held samples never written (a file failed first).
        s.rows_unwritten += self.pending.len() as u64;
        s.latency_ns = self.stats.latency();
        s.compute_ns = self.stats.compute();
        s.latency_histogram = self.stats.latency_histogram();
        s.write_error = self
            .failure
            .map(|(path, e)| format!("{}: {e}", path.display()));
        s.runs = self.closed;
        s
    }
}
