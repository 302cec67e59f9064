//! The set-up helpers against the real kernel, including as an unprivileged user: each child
//! process drops to `nobody` with a chosen limit and reports how the helper classified the
//! failure (EPERM → missing privilege, limit too small → resource limit).

use rtd::looping::{Clock, Monotonic, monotonic_ns};
use rtd::rt::{self, Cause};
use std::time::Duration;

const NOBODY: u32 = 65534;

fn cause_code(c: Cause) -> i32 {
    match c {
        Cause::Permission => 10,
        Cause::Limit => 11,
        Cause::Invalid => 12,
        Cause::Unsupported => 13,
        Cause::Other => 14,
    }
}

/// Forks; the child sets `resource` to `limit`, drops to nobody, runs `f` and exits with its
/// code (0 for Ok). Only syscalls happen in the child (no allocation after fork).
fn in_child_as_nobody(
    resource: libc::__rlimit_resource_t,
    limit: u64,
    f: fn() -> i32,
) -> Option<i32> {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return None; // cannot drop privileges we do not have; the non-root case is the default
    }
    // SAFETY: the child only calls async-signal-safe syscalls and _exit.
    unsafe {
        let pid = libc::fork();
        assert!(pid >= 0);
        if pid == 0 {
            let r = libc::rlimit {
                rlim_cur: limit,
                rlim_max: limit,
            };
            if libc::setrlimit(resource, &r) != 0 {
                libc::_exit(98); // raising a limit needs CAP_SYS_RESOURCE, absent in some containers
            }
            if libc::setgid(NOBODY) != 0 || libc::setuid(NOBODY) != 0 {
                libc::_exit(99);
            }
            libc::_exit(f());
        }
        let mut status = 0;
        libc::waitpid(pid, &mut status, 0);
        assert!(libc::WIFEXITED(status));
        let code = libc::WEXITSTATUS(status);
        assert_ne!(code, 99, "could not drop to nobody");
        (code != 98).then_some(code)
    }
}

fn lock() -> i32 {
    match rt::lock_memory() {
        Ok(()) => 0,
        Err(e) => cause_code(e.cause),
    }
}

fn fifo80() -> i32 {
    match rt::set_fifo(80) {
        Ok(()) => 0,
        Err(e) => cause_code(e.cause),
    }
}

fn dma() -> i32 {
    match rt::hold_cpu_dma_latency(0) {
        Ok(_) => 0,
        Err(e) => cause_code(e.cause),
    }
}

#[test]
fn mlockall_without_privilege_is_permission_with_a_small_limit_is_limit() {
    if let Some(code) = in_child_as_nobody(libc::RLIMIT_MEMLOCK, 0, lock) {
        assert_eq!(code, cause_code(Cause::Permission));
    }
    if let Some(code) = in_child_as_nobody(libc::RLIMIT_MEMLOCK, 64 << 10, lock) {
        assert_eq!(code, cause_code(Cause::Limit));
    }
}

#[test]
fn sched_fifo_without_rtprio_is_permission_with_a_low_rtprio_is_limit() {
    if let Some(code) = in_child_as_nobody(libc::RLIMIT_RTPRIO, 0, fifo80) {
        assert_eq!(code, cause_code(Cause::Permission));
    }
    if let Some(code) = in_child_as_nobody(libc::RLIMIT_RTPRIO, 10, fifo80) {
        assert_eq!(code, cause_code(Cause::Limit));
    }
}

#[test]
fn cpu_dma_latency_as_nobody_is_permission() {
    if !std::path::Path::new("/dev/cpu_dma_latency").exists() {
        return;
    }
    if let Some(code) = in_child_as_nobody(libc::RLIMIT_NOFILE, 64, dma) {
        assert_eq!(code, cause_code(Cause::Permission));
    }
}

#[test]
fn fifo_and_pinning_work_where_permitted_and_bad_requests_are_invalid() {
    assert_eq!(rt::set_fifo(0).unwrap_err().cause, Cause::Invalid);
    assert_eq!(rt::set_fifo(100).unwrap_err().cause, Cause::Invalid);
    assert_eq!(rt::pin_to_cpu(100_000).unwrap_err().cause, Cause::Invalid);
    std::thread::spawn(|| {
        // An offline/nonexistent CPU inside the set size: EINVAL from the kernel.
        assert_eq!(rt::pin_to_cpu(1000).unwrap_err().cause, Cause::Invalid);
        rt::pin_to_cpu(0).unwrap();
        assert_eq!(rt::cpu::current_affinity(), vec![0]);
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } == 0 {
            // Briefly SCHED_FIFO (no work is done under it), then back.
            rt::set_fifo(10).unwrap();
            assert_eq!(rt::sched::current_policy(), (libc::SCHED_FIFO, 10));
            rt::set_normal().unwrap();
        }
    })
    .join()
    .unwrap();
}

#[test]
fn keeping_off_the_loop_cpu_is_inherited_and_never_leaves_no_cpu() {
    std::thread::spawn(|| {
        let all = rt::cpu::current_affinity();
        if all.len() >= 2 {
            let loop_cpu = all[0];
            let kept = rt::keep_off_cpu(loop_cpu).expect("other CPUs exist");
            assert!(!kept.contains(&loop_cpu));
            assert_eq!(kept, all[1..].to_vec());
            // Threads spawned afterwards inherit it.
            let child = std::thread::spawn(rt::cpu::current_affinity)
                .join()
                .unwrap();
            assert_eq!(child, kept);
        }
        // Alone on one CPU, there is nowhere to go: unchanged.
        rt::pin_to_cpu(all[0]).unwrap();
        assert_eq!(rt::keep_off_cpu(all[0]), None);
        assert_eq!(rt::cpu::current_affinity(), vec![all[0]]);
    })
    .join()
    .unwrap();
}

extern "C" fn noop(_: libc::c_int) {}

#[test]
fn a_signal_during_the_sleep_does_not_wake_the_loop_early() {
    // SIGUSR1 with a handler and no SA_RESTART makes clock_nanosleep return EINTR.
    // SAFETY: the handler does nothing; the struct is fully initialised.
    unsafe {
        let mut sa: libc::sigaction = std::mem::zeroed();
        sa.sa_sigaction = noop as *const () as usize;
        libc::sigemptyset(&mut sa.sa_mask);
        libc::sigaction(libc::SIGUSR1, &sa, std::ptr::null_mut());
    }
    let (tx, rx) = std::sync::mpsc::channel();
    let sleeper = std::thread::spawn(move || {
        // SAFETY: pthread_self is valid for the calling thread.
        tx.send(unsafe { libc::pthread_self() }).unwrap();
        let deadline = monotonic_ns() + 100_000_000;
        let once = rtd::looping::sleep_until_once(deadline);
        let deadline2 = monotonic_ns() + 100_000_000;
        (
            once,
            deadline,
            deadline2,
            Monotonic.sleep_until(deadline2),
            monotonic_ns(),
        )
    });
    let t = rx.recv().unwrap();
    for _ in 0..2 {
        std::thread::sleep(Duration::from_millis(30));
        // SAFETY: the thread is alive (it sleeps for 200 ms in total).
        unsafe { libc::pthread_kill(t, libc::SIGUSR1) };
        std::thread::sleep(Duration::from_millis(70));
    }
    let (once, d1, d2, retried, end) = sleeper.join().unwrap();
    assert_eq!(
        once,
        libc::EINTR,
        "the raw call reports EINTR as its return value"
    );
    assert!(
        d2 < d1 + 50_000_000,
        "the first sleep ended early, at the signal"
    );
    assert_eq!(retried, Ok(()));
    assert!(end >= d2, "woke {} ns before the deadline", d2 - end);
}
