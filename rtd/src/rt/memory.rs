//! Memory: lock every page, keep freed memory in the process, and touch what the loop will use
//! so that no page fault happens between two deadlines.

use super::{SetupError, Step, last_errno};

/// `RLIMIT_MEMLOCK` soft limit in bytes, −1 for unlimited.
pub fn memlock_limit() -> i64 {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes into the struct we own.
    if unsafe { libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut r) } != 0 {
        return 0;
    }
    if r.rlim_cur == libc::RLIM_INFINITY {
        -1
    } else {
        r.rlim_cur as i64
    }
}

/// `mlockall(MCL_CURRENT | MCL_FUTURE)`: every present and future page stays in RAM.
///
/// EPERM (unprivileged and a memlock limit of 0) is [`super::Cause::Permission`]; ENOMEM or
/// EAGAIN (the process is larger than the limit) is [`super::Cause::Limit`].
pub fn lock_memory() -> Result<(), SetupError> {
    // SAFETY: plain syscall with constant flags.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
        Ok(())
    } else {
        Err(SetupError::from_errno(
            Step::LockMemory,
            last_errno(),
            memlock_limit(),
        ))
    }
}

/// Tells glibc never to give heap memory back to the kernel and never to serve an allocation
/// with its own `mmap`, so memory freed before arming and reused later is still locked and
/// mapped (the PREEMPT_RT wiki's recipe). Returns false if glibc refused an option.
pub fn tune_malloc() -> bool {
    // SAFETY: mallopt only changes allocator parameters.
    unsafe {
        libc::mallopt(libc::M_TRIM_THRESHOLD, -1) == 1 && libc::mallopt(libc::M_MMAP_MAX, 0) == 1
    }
}

/// Touches `bytes` of the calling thread's stack below the current frame, so the loop's deepest
/// call chain finds its stack pages present. Call on the loop thread (whose stack must be
/// larger than `bytes`).
#[inline(never)]
pub fn prefault_stack<const BYTES: usize>() {
    let mut buf = [0u8; BYTES];
    let mut i = 0;
    while i < BYTES {
        // A volatile write per page: the compiler cannot elide the touch.
        // SAFETY: i < BYTES, in bounds of the local buffer.
        unsafe { std::ptr::write_volatile(buf.as_mut_ptr().add(i), 1) };
        i += 4096;
    }
    std::hint::black_box(&buf);
}

/// Grows the heap by `bytes` and touches every page, then frees it; with [`tune_malloc`] the
/// memory stays in the arena, so later allocations (there should be none on the loop thread)
/// and the telemetry thread reuse present pages.
pub fn prefault_heap(bytes: usize) -> Result<(), SetupError> {
    let mut v: Vec<u8> = Vec::new();
    if v.try_reserve_exact(bytes).is_err() {
        return Err(SetupError::from_errno(
            Step::Prefault,
            libc::ENOMEM,
            bytes as i64,
        ));
    }
    v.resize(bytes, 0);
    for i in (0..bytes).step_by(4096) {
        // SAFETY: i < bytes = v.len().
        unsafe { std::ptr::write_volatile(v.as_mut_ptr().add(i), 1) };
    }
    std::hint::black_box(&v);
    Ok(())
}
