//! The `rtd-log` binary against an in-process publisher: header, rows, lost samples, summary
//! JSON, and a clean exit on SIGTERM. The header it writes for an artifact is the one
//! `design simulate` writes for it (`RunSchema::from_artifact`), byte for byte.

mod telemetry_common;

use ctl::run::{Counts, Run as RunCsv, RunSchema};
use iceoryx2::prelude::*;
use rtd::telemetry::{self, Sample, services};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;
use telemetry_common::*;

struct Run {
    child: Child,
    csv: PathBuf,
    summary: PathBuf,
}

impl Drop for Run {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        remove_run_files(&self.csv);
        let _ = std::fs::remove_file(&self.summary);
    }
}

fn spawn_logger(rig: &str, extra: &[&str]) -> Run {
    let dir = std::env::temp_dir();
    let csv = dir.join(format!("{rig}.csv"));
    let summary = dir.join(format!("{rig}.json"));
    let child = Command::new(env!("CARGO_BIN_EXE_rtd-log"))
        .args(["--rig", rig, "-o"])
        .arg(&csv)
        .arg("--summary-json")
        .arg(&summary)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    Run {
        child,
        csv,
        summary,
    }
}

fn sigterm(child: &Child) {
    use nix::sys::signal::{Signal, kill};
    kill(
        nix::unistd::Pid::from_raw(child.id() as i32),
        Signal::SIGTERM,
    )
    .unwrap();
}

/// Waits until `n` subscribers are connected to the rig's telemetry.
fn wait_for_subscribers(rig: &str, n: usize) -> bool {
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    // rtd-log subscribes to the logger's own copy of the telemetry.
    let f = services::open::<Sample>(&node, rig, services::LOG_TELEMETRY)
        .unwrap()
        .unwrap();
    wait_until(Duration::from_secs(4), || {
        f.dynamic_config().number_of_subscribers() >= n
    })
}

/// The group sizes of `telemetry_common::sample`.
fn counts() -> Counts {
    Counts {
        joints: 2,
        measurements: 5,
        inputs: 2,
        states: 8,
        controlled: 4,
        sched: 2,
    }
}

/// An artifact of the shape of `telemetry_common::sample`.
fn artifact() -> ctl::Artifact {
    ctl::testing::ArtifactBuilder::new(8, 2, 5, 2)
        .axis(ctl::AxisVar::Theta2, &[-0.5, 0.5])
        .axis(ctl::AxisVar::Payload, &[0.0, 0.2])
        .build()
}

#[test]
fn writes_header_and_rows_counts_gaps_and_exits_cleanly_on_sigterm() {
    let rig = RigGuard::new("log");
    // Named columns the logger must take from the schema service: what the daemon publishes
    // for its artifact (rtd/src/daemon/runner.rs) and what `design simulate` writes.
    let art = artifact();
    let named = RunSchema::from_artifact(&art);
    assert_eq!(named.counts(), counts());
    let mut cfg = config(&rig.0);
    cfg.csv_header = Some(named.header());
    let (thread, mut rt) = telemetry::start(&cfg).unwrap();
    let run = spawn_logger(&rig.0, &[]);
    assert!(wait_for_subscribers(&rig.0, 1), "rtd-log never subscribed");
    // The logger also waits (up to 100 ms) for the schema; give it that.
    std::thread::sleep(Duration::from_millis(150));

    // 600 cycles; seqs 100..110 and 400 never make it to the ring (as if dropped): 11 lost.
    let missing = |k: u64| (100..110).contains(&k) || k == 400;
    for k in 0..600u64 {
        if !missing(k) {
            assert!(rt.push_sample(&sample(k)));
        }
        if k % 10 == 9 {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    let stats = thread.shutdown().unwrap();
    assert_eq!(stats.samples_published, 589);
    std::thread::sleep(Duration::from_millis(100));
    sigterm(&run.child);
    let mut run = run;
    let out = {
        let status = run.child.wait().unwrap();
        assert!(status.success(), "rtd-log exit on SIGTERM: {status:?}");
        let mut s = String::new();
        use std::io::Read;
        run.child
            .stdout
            .take()
            .unwrap()
            .read_to_string(&mut s)
            .unwrap();
        s
    };
    assert!(out.contains("589 samples, 11 lost"), "{out}");

    let text = std::fs::read_to_string(&run.csv).unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        RunSchema::from_artifact(&art).header(),
        "the header is the artifact's, as design simulate writes it"
    );
    let table = RunCsv::read(&run.csv).unwrap();
    assert_eq!(
        table.schema, named,
        "the header carries the controller's names and units"
    );
    assert_eq!(table.len(), 589);
    let y0 = table.column("y0").unwrap();
    let u1 = table.column("u_u1").unwrap();
    let xhat3 = table.column("xhat_x3").unwrap();
    let sched = table.column("sched_payload").unwrap();
    let t = table.time();
    let expected: Vec<u64> = (0..600).filter(|&k| !missing(k)).collect();
    for (i, &k) in expected.iter().enumerate() {
        assert_eq!(y0[i], k as f64, "row {i} is seq {k}");
        assert_eq!(t[i], k as f64 / 1e3);
        assert_eq!(u1[i], -(k as f64) - 1.0);
        assert_eq!(xhat3[i], 3.0 * k as f64);
        assert_eq!(sched[i], 0.2);
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&run.summary).unwrap()).unwrap();
    assert_eq!(summary["samples"], 589);
    assert_eq!(summary["lost"], 11);
    assert_eq!(summary["first_seq"], 0);
    assert_eq!(summary["last_seq"], 599);
    // wakeup_latency_ns = (seq % 50)·1000 µs over the kept seqs: max 49 µs.
    assert_eq!(summary["latency_ns"]["max"], 49_000);
}

#[test]
fn numbered_columns_without_schema_and_exit_when_the_daemon_leaves() {
    let rig = RigGuard::new("logplain");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    let mut run = spawn_logger(&rig.0, &["--until-daemon-exits", "--duration", "4"]);
    assert!(wait_for_subscribers(&rig.0, 1));
    std::thread::sleep(Duration::from_millis(150));
    for k in 0..50 {
        assert!(rt.push_sample(&sample(k)));
    }
    thread.shutdown().unwrap();
    let status = run.child.wait().unwrap();
    assert!(status.success());
    let table = RunCsv::read(&run.csv).unwrap();
    assert_eq!(
        table.schema,
        RunSchema::generic(counts()),
        "numbered columns of the sample's shape"
    );
    assert_eq!(table.len(), 50);
    assert_eq!(table.column("yc_dj2").unwrap()[49], 2.0);
}

/// While rtd-log waits (up to 1 s) for a header that never comes, three times its queue's worth
/// of samples arrives: it keeps them and loses none.
#[test]
fn samples_during_the_wait_for_the_header_are_kept() {
    let rig = RigGuard::new("logwait");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    let mut run = spawn_logger(&rig.0, &["--until-daemon-exits", "--duration", "10"]);
    assert!(wait_for_subscribers(&rig.0, 1));
    let n = 3 * services::Qos::default().telemetry_buffer as u64;
    for k in 0..n {
        assert!(rt.push_sample(&sample(k)));
        if k % 8 == 7 {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    thread.shutdown().unwrap();
    assert!(run.child.wait().unwrap().success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&run.summary).unwrap()).unwrap();
    assert_eq!(summary["lost"], 0, "{summary}");
    assert_eq!(summary["samples"], n, "{summary}");
    assert_eq!(RunCsv::read(&run.csv).unwrap().len(), n as usize);
}

/// No daemon during the whole --duration: the files say so (a header, an empty summary) and
/// the exit status too (1: nothing was logged), so that a script cannot take it for a run.
#[test]
fn duration_without_daemon_leaves_a_header_an_empty_summary_and_fails() {
    let rig = unique_rig("nolog");
    let mut run = spawn_logger(&rig, &["--duration", "0.3"]);
    let t0 = std::time::Instant::now();
    let status = run.child.wait().unwrap();
    assert_eq!(status.code(), Some(1));
    assert!(t0.elapsed() < Duration::from_secs(3));
    let text = std::fs::read_to_string(&run.csv).unwrap();
    assert_eq!(text.lines().count(), 1, "header only: {text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&run.summary).unwrap()).unwrap();
    assert_eq!(summary["samples"], 0);
    assert!(summary["first_seq"].is_null());
}

#[test]
fn bad_arguments_fail_with_a_message() {
    let out = Command::new(env!("CARGO_BIN_EXE_rtd-log"))
        .args(["--rig", "no/slash", "-o", "/tmp/x.csv", "--duration", "1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("rig name \"no/slash\""),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new(env!("CARGO_BIN_EXE_rtd-log"))
        .args(["-o", "/tmp/x.csv", "--duration=-1"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("--duration -1"));
}
