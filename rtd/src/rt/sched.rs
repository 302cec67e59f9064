//! Scheduling policy of the calling thread only (never the process: the telemetry, supervisor
//! and main threads stay SCHED_OTHER).

use super::{Cause, SetupError, Step};

/// `RLIMIT_RTPRIO` soft limit (the highest SCHED_FIFO priority an unprivileged thread may take).
pub fn rtprio_limit() -> u64 {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes into the struct we own.
    if unsafe { libc::getrlimit(libc::RLIMIT_RTPRIO, &mut r) } != 0 {
        return 0;
    }
    r.rlim_cur
}

/// Puts the calling thread under `SCHED_FIFO` at `priority` (1..=99).
///
/// The kernel answers EPERM both without CAP_SYS_NICE and when RLIMIT_RTPRIO is below the
/// priority; a non-zero RLIMIT_RTPRIO below it is reported as [`Cause::Limit`], otherwise
/// [`Cause::Permission`].
pub fn set_fifo(priority: i32) -> Result<(), SetupError> {
    if !(1..=99).contains(&priority) {
        return Err(SetupError::from_errno(
            Step::SchedFifo,
            libc::EINVAL,
            priority.into(),
        ));
    }
    let p = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: pthread_self is always valid; the param struct lives on our stack.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &p) };
    if rc == 0 {
        return Ok(());
    }
    let mut e = SetupError::from_errno(Step::SchedFifo, rc, priority.into());
    let lim = rtprio_limit();
    if e.cause == Cause::Permission
        && lim > 0
        && lim != libc::RLIM_INFINITY
        && lim < priority as u64
    {
        e.cause = Cause::Limit;
    }
    Err(e)
}

/// Back to `SCHED_OTHER` (used by tests and `--fast`).
pub fn set_normal() -> Result<(), SetupError> {
    let p = libc::sched_param { sched_priority: 0 };
    // SAFETY: as in set_fifo.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_OTHER, &p) };
    if rc == 0 {
        Ok(())
    } else {
        Err(SetupError::from_errno(Step::SchedFifo, rc, 0))
    }
}

/// The calling thread's policy (`libc::SCHED_*`) and priority.
pub fn current_policy() -> (i32, i32) {
    let mut policy = 0;
    let mut p = libc::sched_param { sched_priority: 0 };
    // SAFETY: out-parameters we own.
    unsafe { libc::pthread_getschedparam(libc::pthread_self(), &mut policy, &mut p) };
    (policy, p.sched_priority)
}
