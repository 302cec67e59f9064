//! Logging of `rtd` and `rtd-log`: never blocks the thread that logs.
//!
//! `tracing` events are formatted by the thread that logs and handed to a bounded
//! [`queue`]; one writer thread of its own writes them to stderr (a duplicate of fd 2, so a
//! writer blocked on a stalled stderr holds no lock that `eprintln!` elsewhere would wait on).
//! A full queue drops the line and counts it; the writer reports the count every 10 s and
//! [`Logging::finish`] at exit. Each call site passes at most [`BURST`] lines a second, the rest
//! summed up ([`limit`]). No ANSI colour unless stderr is a terminal. iceoryx2's own log is
//! forwarded into the same path (target `iceoryx2`) instead of printing to stderr itself.
//!
//! ```no_run
//! let log = rtd::logging::init(rtd::logging::Options::new("rtd", "info"));
//! tracing::info!("never blocks");
//! rtd::logging::print_line("rtd: safe after 1000 cycles");
//! log.finish(std::time::Duration::from_millis(500));
//! ```

pub mod limit;
pub mod queue;

use queue::Queue;
use std::io::{IsTerminal, Write};
use std::os::fd::AsFd;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};
use tracing_subscriber::layer::{Context, SubscriberExt};
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::{EnvFilter, Layer};

/// Lines of one call site passed per second.
pub const BURST: u32 = 10;
/// Lines the queue holds (~200 B each): what a second of [`BURST`]-limited logging can need.
pub const QUEUE_LINES: usize = 1024;
/// How often the writer reports dropped lines.
pub const SUMMARY_PERIOD: Duration = Duration::from_secs(10);

static QUEUE: OnceLock<Arc<Queue>> = OnceLock::new();

/// How a program logs.
#[derive(Debug, Clone)]
pub struct Options {
    /// Prefix of the drop reports (`rtd: 12 log lines dropped …`).
    pub program: &'static str,
    /// `RUST_LOG` when it is unset or invalid.
    pub default_filter: String,
    /// iceoryx2's own level when `IOX2_LOG_LEVEL` is unset.
    pub iceoryx2_level: iceoryx2::prelude::LogLevel,
}

impl Options {
    pub fn new(program: &'static str, default_filter: &str) -> Self {
        Options {
            program,
            default_filter: default_filter.into(),
            iceoryx2_level: iceoryx2::prelude::LogLevel::Warn,
        }
    }
}

/// The running logging set-up; [`Logging::finish`] (or drop) writes the backlog at exit.
pub struct Logging {
    queue: Arc<Queue>,
    program: &'static str,
    finished: AtomicBool,
}

/// Installs the non-blocking, rate-limited subscriber as the global default (unless one is
/// installed already) and forwards iceoryx2's log into it. The writer thread starts with the
/// first line ([`queue`]).
pub fn init(opts: Options) -> Logging {
    // fd 2 duplicated: the writer's blocking write holds no lock of std's stderr.
    let out: Box<dyn Write + Send> = match std::io::stderr().as_fd().try_clone_to_owned() {
        Ok(fd) => Box::new(std::fs::File::from(fd)),
        Err(_) => Box::new(std::io::stderr()),
    };
    let limits = limit::Limits::new(BURST);
    let queue = Arc::new(Queue::spawn(
        out,
        QUEUE_LINES,
        SUMMARY_PERIOD,
        limits.clone(),
        opts.program,
    ));
    let _ = QUEUE.set(queue.clone());
    let filter = EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| EnvFilter::new(opts.default_filter.as_str()));
    let fmt = tracing_subscriber::fmt::layer()
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(ToQueue(queue.clone()));
    let _ = tracing_subscriber::registry()
        .with(filter)
        .with(RateLimit {
            limits,
            queue: queue.clone(),
        })
        .with(fmt)
        .try_init();
    iceoryx2::prelude::set_logger(&IOX2_TO_TRACING);
    iceoryx2::prelude::set_log_level_from_env_or(opts.iceoryx2_level);
    Logging {
        queue,
        program: opts.program,
        finished: AtomicBool::new(false),
    }
}

impl Logging {
    /// Lines dropped so far because stderr was not drained.
    pub fn dropped(&self) -> u64 {
        self.queue.dropped()
    }

    /// Reports the lines dropped in all (if any) and waits up to `timeout` for the writer to
    /// write what is queued; returns whether it did. Never waits longer, so a stalled stderr
    /// cannot keep the process from exiting. Later calls do nothing.
    pub fn finish(&self, timeout: Duration) -> bool {
        if self.finished.swap(true, Ordering::AcqRel) {
            return true;
        }
        let dropped = self.queue.dropped();
        let last = (dropped > 0).then(|| {
            format!(
                "{}: {dropped} log lines dropped in all: stderr was not drained",
                self.program
            )
        });
        self.queue.finish(last, timeout)
    }
}

impl Drop for Logging {
    fn drop(&mut self) {
        self.finish(Duration::from_millis(500));
    }
}

/// Writes `line` (a newline is added) through the log queue, in order with the log lines;
/// without [`init`] (library use, tests) straight to stderr.
pub fn print_line(line: &str) {
    match QUEUE.get() {
        Some(q) => {
            let mut b = Vec::with_capacity(line.len() + 1);
            b.extend_from_slice(line.as_bytes());
            b.push(b'\n');
            q.push(b);
        }
        None => eprintln!("{line}"),
    }
}

/// The rate limit as a layer: an event over its call site's budget is disabled for every
/// layer (counted), and a window's summary is queued before the first event after it.
struct RateLimit {
    limits: Arc<limit::Limits>,
    queue: Arc<Queue>,
}

impl<S: tracing::Subscriber> Layer<S> for RateLimit {
    fn event_enabled(&self, event: &tracing::Event<'_>, _: Context<'_, S>) -> bool {
        let (ok, summary) = self.limits.admit(event.metadata(), Instant::now());
        if let Some(s) = summary {
            self.queue.push(s.into_bytes());
        }
        ok
    }
}

/// `fmt`'s writer: each event is formatted into one buffer, queued when the buffer drops.
struct ToQueue(Arc<Queue>);

struct LineBuf {
    buf: Vec<u8>,
    queue: Arc<Queue>,
}

impl Write for LineBuf {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.buf.extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Drop for LineBuf {
    fn drop(&mut self) {
        if !self.buf.is_empty() {
            self.queue.push(std::mem::take(&mut self.buf));
        }
    }
}

impl<'a> tracing_subscriber::fmt::MakeWriter<'a> for ToQueue {
    type Writer = LineBuf;
    fn make_writer(&'a self) -> LineBuf {
        LineBuf {
            buf: Vec::new(),
            queue: self.0.clone(),
        }
    }
}

/// iceoryx2's logger, forwarding into `tracing` (so into the queue and the rate limit).
struct Iox2ToTracing;

static IOX2_TO_TRACING: Iox2ToTracing = Iox2ToTracing;

impl iceoryx2_log::Log for Iox2ToTracing {
    fn log(
        &self,
        level: iceoryx2_log::LogLevel,
        origin: std::fmt::Arguments,
        message: std::fmt::Arguments,
    ) {
        use iceoryx2_log::LogLevel as L;
        match level {
            L::Trace => tracing::trace!(target: "iceoryx2", %origin, "{message}"),
            L::Debug => tracing::debug!(target: "iceoryx2", %origin, "{message}"),
            L::Info => tracing::info!(target: "iceoryx2", %origin, "{message}"),
            L::Warn => tracing::warn!(target: "iceoryx2", %origin, "{message}"),
            L::Error | L::Fatal => tracing::error!(target: "iceoryx2", %origin, "{message}"),
        }
    }
}
