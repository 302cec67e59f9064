//! CPUs: isolated-CPU detection, pinning the calling thread, and the PM QoS request that keeps
//! CPUs out of deep C-states.

use super::{SetupError, Step, last_errno};
use std::fs::File;
use std::io::Write;

/// Parses a kernel CPU list (`"2-3,6"`, empty for none); `None` on malformed text.
pub fn parse_cpu_list(text: &str) -> Option<Vec<usize>> {
    let mut out = Vec::new();
    for part in text.trim().split(',').filter(|p| !p.is_empty()) {
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (usize, usize) = (a.trim().parse().ok()?, b.trim().parse().ok()?);
                if a > b || b - a > 4096 {
                    return None;
                }
                out.extend(a..=b);
            }
            None => out.push(part.trim().parse().ok()?),
        }
    }
    Some(out)
}

/// CPUs named by `/sys/devices/system/cpu/isolated` (`isolcpus=`), empty if none or unreadable.
pub fn isolated_cpus() -> Vec<usize> {
    std::fs::read_to_string("/sys/devices/system/cpu/isolated")
        .ok()
        .and_then(|t| parse_cpu_list(&t))
        .unwrap_or_default()
}

/// Pins the calling thread to `cpu` alone.
pub fn pin_to_cpu(cpu: usize) -> Result<(), SetupError> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(SetupError::from_errno(
            Step::PinCpu,
            libc::EINVAL,
            cpu as i64,
        ));
    }
    // SAFETY: cpu_set_t is plain data; CPU_SET is in bounds (checked above); pid 0 = caller.
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(SetupError::from_errno(
            Step::PinCpu,
            last_errno(),
            cpu as i64,
        ))
    }
}

/// Moves the calling thread off `cpu`, onto the rest of the CPUs it may run on, so that the
/// threads it spawns afterwards (telemetry publisher, supervisor, statistics, iceoryx2's own)
/// inherit an affinity that leaves the loop's CPU to the loop: a non-RT thread inside a
/// non-preemptible kernel section on that CPU delays the loop's wake-up on a non-PREEMPT_RT
/// kernel. Returns the CPUs kept, or `None` (affinity unchanged) when `cpu` is the only one.
pub fn keep_off_cpu(cpu: usize) -> Option<Vec<usize>> {
    let rest: Vec<usize> = current_affinity()
        .into_iter()
        .filter(|&c| c != cpu)
        .collect();
    if rest.is_empty() {
        return None;
    }
    // SAFETY: as in pin_to_cpu; every CPU in `rest` came from sched_getaffinity, so in bounds.
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in &rest {
            libc::CPU_SET(c, &mut set);
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    (rc == 0).then_some(rest)
}

/// The CPUs the calling thread may run on.
pub fn current_affinity() -> Vec<usize> {
    // SAFETY: as in pin_to_cpu; sched_getaffinity fills the set we own.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

/// An open `/dev/cpu_dma_latency` holding a PM QoS request; the request lasts as long as the
/// file is open (dropping this releases it).
#[derive(Debug)]
pub struct CpuDmaLatency {
    _file: File,
    pub microseconds: i32,
}

/// Writes `microseconds` (0: stay in C0) to `/dev/cpu_dma_latency` and keeps it open.
pub fn hold_cpu_dma_latency(microseconds: i32) -> Result<CpuDmaLatency, SetupError> {
    hold_at("/dev/cpu_dma_latency", microseconds)
}

pub(crate) fn hold_at(path: &str, microseconds: i32) -> Result<CpuDmaLatency, SetupError> {
    let err = |e: std::io::Error| {
        SetupError::from_errno(
            Step::CpuDmaLatency,
            e.raw_os_error().unwrap_or(libc::EIO),
            microseconds.into(),
        )
    };
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(err)?;
    // The interface takes a binary s32.
    f.write_all(&microseconds.to_ne_bytes()).map_err(err)?;
    Ok(CpuDmaLatency {
        _file: f,
        microseconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_lists_parse_like_the_kernel_writes_them() {
        assert_eq!(parse_cpu_list("").unwrap(), Vec::<usize>::new());
        assert_eq!(parse_cpu_list("\n").unwrap(), Vec::<usize>::new());
        assert_eq!(parse_cpu_list("3\n").unwrap(), vec![3]);
        assert_eq!(parse_cpu_list("1-3,6").unwrap(), vec![1, 2, 3, 6]);
        assert!(parse_cpu_list("3-1").is_none());
        assert!(parse_cpu_list("x").is_none());
    }

    #[test]
    fn missing_dma_latency_file_is_unsupported() {
        let e = hold_at("/nonexistent/cpu_dma_latency", 0).unwrap_err();
        assert_eq!(e.cause, super::super::Cause::Unsupported);
    }
}
