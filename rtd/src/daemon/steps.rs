//! The start-up steps, how each one's result is reported, and the `--allow-non-rt` policy.

use crate::rt::SetupError;
use std::fmt;

/// The start-up steps in the order the daemon runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    LoadController,
    OpenBackend,
    Preallocate,
    LockMemory,
    Prefault,
    CpuDmaLatency,
    PinCpu,
    SchedFifo,
    Telemetry,
    Arm,
}

impl Step {
    pub const ALL: [Step; 10] = [
        Step::LoadController,
        Step::OpenBackend,
        Step::Preallocate,
        Step::LockMemory,
        Step::Prefault,
        Step::CpuDmaLatency,
        Step::PinCpu,
        Step::SchedFifo,
        Step::Telemetry,
        Step::Arm,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Step::LoadController => "load and validate controller",
            Step::OpenBackend => "open I/O backend",
            Step::Preallocate => "preallocate buffers",
            Step::LockMemory => "lock memory",
            Step::Prefault => "prefault stack and heap",
            Step::CpuDmaLatency => "hold /dev/cpu_dma_latency at 0",
            Step::PinCpu => "pin loop thread",
            Step::SchedFifo => "SCHED_FIFO on loop thread",
            Step::Telemetry => "iceoryx2 clean-up and services",
            Step::Arm => "arm",
        }
    }

    /// 1-based position in [`Step::ALL`].
    pub fn number(self) -> usize {
        Step::ALL.iter().position(|s| *s == self).unwrap_or(0) + 1
    }
}

/// How a step went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    /// Failed, continued under `--allow-non-rt`.
    Degraded,
    /// Not done (`--fast`, telemetry off, nothing to do).
    Skipped,
}

/// One line of the start-up report.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StepReport {
    pub step: Step,
    pub status: Status,
    pub detail: String,
}

impl fmt::Display for StepReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let tag = match self.status {
            Status::Ok => "ok",
            Status::Degraded => "DEGRADED",
            Status::Skipped => "skipped",
        };
        write!(
            f,
            "[{:>2}/10] {:<34} {tag}: {}",
            self.step.number(),
            self.step.name(),
            self.detail
        )
    }
}

impl StepReport {
    pub fn ok(step: Step, detail: impl Into<String>) -> Self {
        StepReport {
            step,
            status: Status::Ok,
            detail: detail.into(),
        }
    }

    pub fn skipped(step: Step, detail: impl Into<String>) -> Self {
        StepReport {
            step,
            status: Status::Skipped,
            detail: detail.into(),
        }
    }
}

/// Applies the `--allow-non-rt` policy to a real-time set-up result: success is `ok`; a failure
/// is refused (`Err`, the daemon stops with the remedy) unless `allow_non_rt`, when it becomes a
/// `DEGRADED` line that carries the remedy and a warning that timing is not guaranteed.
pub fn degrade(
    step: Step,
    r: Result<String, SetupError>,
    allow_non_rt: bool,
) -> Result<StepReport, SetupError> {
    match r {
        Ok(detail) => Ok(StepReport::ok(step, detail)),
        Err(e) if allow_non_rt => Ok(StepReport {
            step,
            status: Status::Degraded,
            detail: format!(
                "{e} — continuing without it (--allow-non-rt): deadlines are not guaranteed"
            ),
        }),
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rt::{self, Cause};

    #[test]
    fn allow_non_rt_turns_refusals_into_warnings_that_keep_the_remedy() {
        let eperm = rt::SetupError::from_errno(rt::Step::SchedFifo, libc::EPERM, 80);
        let refused = degrade(Step::SchedFifo, Err(eperm), false).unwrap_err();
        assert_eq!(refused.cause, Cause::Permission);
        let warned = degrade(Step::SchedFifo, Err(eperm), true).unwrap();
        assert_eq!(warned.status, Status::Degraded);
        assert!(warned.detail.contains("CAP_SYS_NICE") && warned.detail.contains("--allow-non-rt"));
        let limit = rt::SetupError::from_errno(rt::Step::LockMemory, libc::ENOMEM, 65536);
        let w = degrade(Step::LockMemory, Err(limit), true).unwrap();
        assert!(w.detail.contains("resource limit") && w.detail.contains("LimitMEMLOCK=infinity"));
        assert_eq!(
            degrade(Step::PinCpu, Ok("cpu 1".into()), false)
                .unwrap()
                .status,
            Status::Ok
        );
        assert_eq!(Step::Arm.number(), 10);
        assert!(w.to_string().starts_with("[ 4/10] lock memory"));
    }
}
