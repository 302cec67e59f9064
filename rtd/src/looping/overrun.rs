//! The overrun policy: fault the controller after N consecutive overruns, or after M overruns
//! within any one-second window.

use super::clock::NS_PER_S;

/// When overruns fault the controller. 0 turns a criterion off.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OverrunPolicy {
    /// Fault after this many overrunning cycles in a row.
    pub max_consecutive: u32,
    /// Fault when this many overruns fall within one second (sliding window).
    pub max_per_second: u32,
}

impl Default for OverrunPolicy {
    fn default() -> Self {
        OverrunPolicy {
            max_consecutive: 3,
            max_per_second: 10,
        }
    }
}

/// Which criterion tripped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trip {
    Consecutive(u32),
    PerSecond(u32),
}

/// Applies an [`OverrunPolicy`]; preallocated, allocation-free per cycle.
#[derive(Debug, Clone)]
pub struct OverrunTracker {
    policy: OverrunPolicy,
    consecutive: u32,
    /// Times of the last `max_per_second` overruns, a ring.
    times: Vec<u64>,
    head: usize,
    filled: usize,
}

impl OverrunTracker {
    pub fn new(policy: OverrunPolicy) -> Self {
        OverrunTracker {
            policy,
            consecutive: 0,
            times: vec![0; policy.max_per_second as usize],
            head: 0,
            filled: 0,
        }
    }

    /// Records whether the cycle ending at `now` overran; returns the criterion that tripped.
    #[inline]
    pub fn record(&mut self, now: u64, overran: bool) -> Option<Trip> {
        if !overran {
            self.consecutive = 0;
            return None;
        }
        self.consecutive += 1;
        if self.policy.max_consecutive > 0 && self.consecutive >= self.policy.max_consecutive {
            return Some(Trip::Consecutive(self.consecutive));
        }
        let m = self.times.len();
        if m == 0 {
            return None;
        }
        // The oldest of the last m overruns is at `head` once the ring is full.
        self.times[self.head] = now;
        self.head = (self.head + 1) % m;
        self.filled = (self.filled + 1).min(m);
        if self.filled == m && now - self.times[self.head % m] < NS_PER_S {
            return Some(Trip::PerSecond(m as u32));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn n_consecutive_trips_but_interleaved_good_cycles_reset() {
        let mut t = OverrunTracker::new(OverrunPolicy {
            max_consecutive: 3,
            max_per_second: 0,
        });
        let ms = 1_000_000;
        assert_eq!(t.record(ms, true), None);
        assert_eq!(t.record(2 * ms, true), None);
        assert_eq!(t.record(3 * ms, false), None);
        assert_eq!(t.record(4 * ms, true), None);
        assert_eq!(t.record(5 * ms, true), None);
        assert_eq!(t.record(6 * ms, true), Some(Trip::Consecutive(3)));
    }

    #[test]
    fn m_per_second_is_a_sliding_window() {
        let mut t = OverrunTracker::new(OverrunPolicy {
            max_consecutive: 0,
            max_per_second: 4,
        });
        let ms = 1_000_000;
        // Four overruns spread over 1.2 s: never four within one second.
        for k in 0..4 {
            assert_eq!(t.record(k * 400 * ms, true), None, "k={k}");
        }
        // A fifth right after: the last four (400, 800, 1200, 1210 ms) are within 810 ms.
        assert_eq!(t.record(1210 * ms, true), Some(Trip::PerSecond(4)));
    }
}
