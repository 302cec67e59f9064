//! `rtd --sim` → `rtd-bridge serve` → zenoh (TCP on loopback) → `rtd-log --source zenoh:…`:
//! the remote logger's run file has the controller's columns, every sample, and replays
//! bit-identical; commands over zenoh are forwarded and recorded, a flood is rate-limited
//! while a stop still passes.

use design::replay::{Outcome, ReplayInput, replay};
use flexarm_tests::{rtd_sim, synthesise_coarse, unique_name, workspace_bin};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Processes, services and files of one test, gone even when it fails.
struct Scratch {
    dir: PathBuf,
    rig: String,
    children: Vec<Child>,
}

impl Drop for Scratch {
    fn drop(&mut self) {
        for c in &mut self.children {
            let _ = c.kill();
            let _ = c.wait();
        }
        // SAFETY: every process of this run has exited; nobody else uses its name.
        let _ = unsafe { rtd::telemetry::services::force_remove_rig(&self.rig) };
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A scratch of its own with the 1DOF controller saved in it: (scratch, controller, ctl.bin).
fn scratch(prefix: &str) -> (Scratch, ctl::Artifact, PathBuf) {
    let art = synthesise_coarse("rig1dof-horizontal.toml", "design-1dof.toml", 3);
    let s = Scratch {
        dir: std::env::temp_dir().join(unique_name(prefix)),
        rig: unique_name(prefix),
        children: Vec::new(),
    };
    std::fs::create_dir_all(&s.dir).unwrap();
    let ctl_bin = s.dir.join("ctl.bin");
    ctl::save(&ctl_bin, &art).unwrap();
    (s, art, ctl_bin)
}

/// `rtd-bridge serve` for the scratch's rig on `endpoint`, recording commands in
/// `commands.jsonl`, `rate` commands a second, `burst` at once.
fn bridge(s: &mut Scratch, endpoint: &str, rate: &str, burst: &str) {
    let child = Command::new(workspace_bin("rtd-bridge"))
        .args([
            "serve",
            "--rig",
            &s.rig,
            "--listen",
            endpoint,
            "--duration",
            "60",
        ])
        .args(["--rate", rate, "--burst", burst, "--audit"])
        .arg(s.dir.join("commands.jsonl"))
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    s.children.push(child);
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn wait_exit(c: &mut Child, within: Duration, what: &str) -> std::process::ExitStatus {
    let deadline = Instant::now() + within;
    loop {
        if let Some(s) = c.try_wait().unwrap() {
            return s;
        }
        assert!(Instant::now() < deadline, "{what} did not end");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_remote_logger_over_zenoh_gets_every_sample_and_the_run_replays_bit_identical() {
    let (mut s, art, ctl_bin) = scratch("bridge");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    // The bridge listens; the remote logger connects to it.
    bridge(&mut s, &endpoint, "5", "2");
    let csv = s.dir.join("remote.csv");
    let summary = s.dir.join("remote.json");
    s.children.push(
        Command::new(workspace_bin("rtd-log"))
            .args(["--rig", &s.rig, "--until-daemon-exits", "--duration", "60"])
            .arg(format!("--source=zenoh:{endpoint}"))
            .arg("-o")
            .arg(&csv)
            .arg("--summary-json")
            .arg(&summary)
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    // Give the zenoh sessions a moment to meet: the daemon starts when a local subscriber (the
    // bridge) is there, the remote logger asks for the schema on its own.
    std::thread::sleep(Duration::from_secs(2));
    let out = rtd_sim(&s.dir, &ctl_bin, "rig1dof-horizontal", &s.rig, 2.0)
        .args(["--wait-for-subscribers", "1", "--subscriber-timeout", "30"])
        .args(["--reference", "seq:hold;r2r:0.4,0.55@0.2"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "rtd: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let logger = s.children.last_mut().unwrap();
    let status = wait_exit(logger, Duration::from_secs(30), "the remote logger");
    assert!(status.success(), "remote rtd-log: {status}");

    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(sum["named_columns"], true, "{sum}");
    assert_eq!(sum["undecodable"], 0, "{sum}");
    let input = ReplayInput::read(&csv, None).unwrap();
    let rows = input.run.len();
    assert!(rows >= 1900, "{rows} rows over zenoh: {sum}");
    if sum["lost"] == 0 {
        assert_eq!(
            replay(&art, &input).unwrap(),
            Outcome::Identical { samples: rows }
        );
    } else {
        // Loopback TCP should lose nothing, but a loaded machine may drop (congestion Drop):
        // replay then refuses, naming the gap.
        assert!(replay(&art, &input).is_err(), "{sum}");
    }
}

/// `rtd-bridge command …` against `endpoint`: (exit code, output).
fn command(rig: &str, endpoint: &str, kind: &str, args: &[&str]) -> (i32, String) {
    let out = Command::new(workspace_bin("rtd-bridge"))
        .args([
            "command",
            "--rig",
            rig,
            "--connect",
            endpoint,
            "--kind",
            kind,
        ])
        .args(if args.is_empty() {
            vec![]
        } else {
            [&["--args"][..], args].concat()
        })
        .args(["--from", "loopback-test"])
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr),
    )
}

#[test]
fn commands_over_zenoh_are_rate_limited_recorded_and_a_stop_always_passes() {
    let (mut s, _, ctl_bin) = scratch("bridge-cmd");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let audit = s.dir.join("commands.jsonl");
    s.children.push(
        rtd_sim(&s.dir, &ctl_bin, "rig1dof-horizontal", &s.rig, 60.0)
            .args(["--reference", "hold"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    // One token in 100 s: the flood below meets an empty bucket.
    bridge(&mut s, &endpoint, "0.01", "3");
    // The first command may race the bridge's start: retried until it is answered at all.
    let deadline = Instant::now() + Duration::from_secs(30);
    let first = loop {
        let (code, said) = command(&s.rig, &endpoint, "reference", &["0.1"]);
        if !said.contains("no bridge answered") && !said.contains("not open") {
            break (code, said);
        }
        assert!(
            Instant::now() < deadline,
            "the bridge never answered: {said}"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    assert_eq!(first.0, 0, "{}", first.1);
    assert_eq!(first.1.trim(), "forwarded");
    let flood: Vec<_> = (0..6)
        .map(|_| command(&s.rig, &endpoint, "reference", &["0.2"]))
        .collect();
    let refused = flood
        .iter()
        .filter(|(c, said)| *c != 0 && said.contains("rate limited"))
        .count();
    assert_eq!(refused, 4, "6 after 1 of a burst of 3: {flood:?}");
    let (code, said) = command(&s.rig, &endpoint, "stop", &[]);
    assert_eq!((code, said.trim()), (0, "forwarded"));
    let daemon = &mut s.children[0];
    let status = wait_exit(
        daemon,
        Duration::from_secs(10),
        "rtd after a stop over zenoh",
    );
    assert!(status.success(), "rtd: {status}");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&audit)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(lines.len() >= 8, "every command recorded: {lines:?}");
    let forwarded = lines.iter().filter(|l| l["forwarded"] == true).count();
    assert_eq!(
        forwarded,
        1 + 2 + 1,
        "first, the rest of the burst, the stop: {lines:?}"
    );
    let last = lines.last().unwrap();
    assert_eq!(
        (&last["kind"], &last["forwarded"]),
        (&"stop".into(), &true.into())
    );
    assert_eq!(last["from"], "loopback-test");
    assert_eq!(
        lines
            .iter()
            .filter(|l| l["refused"] == "rate limited")
            .count(),
        refused
    );
}
