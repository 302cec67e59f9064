//! Real-time set-up helpers, in the order the daemon calls them: [`lock_memory`],
//! [`prefault_stack`] / [`prefault_heap`], [`hold_cpu_dma_latency`], [`pin_to_cpu`],
//! [`set_fifo`]; plus [`isolated_cpus`], the off-thread [`thread_usage`] reader and
//! [`check`] (`rtd check`).
//!
//! Every helper returns a [`SetupError`] that tells a missing privilege ([`Cause::Permission`],
//! EPERM/EACCES) from a resource limit ([`Cause::Limit`], ENOMEM/EAGAIN or an RLIMIT that is too
//! small) from anything else, and [`SetupError::remedy`] says what to grant. With
//! `--allow-non-rt` the daemon prints the error with its remedy as a warning and continues.

pub mod check;
pub mod cpu;
pub mod memory;
pub mod privilege;
pub mod sched;
pub mod usage;

pub use cpu::{
    CpuDmaLatency, hold_cpu_dma_latency, isolated_cpus, keep_off_cpu, parse_cpu_list, pin_to_cpu,
};
pub use memory::{lock_memory, prefault_heap, prefault_stack, tune_malloc};
pub use sched::{set_fifo, set_normal};
pub use usage::{ThreadUsage, gettid, thread_usage};

use std::fmt;

/// The set-up step that failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    LockMemory,
    Prefault,
    CpuDmaLatency,
    PinCpu,
    SchedFifo,
}

impl Step {
    pub fn name(self) -> &'static str {
        match self {
            Step::LockMemory => "mlockall(MCL_CURRENT | MCL_FUTURE)",
            Step::Prefault => "prefault",
            Step::CpuDmaLatency => "/dev/cpu_dma_latency",
            Step::PinCpu => "pin loop thread",
            Step::SchedFifo => "SCHED_FIFO",
        }
    }
}

/// Why a step failed, as far as it matters for the remedy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cause {
    /// A capability or file permission is missing (EPERM, EACCES).
    Permission,
    /// A resource limit is too small (ENOMEM or EAGAIN from mlockall, RLIMIT_RTPRIO below the
    /// priority).
    Limit,
    /// The request itself is invalid here (EINVAL: no such CPU, priority out of range).
    Invalid,
    /// The kernel does not offer it (ENOENT, ENODEV: no /dev/cpu_dma_latency).
    Unsupported,
    /// Any other errno.
    Other,
}

/// A set-up step failed: which, why (errno) and what to do about it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SetupError {
    pub step: Step,
    pub cause: Cause,
    /// The errno the kernel returned (0 when the failure was found without a syscall).
    pub errno: i32,
    /// Extra number for the message: the memlock limit (bytes), the CPU, the priority.
    pub detail: i64,
}

impl SetupError {
    /// Classifies `errno` returned by `step` (see [`Cause`]).
    pub fn from_errno(step: Step, errno: i32, detail: i64) -> Self {
        let cause = match errno {
            libc::EPERM | libc::EACCES => Cause::Permission,
            libc::ENOMEM | libc::EAGAIN => Cause::Limit,
            libc::EINVAL | libc::ESRCH => Cause::Invalid,
            libc::ENOENT | libc::ENODEV | libc::ENOSYS => Cause::Unsupported,
            _ => Cause::Other,
        };
        SetupError {
            step,
            cause,
            errno,
            detail,
        }
    }

    /// What to grant or change so the step succeeds.
    pub fn remedy(&self) -> String {
        match (self.step, self.cause) {
            (Step::LockMemory, Cause::Permission) => {
                "grant CAP_IPC_LOCK (AmbientCapabilities=CAP_IPC_LOCK) or raise the memlock limit \
                 (LimitMEMLOCK=infinity, or `memlock unlimited` in /etc/security/limits.conf)"
                    .into()
            }
            (Step::LockMemory, Cause::Limit) => format!(
                "the memlock limit ({}) is smaller than the process: set LimitMEMLOCK=infinity \
                 in the unit, `ulimit -l unlimited`, or grant CAP_IPC_LOCK",
                if self.detail < 0 { "unlimited".to_string() } else { format!("{} KiB", self.detail / 1024) }
            ),
            (Step::SchedFifo, Cause::Permission) => format!(
                "grant CAP_SYS_NICE (AmbientCapabilities=CAP_SYS_NICE) or raise RLIMIT_RTPRIO to at \
                 least {} (LimitRTPRIO={} in the unit, `rtprio {}` in limits.conf)",
                self.detail, self.detail, self.detail
            ),
            (Step::SchedFifo, Cause::Limit) => format!(
                "RLIMIT_RTPRIO is below priority {}: set LimitRTPRIO={} or grant CAP_SYS_NICE",
                self.detail, self.detail
            ),
            (Step::SchedFifo, Cause::Invalid) => {
                format!("priority {} is outside 1..=99 for SCHED_FIFO", self.detail)
            }
            (Step::PinCpu, Cause::Invalid) => format!(
                "CPU {} is not online or not in this process's cpuset: pick one of /sys/devices/system/cpu/online \
                 (and CPUAffinity= of the unit)",
                self.detail
            ),
            (Step::PinCpu, Cause::Permission) => {
                "changing the affinity was refused: grant CAP_SYS_NICE or widen the cpuset".into()
            }
            (Step::CpuDmaLatency, Cause::Permission) => {
                "open /dev/cpu_dma_latency needs write access: run as root, or add \
                 DeviceAllow=/dev/cpu_dma_latency rw and a udev rule giving the daemon's group write access"
                    .into()
            }
            (Step::CpuDmaLatency, Cause::Unsupported) => {
                "this kernel has no /dev/cpu_dma_latency (PM QoS): C-state exit latency will add jitter".into()
            }
            (Step::Prefault, _) => "prefaulting failed: check the memlock limit and free memory".into(),
            _ => format!("unexpected errno {}: see the man page of {}", self.errno, self.step.name()),
        }
    }
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.cause {
            Cause::Permission => "missing privilege",
            Cause::Limit => "resource limit",
            Cause::Invalid => "invalid request",
            Cause::Unsupported => "not supported by this kernel",
            Cause::Other => "failed",
        };
        let err = std::io::Error::from_raw_os_error(self.errno);
        write!(f, "{}: {what} ({err}); {}", self.step.name(), self.remedy())
    }
}

impl std::error::Error for SetupError {}

/// The calling thread's errno after a failed libc call.
pub(crate) fn last_errno() -> i32 {
    std::io::Error::last_os_error().raw_os_error().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eperm_and_enomem_are_told_apart_with_their_remedies() {
        let p = SetupError::from_errno(Step::LockMemory, libc::EPERM, 8192 * 1024);
        let l = SetupError::from_errno(Step::LockMemory, libc::ENOMEM, 8192 * 1024);
        assert_eq!(p.cause, Cause::Permission);
        assert_eq!(l.cause, Cause::Limit);
        assert!(
            p.to_string().contains("missing privilege") && p.to_string().contains("CAP_IPC_LOCK")
        );
        assert!(l.to_string().contains("resource limit") && l.to_string().contains("8192 KiB"));
        let f = SetupError::from_errno(Step::SchedFifo, libc::EPERM, 80);
        assert!(f.to_string().contains("CAP_SYS_NICE") && f.to_string().contains("LimitRTPRIO=80"));
        let d = SetupError::from_errno(Step::CpuDmaLatency, libc::EACCES, 0);
        assert_eq!(d.cause, Cause::Permission);
        assert!(d.remedy().contains("DeviceAllow=/dev/cpu_dma_latency"));
        let c = SetupError::from_errno(Step::PinCpu, libc::EINVAL, 7);
        assert!(c.to_string().contains("CPU 7"));
    }
}
