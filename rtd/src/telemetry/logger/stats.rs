//! The logger's statistics of the wake-up latency and the compute time, streaming: a fixed
//! log-linear histogram per quantity, so memory does not grow with the run (the old logger
//! kept 16 B per sample, ≈ 1.4 GB a day at 1 kHz).
//!
//! Bins: exact below 128 ns, then 128 bins per power of two, so a percentile is reported
//! within 1/128 (0.8 %) of the true value — below the 1 µs of the loop's own histogram
//! ([`crate::looping::stats`]), and without its 1 ms ceiling (the soak test's p99.9 was
//! 1.58 ms).

use super::Percentiles;
use crate::telemetry::bins::{self, Bin};

const SUB_BITS: u32 = 7;
const SUB: u64 = 1 << SUB_BITS;
/// Bins covering all of `u64`.
const N_BINS: usize = ((64 - SUB_BITS + 1) as usize) * SUB as usize;

fn index(v: u64) -> usize {
    if v < SUB {
        return v as usize;
    }
    let e = 63 - v.leading_zeros();
    let shift = e - SUB_BITS;
    (((shift + 1) as u64) * SUB + ((v >> shift) - SUB)) as usize
}

/// The largest value of bin `i`.
fn upper(i: usize) -> u64 {
    let i = i as u64;
    if i < SUB {
        return i;
    }
    let shift = i / SUB - 1;
    let lower = (SUB + i % SUB) << shift;
    lower + ((1u64 << shift) - 1)
}

/// A fixed-size histogram of `u64` values with their exact maximum.
#[derive(Debug, Clone)]
pub struct Histogram {
    bins: Box<[u64]>,
    count: u64,
    max: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            bins: vec![0; N_BINS].into_boxed_slice(),
            count: 0,
            max: 0,
        }
    }
}

impl Histogram {
    pub fn record(&mut self, v: u64) {
        self.bins[index(v)] += 1;
        self.count += 1;
        self.max = self.max.max(v);
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    /// Bytes this histogram holds (fixed).
    pub fn heap_bytes(&self) -> usize {
        std::mem::size_of_val(&*self.bins)
    }

    /// The nearest-rank q-quantile (0 < q ≤ 1), as the upper edge of its bin capped at the
    /// maximum; 0 when empty.
    pub fn quantile(&self, q: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut cum = 0;
        for (i, &b) in self.bins.iter().enumerate() {
            cum += b;
            if cum >= rank {
                return upper(i).min(self.max);
            }
        }
        self.max
    }
}

/// Everything the logger keeps per sample, in constant memory.
#[derive(Debug, Clone, Default)]
pub struct SampleStats {
    latency: Histogram,
    compute: Histogram,
    /// The 1-2-5 bins of the wake-up latency ([`bins`]).
    latency_bins: [u64; bins::EDGES_US.len() + 1],
}

impl SampleStats {
    /// Records one sample's wake-up latency (negative, from clock granularity, counts as 0)
    /// and compute time.
    pub fn record(&mut self, latency_ns: i64, compute_ns: u32) {
        self.latency.record(latency_ns.max(0) as u64);
        self.compute.record(compute_ns as u64);
        self.latency_bins[bins::bin_of(latency_ns)] += 1;
    }

    pub fn count(&self) -> u64 {
        self.latency.count()
    }

    /// Heap bytes held: the same for one sample as for a billion.
    pub fn heap_bytes(&self) -> usize {
        self.latency.heap_bytes() + self.compute.heap_bytes()
    }

    pub fn latency(&self) -> Percentiles {
        percentiles(&self.latency)
    }

    pub fn compute(&self) -> Percentiles {
        percentiles(&self.compute)
    }

    pub fn latency_histogram(&self) -> Vec<Bin> {
        bins::from_counts(&self.latency_bins)
    }
}

fn percentiles(h: &Histogram) -> Percentiles {
    let p = |q| h.quantile(q).min(i64::MAX as u64) as i64;
    Percentiles {
        p50: p(0.5),
        p99: p(0.99),
        p999: p(0.999),
        max: h.max.min(i64::MAX as u64) as i64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_lies_in_its_bin_and_the_bins_cover_u64() {
        for v in (0..5000u64).chain([u64::MAX, 1 << 40, (1 << 40) - 1, 1_580_000]) {
            let i = index(v);
            assert!(i < N_BINS, "{v}");
            assert!(upper(i) >= v, "{v} above its bin's edge {}", upper(i));
            assert!(i == 0 || upper(i - 1) < v, "{v} belongs to an earlier bin");
            // Within 1/128 of the value.
            assert!(
                (upper(i) - v) as f64 <= v as f64 / 128.0,
                "{v}: {}",
                upper(i)
            );
        }
        assert_eq!(index(u64::MAX), N_BINS - 1);
    }

    #[test]
    fn percentiles_are_nearest_rank_within_a_bin() {
        let mut h = Histogram::default();
        for v in 1..=1000u64 {
            h.record(v * 1000);
        }
        // True p50 500 µs, p99 990 µs, p99.9 999 µs: each within 0.8 % above.
        for (q, want) in [(0.5, 500_000), (0.99, 990_000), (0.999, 999_000)] {
            let got = h.quantile(q);
            assert!(
                got >= want && got - want <= want / 128,
                "q {q}: {got} vs {want}"
            );
        }
        assert_eq!(h.quantile(1.0), 1_000_000, "the exact maximum");
        assert_eq!(Histogram::default().quantile(0.5), 0);
        let mut one = SampleStats::default();
        one.record(7, 3);
        assert_eq!(
            one.latency(),
            Percentiles {
                p50: 7,
                p99: 7,
                p999: 7,
                max: 7
            }
        );
    }
}
