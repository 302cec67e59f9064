//! Loop statistics: counters and fixed histograms (1 µs bins up to 1 ms plus one overflow bin,
//! like cyclictest), written by the loop thread and read by any other.
//!
//! Every field is an atomic with a single writer: the loop updates with a relaxed load and
//! store (no locked instruction, no lock, no allocation); readers take a [`HistSnapshot`] and
//! compute percentiles off the real-time thread. A snapshot taken while the loop runs may mix
//! two consecutive cycles, which does not matter for statistics.

use serde::Serialize;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

/// Width of one histogram bin, ns.
pub const BIN_NS: u64 = 1_000;
/// Number of regular bins (0..1 ms); one overflow bin follows.
pub const BINS: usize = 1_000;

#[inline]
fn bump(a: &AtomicU64, by: u64) {
    a.store(a.load(Relaxed).wrapping_add(by), Relaxed);
}

/// A fixed histogram of durations in ns with count, sum, min and max.
#[derive(Debug)]
pub struct Histogram {
    bins: Box<[AtomicU64]>,
    count: AtomicU64,
    sum: AtomicU64,
    min: AtomicU64,
    max: AtomicU64,
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            bins: (0..=BINS).map(|_| AtomicU64::new(0)).collect(),
            count: AtomicU64::new(0),
            sum: AtomicU64::new(0),
            min: AtomicU64::new(u64::MAX),
            max: AtomicU64::new(0),
        }
    }
}

impl Histogram {
    /// Records one value (single writer only).
    #[inline]
    pub fn record(&self, ns: u64) {
        let bin = ((ns / BIN_NS) as usize).min(BINS);
        bump(&self.bins[bin], 1);
        bump(&self.count, 1);
        bump(&self.sum, ns);
        if ns < self.min.load(Relaxed) {
            self.min.store(ns, Relaxed);
        }
        if ns > self.max.load(Relaxed) {
            self.max.store(ns, Relaxed);
        }
    }

    /// A copy for off-thread analysis (allocates; never call on the loop thread).
    pub fn snapshot(&self) -> HistSnapshot {
        HistSnapshot {
            bins: self.bins.iter().map(|b| b.load(Relaxed)).collect(),
            count: self.count.load(Relaxed),
            sum: self.sum.load(Relaxed),
            min: self.min.load(Relaxed),
            max: self.max.load(Relaxed),
        }
    }
}

/// A copy of a [`Histogram`].
#[derive(Debug, Clone, PartialEq)]
pub struct HistSnapshot {
    pub bins: Vec<u64>,
    pub count: u64,
    pub sum: u64,
    pub min: u64,
    pub max: u64,
}

/// The percentiles the daemon reports, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct Percentiles {
    pub p50: u64,
    pub p99: u64,
    pub p999: u64,
    pub max: u64,
}

impl HistSnapshot {
    /// The q-quantile (0 < q ≤ 1): the upper edge of the first bin whose cumulative count
    /// reaches ⌈q·count⌉, capped at the exact maximum (so never more than 1 µs above the true
    /// value); for the overflow bin, the maximum. 0 for an empty histogram.
    pub fn quantile(&self, q: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut cum = 0;
        for (i, &b) in self.bins.iter().enumerate() {
            cum += b;
            if cum >= rank {
                return if i == BINS {
                    self.max
                } else {
                    ((i as u64 + 1) * BIN_NS).min(self.max)
                };
            }
        }
        self.max
    }

    pub fn percentiles(&self) -> Percentiles {
        Percentiles {
            p50: self.quantile(0.5),
            p99: self.quantile(0.99),
            p999: self.quantile(0.999),
            max: self.max,
        }
    }

    pub fn mean(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum as f64 / self.count as f64
        }
    }
}

/// Everything the loop counts. Shared (in an `Arc`) between the loop and the reporters.
#[derive(Debug, Default)]
pub struct LoopStats {
    pub cycles: AtomicU64,
    /// Cycles that ended after the next deadline.
    pub overruns: AtomicU64,
    /// Periods skipped after overruns (no cycle ran for them).
    pub skipped_periods: AtomicU64,
    /// Wake-up latency: wake time − deadline.
    pub latency: Histogram,
    /// Compute time: read of the inputs → write of the outputs.
    pub compute: Histogram,
}

impl LoopStats {
    #[inline]
    pub fn record_cycle(&self, latency_ns: u64, compute_ns: u64) {
        bump(&self.cycles, 1);
        self.latency.record(latency_ns);
        self.compute.record(compute_ns);
    }

    #[inline]
    pub fn record_overrun(&self, skipped: u64) {
        bump(&self.overruns, 1);
        bump(&self.skipped_periods, skipped);
    }

    pub fn cycles(&self) -> u64 {
        self.cycles.load(Relaxed)
    }

    pub fn overruns(&self) -> u64 {
        self.overruns.load(Relaxed)
    }

    pub fn skipped_periods(&self) -> u64 {
        self.skipped_periods.load(Relaxed)
    }
}

/// What `--stats-json` writes: its keys are part of the interface (docs/telemetry.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatsJson {
    pub cycles: u64,
    pub overruns: u64,
    pub final_state: &'static str,
    pub latency_ns: Percentiles,
    pub compute_ns: Percentiles,
}

impl StatsJson {
    pub fn new(stats: &LoopStats, final_state: crate::state::State) -> Self {
        StatsJson {
            cycles: stats.cycles(),
            overruns: stats.overruns(),
            final_state: final_state.name(),
            latency_ns: stats.latency.snapshot().percentiles(),
            compute_ns: stats.compute.snapshot().percentiles(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_distribution() {
        let h = Histogram::default();
        // 1..=1000 µs minus 1 ns each: value k µs − 1 ns lands in bin k−1.
        for k in 1..=1000u64 {
            h.record(k * 1000 - 1);
        }
        let s = h.snapshot();
        assert_eq!(s.count, 1000);
        assert_eq!(s.quantile(0.5), 500_000);
        assert_eq!(s.quantile(0.99), 990_000);
        assert_eq!(s.quantile(0.999), 999_000);
        assert_eq!(s.max, 999_999);
        assert_eq!(s.min, 999);
        // Upper bin edge: never below the true quantile, at most one bin above.
        let p = s.percentiles();
        assert!(p.p50 >= 499_999 && p.p50 - 499_999 <= BIN_NS);
    }

    #[test]
    fn values_past_one_millisecond_go_to_the_overflow_bin_and_report_the_max() {
        let h = Histogram::default();
        for _ in 0..99 {
            h.record(10_000);
        }
        h.record(5_000_000);
        let s = h.snapshot();
        assert_eq!(s.bins[BINS], 1);
        assert_eq!(s.quantile(0.5), 11_000.min(s.max));
        assert_eq!(s.quantile(1.0), 5_000_000);
        assert_eq!(Histogram::default().snapshot().quantile(0.99), 0);
    }
}
