//! `rtd check`: how ready this machine is for the real-time loop, and what to change.

use serde::Serialize;

/// One finding: what was looked at, what was found, whether it is fine, what to do if not.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    pub item: &'static str,
    pub value: String,
    pub ok: bool,
    pub advice: Option<String>,
}

/// Everything `rtd check` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckReport {
    pub findings: Vec<Finding>,
}

impl CheckReport {
    /// True when every finding is fine.
    pub fn ready(&self) -> bool {
        self.findings.iter().all(|f| f.ok)
    }

    /// Human-readable lines, one per finding, advice indented below.
    pub fn render(&self) -> String {
        let mut s = String::new();
        for f in &self.findings {
            s += &format!(
                "[{}] {:<22} {}\n",
                if f.ok { " ok " } else { "WARN" },
                f.item,
                f.value
            );
            if let Some(a) = &f.advice {
                s += &format!("       -> {a}\n");
            }
        }
        s += if self.ready() {
            "ready for real-time operation\n"
        } else {
            "not fully ready (see WARN lines)\n"
        };
        s
    }
}

fn read(path: &str) -> Option<String> {
    std::fs::read_to_string(path)
        .ok()
        .map(|s| s.trim().to_string())
}

/// The effective capability mask of this process (`CapEff` of /proc/self/status).
pub fn effective_caps() -> u64 {
    read("/proc/self/status")
        .and_then(|s| {
            s.lines().find_map(|l| {
                l.strip_prefix("CapEff:")
                    .and_then(|v| u64::from_str_radix(v.trim(), 16).ok())
            })
        })
        .unwrap_or(0)
}

const CAP_IPC_LOCK: u32 = 14;
const CAP_SYS_NICE: u32 = 23;

fn fmt_limit(v: u64) -> String {
    if v == libc::RLIM_INFINITY {
        "unlimited".into()
    } else {
        v.to_string()
    }
}

/// Is the running kernel PREEMPT_RT? (`/sys/kernel/realtime` = 1, or "PREEMPT_RT" in the version.)
pub fn is_preempt_rt() -> (bool, String) {
    let version = read("/proc/sys/kernel/version").unwrap_or_default();
    let flag = read("/sys/kernel/realtime").is_some_and(|v| v == "1");
    (flag || version.contains("PREEMPT_RT"), version)
}

/// Collects the report (reads /proc and /sys only; changes nothing).
pub fn check() -> CheckReport {
    let mut f = Vec::new();
    let (rt, version) = is_preempt_rt();
    f.push(Finding {
        item: "kernel",
        value: version,
        ok: rt,
        advice: (!rt).then(|| {
            "boot a PREEMPT_RT kernel (e.g. linux-image-rt-amd64) for bounded latency".into()
        }),
    });
    // SAFETY: geteuid has no preconditions.
    let euid = unsafe { libc::geteuid() };
    let caps = effective_caps();
    let has = |c: u32| caps & (1u64 << c) != 0;
    let mut memlock = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    let mut rtprio = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: out-parameters we own.
    unsafe {
        libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut memlock);
        libc::getrlimit(libc::RLIMIT_RTPRIO, &mut rtprio);
    }
    let nice_ok = has(CAP_SYS_NICE) || rtprio.rlim_cur >= 80;
    f.push(Finding {
        item: "SCHED_FIFO privilege",
        value: format!(
            "euid {euid}, CAP_SYS_NICE {}, RLIMIT_RTPRIO {}",
            has(CAP_SYS_NICE),
            fmt_limit(rtprio.rlim_cur)
        ),
        ok: nice_ok,
        advice: (!nice_ok)
            .then(|| "grant CAP_SYS_NICE or LimitRTPRIO=80 (see systemd/rtd.service)".into()),
    });
    let lock_ok = has(CAP_IPC_LOCK) || memlock.rlim_cur == libc::RLIM_INFINITY;
    f.push(Finding {
        item: "memory locking",
        value: format!(
            "CAP_IPC_LOCK {}, RLIMIT_MEMLOCK {}",
            has(CAP_IPC_LOCK),
            fmt_limit(memlock.rlim_cur)
        ),
        ok: lock_ok,
        advice: (!lock_ok).then(|| "grant CAP_IPC_LOCK or LimitMEMLOCK=infinity".into()),
    });
    let iso = super::isolated_cpus();
    f.push(Finding {
        item: "isolated CPUs",
        value: if iso.is_empty() {
            "none".into()
        } else {
            format!("{iso:?}")
        },
        ok: !iso.is_empty(),
        advice: iso.is_empty().then(|| {
            "boot with isolcpus=N nohz_full=N rcu_nocbs=N and run the loop there (--cpu N)".into()
        }),
    });
    let mut governors: Vec<String> = std::fs::read_dir("/sys/devices/system/cpu")
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter(|e| {
                    let n = e.file_name();
                    let n = n.to_string_lossy();
                    n.len() > 3
                        && n.starts_with("cpu")
                        && n[3..].bytes().all(|b| b.is_ascii_digit())
                })
                .filter_map(|e| read(&format!("{}/cpufreq/scaling_governor", e.path().display())))
                .collect()
        })
        .unwrap_or_default();
    governors.sort();
    governors.dedup();
    let gov_ok = governors.is_empty() || governors.iter().all(|g| g == "performance");
    f.push(Finding {
        item: "CPU frequency governor",
        value: if governors.is_empty() {
            "no cpufreq (fixed frequency)".into()
        } else {
            governors.join(",")
        },
        ok: gov_ok,
        advice: (!gov_ok)
            .then(|| "set the performance governor: cpupower frequency-set -g performance".into()),
    });
    let mut res = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: out-parameter we own.
    unsafe { libc::clock_getres(libc::CLOCK_MONOTONIC, &mut res) };
    let res_ns = res.tv_sec * 1_000_000_000 + res.tv_nsec;
    f.push(Finding {
        item: "timer resolution",
        value: format!("CLOCK_MONOTONIC {res_ns} ns"),
        ok: res_ns <= 1000,
        advice: (res_ns > 1000)
            .then(|| "enable high-resolution timers (CONFIG_HIGH_RES_TIMERS)".into()),
    });
    let dma = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/cpu_dma_latency");
    f.push(Finding {
        item: "/dev/cpu_dma_latency",
        value: match &dma {
            Ok(_) => "writable".into(),
            Err(e) => e.to_string(),
        },
        ok: dma.is_ok(),
        advice: dma
            .is_err()
            .then(|| "allow write access (DeviceAllow=/dev/cpu_dma_latency rw, udev rule)".into()),
    });
    CheckReport { findings: f }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_names_every_area_and_explains_each_warning() {
        let r = check();
        let items: Vec<_> = r.findings.iter().map(|f| f.item).collect();
        for want in [
            "kernel",
            "SCHED_FIFO privilege",
            "memory locking",
            "isolated CPUs",
            "CPU frequency governor",
            "timer resolution",
        ] {
            assert!(items.contains(&want), "{want} missing from {items:?}");
        }
        assert!(r.findings.iter().all(|f| f.ok || f.advice.is_some()));
        assert_eq!(
            r.ready(),
            r.render().contains("ready for real-time operation")
        );
    }
}
