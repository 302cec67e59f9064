//! `--allow-non-rt` as an unprivileged user: the test binary re-runs itself as `nobody`
//! (when run as root; otherwise it already is unprivileged) and runs the daemon for 0.1 s in
//! real-time pacing. Without the flag the daemon refuses with what to grant; with it, every
//! real-time step that fails is reported DEGRADED with its classification and the run ends safe.

mod loop_common;

use loop_common::*;
use rtd::daemon::{self, RtOptions, Status, Step};
use std::os::unix::process::CommandExt;
use std::process::Command;

const CHILD: &str = "RTD_NON_ROOT_CHILD";

fn child_main(allow: bool) {
    let log = new_log();
    let a = ctl::testing::ArtifactBuilder::new(2, 1, 2, 1)
        .ts(1e-3)
        .build();
    let opts = RtOptions {
        duration: Some(0.1),
        allow_non_rt: allow,
        overrun: rtd::looping::OverrunPolicy {
            max_consecutive: 0,
            max_per_second: 0,
        },
        ..RtOptions::default()
    };
    let r = daemon::run_with_port(
        &a,
        Pd::new(),
        Plant::new(1e-3, log.clone()),
        None,
        "plant".into(),
        Vec::new(),
        &opts,
        (),
        Some(Box::new(RecTel::default())),
    );
    match r {
        Ok(s) => {
            for st in &s.steps {
                println!("STEP {:?} {:?} {}", st.step, st.status, st.detail);
            }
            println!(
                "FINAL {} {:?}",
                s.outcome.final_state.name(),
                last_output(&log)
            );
        }
        Err(e) => println!("ERROR {e}"),
    }
}

fn run_child(test: &str) -> String {
    let mut cmd = Command::new(std::env::current_exe().unwrap());
    cmd.args([test, "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, "1");
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } == 0 {
        cmd.uid(65534).gid(65534);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn child_allow() {
    if std::env::var_os(CHILD).is_some() {
        child_main(true);
    }
}

#[test]
fn child_refuse() {
    if std::env::var_os(CHILD).is_some() {
        child_main(false);
    }
}

#[test]
fn without_privileges_the_daemon_refuses_or_with_allow_non_rt_degrades() {
    if std::env::var_os(CHILD).is_some() {
        return;
    }
    // SAFETY: geteuid has no preconditions.
    let dropped = unsafe { libc::geteuid() } == 0; // we switch to nobody: outcomes are known
    let out = run_child("child_allow");
    let line = |step: Step| {
        out.lines()
            .find(|l| l.starts_with(&format!("STEP {step:?} ")))
            .unwrap_or_else(|| panic!("{out}"))
            .to_string()
    };
    let degraded = format!(" {:?} ", Status::Degraded);
    let classified = |l: &str| {
        ["missing privilege", "resource limit", "not supported"]
            .iter()
            .any(|c| l.contains(c))
            && l.contains("--allow-non-rt")
    };
    for step in [Step::LockMemory, Step::CpuDmaLatency, Step::SchedFifo] {
        let l = line(step);
        // Each real-time step either worked (some CI runners grant rlimits) or is reported
        // DEGRADED with its classification, its remedy and the warning.
        assert!(
            l.contains(" Ok ") || (l.contains(&degraded) && classified(&l)),
            "{l}"
        );
    }
    if dropped {
        let fifo = line(Step::SchedFifo);
        assert!(
            fifo.contains(&degraded)
                && fifo.contains("missing privilege")
                && fifo.contains("CAP_SYS_NICE"),
            "{fifo}"
        );
        let dma = line(Step::CpuDmaLatency);
        assert!(
            dma.contains(&degraded) && dma.contains("missing privilege"),
            "{dma}"
        );
    }
    if out.contains(&degraded) {
        // Without the flag the same run is refused, naming what to grant.
        let refused = run_child("child_refuse");
        assert!(
            refused.contains("ERROR real-time set-up refused"),
            "{refused}"
        );
        assert!(refused.contains("--allow-non-rt"), "{refused}");
        assert!(
            [
                "CAP_IPC_LOCK",
                "CAP_SYS_NICE",
                "cpu_dma_latency",
                "LimitMEMLOCK"
            ]
            .iter()
            .any(|g| refused.contains(g)),
            "{refused}"
        );
    }
    assert!(out.contains("FINAL safe Some(WriteSafe)"), "{out}");
}
