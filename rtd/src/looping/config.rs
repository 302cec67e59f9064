//! What the loop is told: period, pacing, priority, CPU, duration, overrun policy.

use super::overrun::OverrunPolicy;

/// How cycles follow each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// Absolute deadlines `first + k·period`, slept for with `clock_nanosleep`.
    RealTime,
    /// Back to back without waiting (CI): controller time still advances by one period per
    /// cycle; latency is 0 and the overrun policy is off.
    Fast,
}

/// The loop's configuration (plain data; results are in [`super::LoopStats`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopConfig {
    pub period_ns: u64,
    pub pacing: Pacing,
    /// SCHED_FIFO priority of the loop thread (None: leave SCHED_OTHER).
    pub priority: Option<i32>,
    /// CPU to pin the loop thread to (None: leave the affinity).
    pub cpu: Option<usize>,
    /// Stop after this many cycles (None: until told to stop).
    pub max_cycles: Option<u64>,
    pub overrun: OverrunPolicy,
    /// Go from armed to running on the first cycle (otherwise wait for a start command).
    pub autostart: bool,
    /// At most one overrun event per this interval, ns (the rest are counted into it).
    pub overrun_event_interval_ns: u64,
    /// Most commands taken per cycle (bounds the cycle's work).
    pub commands_per_cycle: u32,
    /// Fault when a measurement reads bit-identical this many samples in a row (0: off; see
    /// [`super::StuckDetector`]).
    pub stuck_samples: u32,
}

impl LoopConfig {
    pub fn new(period_ns: u64) -> Self {
        LoopConfig {
            period_ns,
            pacing: Pacing::RealTime,
            priority: None,
            cpu: None,
            max_cycles: None,
            overrun: OverrunPolicy::default(),
            autostart: true,
            overrun_event_interval_ns: super::clock::NS_PER_S,
            commands_per_cycle: 4,
            stuck_samples: 0,
        }
    }

    /// The number of cycles that `seconds` take at this period (rounded to nearest).
    pub fn cycles_for(&self, seconds: f64) -> u64 {
        (seconds * 1e9 / self.period_ns as f64).round().max(0.0) as u64
    }
}
