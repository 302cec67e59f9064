//! The clock of the loop: `CLOCK_MONOTONIC` read through the vDSO and absolute sleeps with
//! `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`.
//!
//! `clock_nanosleep` returns the error number instead of setting errno; an EINTR (a signal
//! handler ran) is retried with the *same* absolute deadline, so a signal never shifts the
//! phase. Times are `u64` nanoseconds of `CLOCK_MONOTONIC`.

pub const NS_PER_S: u64 = 1_000_000_000;

/// What the loop needs of a clock. [`Monotonic`] is the real one; tests use fakes that advance
/// virtual time.
pub trait Clock {
    /// Now, ns.
    fn now(&mut self) -> u64;
    /// Sleeps until `deadline` (absolute, ns); `Err(errno)` on a failure other than EINTR.
    fn sleep_until(&mut self, deadline: u64) -> Result<(), i32>;
}

/// `CLOCK_MONOTONIC`.
#[derive(Debug, Default, Clone, Copy)]
pub struct Monotonic;

/// Converts ns to a `timespec`.
pub fn to_timespec(ns: u64) -> libc::timespec {
    libc::timespec {
        tv_sec: (ns / NS_PER_S) as libc::time_t,
        tv_nsec: (ns % NS_PER_S) as libc::c_long,
    }
}

/// `CLOCK_MONOTONIC` now, ns (vDSO: no system call).
#[inline]
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: out-parameter we own; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * NS_PER_S + ts.tv_nsec as u64
}

/// One `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, deadline)`; returns its error number
/// (0 on success; EINTR when a signal handler interrupted it).
#[inline]
pub fn sleep_until_once(deadline: u64) -> i32 {
    let ts = to_timespec(deadline);
    // SAFETY: the request lives on our stack; with TIMER_ABSTIME the remainder is unused.
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        )
    }
}

/// Calls `attempt` until it returns something other than EINTR: `Ok` for 0, `Err(errno)`
/// otherwise. The attempt must use the same absolute deadline each time.
#[inline]
pub fn retry_eintr(mut attempt: impl FnMut() -> i32) -> Result<(), i32> {
    loop {
        match attempt() {
            0 => return Ok(()),
            libc::EINTR => continue,
            e => return Err(e),
        }
    }
}

impl Clock for Monotonic {
    #[inline]
    fn now(&mut self) -> u64 {
        monotonic_ns()
    }

    #[inline]
    fn sleep_until(&mut self, deadline: u64) -> Result<(), i32> {
        retry_eintr(|| sleep_until_once(deadline))
    }
}

/// The next deadline after a cycle that ended at `end`, given the current one.
///
/// Normally `deadline + period`. If `end` is already past that, whole periods are skipped so
/// the next deadline is the first `deadline + k·period` (k ≥ 1) after `end`: the phase is kept
/// and no burst of late cycles follows. Returns the next deadline and the number of periods
/// skipped (0 when on time).
#[inline]
pub fn next_deadline(deadline: u64, period: u64, end: u64) -> (u64, u64) {
    let next = deadline + period;
    if end < next {
        (next, 0)
    } else {
        let skipped = (end - next) / period + 1;
        (next + skipped * period, skipped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eintr_is_retried_other_errors_are_returned() {
        let mut answers = [libc::EINTR, libc::EINTR, 0].into_iter();
        let mut calls = 0;
        assert_eq!(
            retry_eintr(|| {
                calls += 1;
                answers.next().unwrap()
            }),
            Ok(())
        );
        assert_eq!(calls, 3);
        assert_eq!(retry_eintr(|| libc::EINVAL), Err(libc::EINVAL));
    }

    #[test]
    fn late_cycles_skip_whole_periods_and_keep_the_phase() {
        let p = 1000;
        assert_eq!(next_deadline(5000, p, 5400), (6000, 0));
        // Ended exactly on the next deadline: that one is missed.
        assert_eq!(next_deadline(5000, p, 6000), (7000, 1));
        // 3.5 periods late: deadlines 6000, 7000, 8000 are gone, 9000 is next.
        let (next, skipped) = next_deadline(5000, p, 8500);
        assert_eq!((next, skipped), (9000, 3));
        assert_eq!((next - 5000) % p, 0);
        for end in (5000..20_000).step_by(37) {
            let (n, _) = next_deadline(5000, p, end);
            assert!(n > end && n - end <= p && (n - 5000) % p == 0);
        }
    }

    #[test]
    fn an_absolute_deadline_in_the_past_returns_at_once() {
        let t = monotonic_ns();
        assert_eq!(sleep_until_once(t.saturating_sub(NS_PER_S)), 0);
        let target = monotonic_ns() + 2_000_000;
        Monotonic.sleep_until(target).unwrap();
        assert!(
            monotonic_ns() >= target,
            "woke before the absolute deadline"
        );
    }
}
