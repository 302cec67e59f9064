//! A bounded, non-blocking line queue in front of a blocking writer (stderr).
//!
//! Why: a write to stderr blocks when nobody drains it (a stalled journal, a terminal on hold,
//! a pipe nobody reads). A thread that logs — the telemetry publisher above all — must never
//! wait for that, or the loop's ring fills and samples are lost. So callers only `try_send`
//! into a bounded channel and count what did not fit; one writer thread of its own does the
//! blocking writes. Every `summary_period` the writer reports how many lines were dropped since
//! its last report, and [`Queue::finish`] waits a bounded time for the backlog at exit.
//!
//! The writer thread starts with the first line, not at [`Queue::spawn`]: `rtd` logs nothing
//! before it drops its privileges, so the writer, like every other thread, runs with the
//! daemon's uid, capabilities and no_new_privs (capabilities are per thread; a thread made
//! before the drop would keep root's bounding set).

use super::limit::Limits;
use std::io::Write;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, Once};
use std::time::{Duration, Instant};

/// The counts of a queue's life.
#[derive(Debug, Default)]
struct Counts {
    /// Lines accepted into the queue.
    queued: AtomicU64,
    /// Lines the writer has written (or failed to write: a closed stderr).
    written: AtomicU64,
    /// Lines refused because the queue was full.
    dropped: AtomicU64,
}

type Start = Box<dyn FnOnce() + Send>;

/// The sending side, shared by every thread that logs.
pub struct Queue {
    tx: SyncSender<Vec<u8>>,
    counts: Arc<Counts>,
    start: Mutex<Option<Start>>,
    started: Once,
}

impl Queue {
    /// A queue of at most `lines` lines whose writer thread (started by the first line)
    /// writes to `out`; every `summary_period` the writer reports lines dropped since its last
    /// report and the rate-limit summaries that `limits` owes.
    pub fn spawn<W: Write + Send + 'static>(
        out: W,
        lines: usize,
        summary_period: Duration,
        limits: Arc<Limits>,
        program: &'static str,
    ) -> Queue {
        let (tx, rx) = sync_channel(lines.max(1));
        let counts = Arc::new(Counts::default());
        let c = counts.clone();
        let start: Start = Box::new(move || {
            // Without a writer the queue fills and every further line is counted as dropped.
            let _ = std::thread::Builder::new()
                .name("log-writer".into())
                .spawn(move || writer(out, rx, c, summary_period, limits, program));
        });
        Queue {
            tx,
            counts,
            start: Mutex::new(Some(start)),
            started: Once::new(),
        }
    }

    fn ensure_started(&self) {
        self.started.call_once(|| {
            if let Some(f) = self.start.lock().ok().and_then(|mut s| s.take()) {
                f();
            }
        });
    }

    /// Queues one line (it should end in `\n`); `false`, counted, when the queue is full.
    /// Never blocks.
    pub fn push(&self, line: Vec<u8>) -> bool {
        self.ensure_started();
        match self.tx.try_send(line) {
            Ok(()) => {
                self.counts.queued.fetch_add(1, Ordering::Relaxed);
                true
            }
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                self.counts.dropped.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Lines refused so far because the queue was full.
    pub fn dropped(&self) -> u64 {
        self.counts.dropped.load(Ordering::Relaxed)
    }

    /// At exit: queues `last` (if any), then waits until the writer has written everything
    /// queued or `timeout` has passed. Returns whether the backlog was written. A writer
    /// blocked on a stalled stderr stays blocked; the process exits past it.
    pub fn finish(&self, last: Option<String>, timeout: Duration) -> bool {
        let until = Instant::now() + timeout;
        if last.is_some() {
            self.ensure_started();
        }
        if let Some(l) = last {
            let mut line = l.into_bytes();
            line.push(b'\n');
            // The queue may be full: retry until the deadline, the one line that matters most.
            loop {
                match self.tx.try_send(line) {
                    Ok(()) => {
                        self.counts.queued.fetch_add(1, Ordering::Relaxed);
                        break;
                    }
                    Err(TrySendError::Full(l)) if Instant::now() < until => {
                        line = l;
                        std::thread::sleep(Duration::from_millis(2));
                    }
                    Err(_) => break,
                }
            }
        }
        loop {
            let queued = self.counts.queued.load(Ordering::Relaxed);
            if self.counts.written.load(Ordering::Acquire) >= queued {
                return true;
            }
            if Instant::now() >= until {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

fn writer<W: Write>(
    mut out: W,
    rx: Receiver<Vec<u8>>,
    counts: Arc<Counts>,
    summary_period: Duration,
    limits: Arc<Limits>,
    program: &'static str,
) {
    let tick = Duration::from_millis(250).min(summary_period);
    let mut next_summary = Instant::now() + summary_period;
    let mut reported = 0u64;
    loop {
        match rx.recv_timeout(tick) {
            Ok(line) => {
                // An error (stderr closed) loses the line; there is nowhere to report it.
                let _ = out.write_all(&line);
                counts.written.fetch_add(1, Ordering::Release);
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => return,
        }
        let now = Instant::now();
        for line in limits.sweep(now) {
            let _ = out.write_all(line.as_bytes());
        }
        if now >= next_summary {
            next_summary = now + summary_period;
            let dropped = counts.dropped.load(Ordering::Relaxed);
            if dropped > reported {
                let _ = writeln!(
                    out,
                    "{program}: {} log lines dropped in the last {} s ({dropped} in all): stderr is not drained fast enough",
                    dropped - reported,
                    summary_period.as_secs_f64()
                );
                reported = dropped;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    /// A writer that blocks in its first write until released, as a full pipe does.
    struct Stalled {
        entered: mpsc::Sender<()>,
        release: mpsc::Receiver<()>,
        got: Arc<std::sync::Mutex<Vec<u8>>>,
        first: bool,
    }

    impl Write for Stalled {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.first {
                self.first = false;
                let _ = self.entered.send(());
                let _ = self.release.recv();
            }
            self.got.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_stalled_writer_never_blocks_the_sender_and_drops_are_counted() {
        let (entered_tx, entered) = mpsc::channel();
        let (release, release_rx) = mpsc::channel();
        let got = Arc::new(std::sync::Mutex::new(Vec::new()));
        let w = Stalled {
            entered: entered_tx,
            release: release_rx,
            got: got.clone(),
            first: true,
        };
        let q = Queue::spawn(w, 8, Duration::from_secs(3600), Limits::new(10), "t");
        assert!(q.push(b"first\n".to_vec()));
        // The writer holds "first" and is blocked in write, like a write to a full pipe.
        entered.recv().unwrap();
        let accepted = (0..100)
            .filter(|i| q.push(format!("{i}\n").into_bytes()))
            .count();
        assert_eq!(accepted, 8, "the queue holds 8 lines");
        assert_eq!(q.dropped(), 92);
        assert!(
            !q.finish(None, Duration::from_millis(20)),
            "the backlog cannot be written while stderr is stalled"
        );
        release.send(()).unwrap();
        assert!(q.finish(Some("bye".into()), Duration::from_secs(5)));
        let text = String::from_utf8(got.lock().unwrap().clone()).unwrap();
        assert_eq!(text, "first\n0\n1\n2\n3\n4\n5\n6\n7\nbye\n");
    }
}
