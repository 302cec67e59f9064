//! The daemon's start-up order and report, and the `--stats-json` file.

mod loop_common;

use loop_common::*;
use rtd::daemon::{self, DaemonError, RtOptions, Status, Step};
use rtd::state::State;

/// Records the loop thread's scheduling policy when it arms.
struct Policy(std::sync::Arc<std::sync::Mutex<Option<(i32, i32)>>>);
impl rtd::looping::Observer for Policy {
    fn armed(&mut self) {
        *self.0.lock().unwrap() = Some(rtd::rt::sched::current_policy());
    }
}

/// A 2-measurement, 1-input controller matching [`Plant`], 1 ms period.
fn artifact() -> ctl::Artifact {
    ctl::testing::ArtifactBuilder::new(2, 1, 2, 1)
        .ts(1e-3)
        .build()
}

#[test]
fn fast_run_reports_every_step_in_order_and_writes_the_stats_keys() {
    let log = new_log();
    let stats = std::env::temp_dir().join(format!("rtd-stats-{}.json", std::process::id()));
    let opts = RtOptions {
        duration: Some(0.2),
        fast: true,
        stats_json: Some(stats.clone()),
        ..RtOptions::default()
    };
    let tel = RecTel::default();
    let policy = std::sync::Arc::new(std::sync::Mutex::new(None));
    let s = daemon::run_with_port(
        &artifact(),
        Pd::new(),
        Plant::new(1e-3, log.clone()),
        None,
        "test plant".into(),
        Vec::new(),
        &opts,
        Policy(policy.clone()),
        Some(Box::new(tel.clone())),
    )
    .unwrap();
    assert_eq!(
        *policy.lock().unwrap(),
        Some((libc::SCHED_OTHER, 0)),
        "--fast must never run SCHED_FIFO"
    );
    let order: Vec<Step> = s.steps.iter().map(|r| r.step).collect();
    assert_eq!(
        order,
        Step::ALL[1..].to_vec(),
        "steps 2..10 in the documented order"
    );
    // --fast: no real-time step is attempted.
    for st in [
        Step::LockMemory,
        Step::CpuDmaLatency,
        Step::PinCpu,
        Step::SchedFifo,
    ] {
        let r = s.steps.iter().find(|r| r.step == st).unwrap();
        assert_eq!(r.status, Status::Skipped, "{r}");
    }
    assert_eq!(
        (s.outcome.final_state, s.outcome.cycles),
        (State::Safe, 200)
    );
    assert_eq!(last_output(&log), Some(Op::WriteSafe));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let keys = |v: &serde_json::Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(
        keys(&v),
        [
            "compute_ns",
            "cycles",
            "final_state",
            "latency_ns",
            "overruns"
        ]
    );
    assert_eq!(keys(&v["latency_ns"]), ["max", "p50", "p99", "p999"]);
    assert_eq!(keys(&v["compute_ns"]), ["max", "p50", "p99", "p999"]);
    assert_eq!(v["cycles"], 200);
    assert_eq!(v["final_state"], "safe");
    // Fast mode does not wait: the latency is 0 by definition, compute time is measured.
    assert_eq!(v["latency_ns"]["max"], 0);
    assert!(v["compute_ns"]["max"].as_u64().unwrap() > 0);
    assert_eq!(tel.samples.lock().unwrap().len(), 201);
}

#[test]
fn a_backend_that_does_not_match_the_controller_is_refused_before_any_output() {
    let log = new_log();
    let a = ctl::testing::ArtifactBuilder::new(2, 1, 3, 1)
        .ts(1e-3)
        .build();
    let e = daemon::run_with(
        &a,
        Pd::new(),
        Plant::new(1e-3, log.clone()),
        None,
        String::new(),
        Vec::new(),
        &RtOptions::default(),
        (),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            DaemonError::Mismatch {
                what: "measurements",
                expected: 3,
                got: 2,
                ..
            }
        ),
        "{e}"
    );
    // The message names the controller's measurements, not only how many.
    let names: Vec<&str> = a.measurements.iter().map(|s| s.name.as_str()).collect();
    assert!(e.to_string().contains(&names.join(", ")), "{e}");
    assert!(log.lock().unwrap().is_empty(), "the backend was touched");
}
