//! Rate limiting per call site: at most `burst` lines of one `tracing` call site per second,
//! the rest counted and summarised as "… N more like this in the last 1 s".
//!
//! Why per call site: a flood repeats one message (a command answer, an overrun, a failed
//! receive) thousands of times a second; the first few say what happens, the count says how
//! often. Distinct call sites keep their own budget, so a command flood never hides a fault
//! (the publisher logs faults, overruns and each kind of command answer from separate sites).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tracing::Metadata;
use tracing::callsite::Identifier;

/// The window over which `burst` lines pass.
pub const WINDOW: Duration = Duration::from_secs(1);

struct Bucket {
    start: Instant,
    passed: u32,
    suppressed: u64,
    meta: &'static Metadata<'static>,
}

/// The budgets of every call site seen so far (a few dozen: one per `tracing` macro).
pub struct Limits {
    burst: u32,
    buckets: Mutex<HashMap<Identifier, Bucket>>,
}

impl Limits {
    /// `burst` lines per call site and [`WINDOW`].
    pub fn new(burst: u32) -> Arc<Limits> {
        Arc::new(Limits {
            burst,
            buckets: Mutex::new(HashMap::new()),
        })
    }

    /// Whether an event of `meta`'s call site may be logged at `now`, and the summary line of
    /// its previous window if that suppressed any (to be written before the event).
    pub fn admit(&self, meta: &'static Metadata<'static>, now: Instant) -> (bool, Option<String>) {
        let Ok(mut buckets) = self.buckets.lock() else {
            return (true, None);
        };
        let b = buckets.entry(meta.callsite()).or_insert(Bucket {
            start: now,
            passed: 0,
            suppressed: 0,
            meta,
        });
        let mut summary = None;
        if now.duration_since(b.start) >= WINDOW {
            summary = roll(b, now);
        }
        if b.passed < self.burst {
            b.passed += 1;
            (true, summary)
        } else {
            b.suppressed += 1;
            (false, summary)
        }
    }

    /// The summary lines of windows that have ended with lines suppressed (the writer thread
    /// calls this a few times a second, so a flood that stops is still summed up).
    pub fn sweep(&self, now: Instant) -> Vec<String> {
        let Ok(mut buckets) = self.buckets.lock() else {
            return Vec::new();
        };
        buckets
            .values_mut()
            .filter(|b| b.suppressed > 0 && now.duration_since(b.start) >= WINDOW)
            .filter_map(|b| roll(b, now))
            .collect()
    }
}

/// Starts a new window; the line summing up the old one if it suppressed anything.
fn roll(b: &mut Bucket, now: Instant) -> Option<String> {
    let line = (b.suppressed > 0).then(|| {
        let m = b.meta;
        format!(
            "{:>5} {}: … {} more like this in the last {:.1} s ({}:{})\n",
            m.level(),
            m.target(),
            b.suppressed,
            now.duration_since(b.start).as_secs_f64(),
            m.file().unwrap_or("?"),
            m.line().unwrap_or(0)
        )
    });
    b.start = now;
    b.passed = 0;
    b.suppressed = 0;
    line
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex as StdMutex;
    use tracing::subscriber::Interest;
    use tracing::{Event, Subscriber};

    /// Collects the metadata of the first event of a call site.
    struct Grab(StdMutex<Option<&'static Metadata<'static>>>);
    impl Subscriber for Grab {
        fn register_callsite(&self, _: &'static Metadata<'static>) -> Interest {
            Interest::always()
        }
        fn enabled(&self, _: &Metadata<'_>) -> bool {
            true
        }
        fn new_span(&self, _: &tracing::span::Attributes<'_>) -> tracing::span::Id {
            tracing::span::Id::from_u64(1)
        }
        fn record(&self, _: &tracing::span::Id, _: &tracing::span::Record<'_>) {}
        fn record_follows_from(&self, _: &tracing::span::Id, _: &tracing::span::Id) {}
        fn event(&self, e: &Event<'_>) {
            self.0.lock().unwrap().get_or_insert(e.metadata());
        }
        fn enter(&self, _: &tracing::span::Id) {}
        fn exit(&self, _: &tracing::span::Id) {}
    }

    fn metadata() -> &'static Metadata<'static> {
        let g = std::sync::Arc::new(Grab(StdMutex::new(None)));
        tracing::subscriber::with_default(g.clone(), || tracing::warn!("command rejected"));
        g.0.lock().unwrap().expect("one event")
    }

    #[test]
    fn a_flood_passes_burst_lines_a_window_and_sums_up_the_rest() {
        let m = metadata();
        let l = Limits::new(3);
        let t0 = Instant::now();
        let passed: Vec<bool> = (0..315).map(|_| l.admit(m, t0).0).collect();
        assert_eq!(passed.iter().filter(|p| **p).count(), 3);
        assert!(passed[..3].iter().all(|p| *p), "the first ones pass");
        assert!(
            l.sweep(t0 + WINDOW / 2).is_empty(),
            "the window is not over"
        );
        let lines = l.sweep(t0 + WINDOW);
        assert_eq!(lines.len(), 1);
        assert!(
            lines[0].contains("… 312 more like this in the last 1.0 s"),
            "{}",
            lines[0]
        );
        assert!(lines[0].contains("WARN"), "{}", lines[0]);
        assert!(l.sweep(t0 + WINDOW * 3).is_empty(), "summed up once");
        // A new window passes `burst` again; its summary comes with the first event after it.
        let t1 = t0 + WINDOW * 4;
        assert!((0..3).all(|_| l.admit(m, t1).0));
        assert!(!l.admit(m, t1).0);
        let (ok, summary) = l.admit(m, t1 + WINDOW);
        assert!(ok);
        assert!(summary.unwrap().contains("… 1 more like this"));
    }
}
