//! The supervisor: a non-RT thread that watches the loop make progress.
//!
//! Every `poll` it reads the loop's heartbeat (cycles completed). While the heartbeat moves it
//! sends `READY=1` once and `WATCHDOG=1` every half watchdog interval; when the loop is armed
//! or running and the heartbeat has not moved for `stall_timeout`, it forces the safe output
//! through the backend's [`SafeOutput`] path (the loop thread may be stuck inside the backend),
//! marks the stall in the fault word, asks the loop to stop, and stops pinging the watchdog so
//! systemd restarts the service. It also turns SIGINT/SIGTERM into a stop request and, once a
//! second, reports the loop's statistics and the loop thread's page faults and context
//! switches ([`crate::rt::thread_usage`]).

pub mod notify;

pub use notify::{Notifier, watchdog_interval};

use crate::looping::{Percentiles, SafeOutput, Shared};
use crate::rt::{ThreadUsage, thread_usage};
use crate::state::{State, StopReason, fault};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How the supervisor watches.
#[derive(Debug, Clone)]
pub struct SupervisorConfig {
    pub poll: Duration,
    /// No heartbeat for this long while armed or running is a stall.
    pub stall_timeout: Duration,
    /// How often statistics are reported.
    pub stats_interval: Duration,
    /// systemd's watchdog interval (pings go out every half of it).
    pub watchdog: Option<Duration>,
    /// Poll [`crate::signals`] and turn SIGINT/SIGTERM into a stop request.
    pub watch_signals: bool,
}

impl SupervisorConfig {
    /// Stall after 50 periods or 100 ms, whichever is longer.
    pub fn for_period(period: Duration) -> Self {
        SupervisorConfig {
            poll: Duration::from_millis(10),
            stall_timeout: (period * 50).max(Duration::from_millis(100)),
            stats_interval: Duration::from_secs(1),
            watchdog: watchdog_interval(),
            watch_signals: true,
        }
    }
}

/// What the supervisor reports once a second.
#[derive(Debug, Clone, PartialEq)]
pub struct StatsReport {
    pub cycles: u64,
    pub overruns: u64,
    pub skipped_periods: u64,
    pub latency_ns: Percentiles,
    pub compute_ns: Percentiles,
    pub usage: Option<ThreadUsage>,
    /// The same counters since the loop's first cycle (page faults here mean the loop touched
    /// memory that was not prefaulted).
    pub since_first_cycle: Option<ThreadUsage>,
}

impl StatsReport {
    pub fn take(shared: &Shared) -> Self {
        let s = &shared.stats;
        let tid = shared.tid();
        StatsReport {
            cycles: s.cycles(),
            overruns: s.overruns(),
            skipped_periods: s.skipped_periods(),
            latency_ns: s.latency.snapshot().percentiles(),
            compute_ns: s.compute.snapshot().percentiles(),
            usage: if tid > 0 { thread_usage(tid) } else { None },
            since_first_cycle: None,
        }
    }
}

/// What the supervisor did, returned when it is stopped.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SupervisorReport {
    pub ready_sent: bool,
    pub watchdog_pings: u64,
    /// The loop stalled and the safe output was forced (`Some(result of force_safe)`; `None`
    /// inside when the backend has no independent safe path).
    pub stall: Option<Option<bool>>,
    pub signal: Option<i32>,
    pub last_usage: Option<ThreadUsage>,
    /// Loop-thread counters at its first cycle, the baseline of `since_first_cycle`.
    pub first_cycle_usage: Option<ThreadUsage>,
    pub notify_errors: u64,
}

/// Callbacks of the supervisor (run on its thread).
pub trait Reporter: Send {
    fn stats(&mut self, _r: &StatsReport) {}
    fn stalled(&mut self, _forced: Option<bool>) {}
}

impl Reporter for () {}

/// The running supervisor thread.
pub struct Supervisor {
    stop: Arc<AtomicBool>,
    stalled: Arc<AtomicBool>,
    handle: JoinHandle<SupervisorReport>,
}

impl Supervisor {
    /// Starts watching `shared`.
    pub fn spawn(
        shared: Arc<Shared>,
        safe: Option<Arc<dyn SafeOutput>>,
        cfg: SupervisorConfig,
        notifier: Option<Notifier>,
        mut reporter: Box<dyn Reporter>,
    ) -> std::io::Result<Supervisor> {
        let stop = Arc::new(AtomicBool::new(false));
        let stalled = Arc::new(AtomicBool::new(false));
        let (stop2, stalled2) = (stop.clone(), stalled.clone());
        let handle = std::thread::Builder::new()
            .name("rtd-supervisor".into())
            .spawn(move || {
                watch(
                    &shared,
                    safe.as_deref(),
                    &cfg,
                    notifier.as_ref(),
                    reporter.as_mut(),
                    &stop2,
                    &stalled2,
                )
            })?;
        Ok(Supervisor {
            stop,
            stalled,
            handle,
        })
    }

    /// Whether a stall has been detected.
    pub fn stalled(&self) -> bool {
        self.stalled.load(Ordering::Acquire)
    }

    /// Stops the thread and returns what it did.
    pub fn stop(self) -> SupervisorReport {
        self.stop.store(true, Ordering::Release);
        self.handle.thread().unpark();
        self.handle.join().unwrap_or_default()
    }
}

fn watch(
    shared: &Shared,
    safe: Option<&dyn SafeOutput>,
    cfg: &SupervisorConfig,
    notifier: Option<&Notifier>,
    reporter: &mut dyn Reporter,
    stop: &AtomicBool,
    stalled: &AtomicBool,
) -> SupervisorReport {
    let mut rep = SupervisorReport::default();
    let send = |rep: &mut SupervisorReport, msg: &str| {
        if let Some(n) = notifier
            && n.send(msg).is_err()
        {
            rep.notify_errors += 1;
        }
    };
    let mut last_beat = shared.heartbeat();
    let mut last_progress = Instant::now();
    let mut last_ping = Instant::now();
    let mut last_stats = Instant::now();
    let mut beat_since_ping = false;
    let mut stopping_sent = false;
    let ping_every = cfg.watchdog.map(|w| w / 2);
    while !stop.load(Ordering::Acquire) {
        std::thread::park_timeout(cfg.poll);
        let now = Instant::now();
        if cfg.watch_signals
            && let Some(sig) = crate::signals::received()
            && rep.signal.is_none()
        {
            rep.signal = Some(sig);
            shared.request_stop(StopReason::Signal);
        }
        let state = shared.state();
        let beat = shared.heartbeat();
        if beat != last_beat {
            last_beat = beat;
            last_progress = now;
            beat_since_ping = true;
            if !rep.ready_sent {
                rep.ready_sent = true;
                rep.first_cycle_usage = thread_usage(shared.tid());
                send(&mut rep, "READY=1\nSTATUS=loop running");
            }
        } else if matches!(state, State::Armed | State::Running)
            && rep.stall.is_none()
            && now - last_progress >= cfg.stall_timeout
        {
            shared.set_forced_safe();
            let forced = safe.map(|s| s.force_safe().is_ok());
            shared.add_fault(fault::STALL);
            shared.request_stop(StopReason::Stall);
            rep.stall = Some(forced);
            stalled.store(true, Ordering::Release);
            reporter.stalled(forced);
            send(&mut rep, "STATUS=loop stalled: safe output forced");
        }
        if let Some(every) = ping_every
            && rep.stall.is_none()
            && beat_since_ping
            && now - last_ping >= every
        {
            send(&mut rep, "WATCHDOG=1");
            rep.watchdog_pings += 1;
            last_ping = now;
            beat_since_ping = false;
        }
        if matches!(state, State::Safe | State::Fault) && !stopping_sent {
            stopping_sent = true;
            send(&mut rep, "STOPPING=1");
        }
        if now - last_stats >= cfg.stats_interval {
            last_stats = now;
            let mut r = StatsReport::take(shared);
            if let (Some(now), Some(base)) = (r.usage, rep.first_cycle_usage) {
                r.since_first_cycle = Some(now.since(&base));
            }
            rep.last_usage = r.usage.or(rep.last_usage);
            reporter.stats(&r);
        }
    }
    rep
}
