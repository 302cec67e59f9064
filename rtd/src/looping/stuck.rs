//! The frozen-sensor check: a measurement that reads bit-identical for `limit` samples in a row
//! is taken as stuck (a dead converter, a broken wire to a sample-and-hold, a driver returning
//! its last value). Real sensors behind an ADC are noisy: with a noise of σ ADC steps, two
//! consecutive equal codes happen with a probability of about 1/(2√π·σ) and `limit` of them
//! practically never once σ ≳ 1 step (every sensor in `configs/params.toml` has σ ≥ 2.8 steps).
//! A rig whose sensors are quieter than one step at rest must keep the check off (0) or raise
//! `limit` (docs/faults.md). Allocation-free after [`StuckDetector::new`].

/// Counts, per channel, how many samples in a row read the same bits.
#[derive(Debug, Clone)]
pub struct StuckDetector {
    limit: u32,
    last: Vec<u64>,
    run: Vec<u32>,
    primed: bool,
}

impl StuckDetector {
    /// A detector for `n` channels that trips after `limit` identical samples (0: never).
    pub fn new(limit: u32, n: usize) -> Self {
        StuckDetector {
            limit,
            last: vec![0; n],
            run: vec![0; n],
            primed: false,
        }
    }

    /// The trip limit (0: off).
    pub fn limit(&self) -> u32 {
        self.limit
    }

    /// Records this cycle's measurements; returns the first channel that has now read the same
    /// bits `limit` times in a row.
    #[inline]
    pub fn check(&mut self, y: &[f64]) -> Option<usize> {
        if self.limit == 0 {
            return None;
        }
        let mut tripped = None;
        for (k, v) in y.iter().enumerate().take(self.last.len()) {
            let bits = v.to_bits();
            if self.primed && bits == self.last[k] {
                self.run[k] = self.run[k].saturating_add(1);
            } else {
                self.run[k] = 1;
                self.last[k] = bits;
            }
            if self.run[k] >= self.limit && tripped.is_none() {
                tripped = Some(k);
            }
        }
        self.primed = true;
        tripped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trips_after_exactly_limit_identical_samples_on_that_channel() {
        let mut d = StuckDetector::new(5, 2);
        // Channel 1 varies, channel 0 is frozen from sample 3 on (value 0.25).
        let ch0 = [0.1, 0.2, 0.25, 0.25, 0.25, 0.25, 0.25];
        let mut trip_at = None;
        for (i, &v) in ch0.iter().enumerate() {
            if let Some(k) = d.check(&[v, i as f64]) {
                trip_at = Some((i, k));
                break;
            }
        }
        // 0.25 first read at index 2; the fifth identical read is index 6.
        assert_eq!(trip_at, Some((6, 0)));
    }

    #[test]
    fn noise_never_trips_and_zero_turns_it_off() {
        let mut d = StuckDetector::new(3, 1);
        for k in 0..10_000u64 {
            // Alternating codes, as a sensor with noise ≥ 1 step gives.
            assert_eq!(d.check(&[(k % 2) as f64]), None);
        }
        let mut off = StuckDetector::new(0, 1);
        assert!((0..100).all(|_| off.check(&[1.0]).is_none()));
        // −0.0 and 0.0 differ in bits: a sign flip is movement, not a frozen value.
        let mut z = StuckDetector::new(2, 1);
        assert_eq!(z.check(&[0.0]), None);
        assert_eq!(z.check(&[-0.0]), None);
        assert_eq!(z.check(&[-0.0]), Some(0));
    }
}
