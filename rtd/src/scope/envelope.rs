//! Min/max envelopes of a stream of samples in buckets of fixed length: what a display of a
//! few hundred pixels needs from a 1–10 kHz stream, with no peak lost between pixels.
//!
//! Buckets are cut on the samples' own time (integer nanoseconds, so a bucket's members are
//! exactly those with `t_ns / bucket_ns` equal), never on the wall clock of the reader.

/// One closed bucket: `n` samples with `bucket * bucket_ns <= t_ns < (bucket + 1) * bucket_ns`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Bucket {
    /// Start of the bucket, s.
    pub t: f64,
    pub n: u32,
    /// Per signal, in the frame's `signals` order.
    pub min: Vec<f64>,
    pub max: Vec<f64>,
}

/// The bucket being filled.
#[derive(Debug, Clone)]
struct Open {
    index: u64,
    n: u32,
    min: Vec<f64>,
    max: Vec<f64>,
}

/// Cuts a stream of `(t_ns, values)` into [`Bucket`]s.
#[derive(Debug, Clone)]
pub struct Envelope {
    bucket_ns: u64,
    open: Option<Open>,
}

impl Envelope {
    /// `bucket_ns` ≥ 1.
    pub fn new(bucket_ns: u64) -> Self {
        Envelope {
            bucket_ns: bucket_ns.max(1),
            open: None,
        }
    }

    pub fn bucket_ns(&self) -> u64 {
        self.bucket_ns
    }

    /// Adds one sample; returns the bucket it closed, if it started a new one (or changed the
    /// number of signals).
    pub fn push(&mut self, t_ns: u64, values: &[f64]) -> Option<Bucket> {
        let index = t_ns / self.bucket_ns;
        let closed = match &self.open {
            Some(o) if o.index == index && o.min.len() == values.len() => None,
            Some(_) => self.flush(),
            None => None,
        };
        match &mut self.open {
            Some(o) => {
                o.n += 1;
                for (k, &v) in values.iter().enumerate() {
                    // NaN never narrows an envelope (f64::min/max ignore it).
                    o.min[k] = o.min[k].min(v);
                    o.max[k] = o.max[k].max(v);
                }
            }
            None => {
                self.open = Some(Open {
                    index,
                    n: 1,
                    min: values.to_vec(),
                    max: values.to_vec(),
                })
            }
        }
        closed
    }

    /// Closes the open bucket (the run ended, or the stream paused).
    pub fn flush(&mut self) -> Option<Bucket> {
        let o = self.open.take()?;
        Some(Bucket {
            t: (o.index * self.bucket_ns) as f64 / 1e9,
            n: o.n,
            min: o.min,
            max: o.max,
        })
    }

    pub fn is_open(&self) -> bool {
        self.open.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random stream (splitmix64).
    fn noise(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = *seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    #[test]
    fn every_bucket_holds_the_exact_extremes_of_its_samples() {
        // 1 kHz samples, 10 ms buckets, two signals; the envelope equals a brute-force one.
        let mut seed = 42;
        let samples: Vec<(u64, [f64; 2])> = (0..2345u64)
            .map(|k| (k * 1_000_000, [noise(&mut seed), (k as f64 * 1e-2).sin()]))
            .collect();
        let mut env = Envelope::new(10_000_000);
        let mut got: Vec<Bucket> = samples
            .iter()
            .filter_map(|(t, v)| env.push(*t, v))
            .collect();
        got.extend(env.flush());
        assert_eq!(got.len(), 235);
        assert_eq!(
            got.iter().map(|b| b.n as usize).sum::<usize>(),
            samples.len()
        );
        for b in &got {
            let start = (b.t * 1e9).round() as u64;
            let members: Vec<_> = samples
                .iter()
                .filter(|(t, _)| *t >= start && *t < start + 10_000_000)
                .collect();
            assert_eq!(members.len(), b.n as usize, "bucket at {}", b.t);
            for k in 0..2 {
                let lo = members
                    .iter()
                    .map(|(_, v)| v[k])
                    .fold(f64::INFINITY, f64::min);
                let hi = members
                    .iter()
                    .map(|(_, v)| v[k])
                    .fold(f64::NEG_INFINITY, f64::max);
                assert_eq!((b.min[k], b.max[k]), (lo, hi));
            }
        }
        assert!(!env.is_open());
    }

    #[test]
    fn a_gap_or_a_new_signal_count_closes_the_bucket() {
        let mut env = Envelope::new(1000);
        assert_eq!(env.push(0, &[1.0]), None);
        assert_eq!(env.push(999, &[3.0]), None);
        // Skips two buckets: the open one closes, the next starts at 3000 ns.
        let b = env.push(3500, &[2.0]).unwrap();
        assert_eq!((b.t, b.n, b.min[0], b.max[0]), (0.0, 2, 1.0, 3.0));
        let b = env.push(3600, &[2.0, 5.0]).unwrap();
        assert_eq!((b.t, b.n), (3000.0 / 1e9, 1));
        let b = env.flush().unwrap();
        assert_eq!(
            (b.min.clone(), b.max.clone()),
            (vec![2.0, 5.0], vec![2.0, 5.0])
        );
        assert_eq!(env.flush(), None);
    }
}
