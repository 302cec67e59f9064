//! A coarse 1-2-5 histogram of durations for `rtd-log`'s summary (the soak report's wake-up
//! latency histogram): bins `[0, 1) µs, [1, 2), [2, 5), [5, 10), …, [500, 1000)` and
//! `≥ 1 ms`. Counted off the real-time path, one sample at a time ([`bin_of`]).

/// Upper edges of the bins, µs; one more bin (no upper edge) holds everything from 1 ms on.
pub const EDGES_US: [u64; 10] = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000];

/// One bin: values below `below_us` (and at or above the previous edge); `None` is the last
/// bin, which has no upper edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Bin {
    pub below_us: Option<u64>,
    pub count: u64,
}

/// The bin of `v_ns` (negative values, which a sane clock never gives, count in the first).
pub fn bin_of(v_ns: i64) -> usize {
    EDGES_US
        .iter()
        .position(|&e| v_ns < (e * 1000) as i64)
        .unwrap_or(EDGES_US.len())
}

/// The bins of per-bin counts (what a streaming counter kept, see [`bin_of`]).
pub fn from_counts(counts: &[u64; EDGES_US.len() + 1]) -> Vec<Bin> {
    EDGES_US
        .iter()
        .map(|&e| Some(e))
        .chain(std::iter::once(None))
        .zip(counts)
        .map(|(below_us, &count)| Bin { below_us, count })
        .collect()
}

/// The histogram of `values_ns`.
pub fn histogram(values_ns: &[i64]) -> Vec<Bin> {
    let mut counts = [0; EDGES_US.len() + 1];
    for &v in values_ns {
        counts[bin_of(v)] += 1;
    }
    from_counts(&counts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_lands_in_the_bin_of_its_edges() {
        // 999 ns → [0,1); 1000 → [1,2); 4999 → [2,5); 999_999 → [500,1000); 1 ms and 5 s → last.
        let h = histogram(&[999, 1000, 4999, 999_999, 1_000_000, 5_000_000_000, -3]);
        let counts: Vec<u64> = h.iter().map(|b| b.count).collect();
        assert_eq!(counts, [2, 1, 1, 0, 0, 0, 0, 0, 0, 1, 2]);
        assert_eq!(h.iter().map(|b| b.count).sum::<u64>(), 7);
        assert_eq!((h[0].below_us, h[10].below_us), (Some(1), None));
    }
}
