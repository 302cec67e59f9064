//! `rtd-log` keeps every row it was given: killed and restarted on the same `-o` it
//! overwrites nothing and had every row older than its flush bound on the file; a daemon
//! restart starts a new run file (with the events of each run beside it); a full filesystem
//! leaves whole rows only, the loss counted, and a non-zero exit.

mod telemetry_common;

use ctl::run::{Run as RunCsv, RunSchema};
use rtd::telemetry::{self, Event, EventKind, LoopState};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::Duration;
use telemetry_common::*;

/// A directory of its own for one test's run files, removed (with what is in it) on drop.
struct Dir(PathBuf);

impl Dir {
    fn new(rig: &str) -> Dir {
        let d = std::env::temp_dir().join(format!("rtdlog-{rig}"));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// An `rtd-log` child; killed on drop.
struct Logger(Child);

impl Logger {
    fn spawn(rig: &str, csv: &Path, summary: &Path) -> Logger {
        let child = Command::new(env!("CARGO_BIN_EXE_rtd-log"))
            .args(["--rig", rig, "--duration", "60", "-o"])
            .arg(csv)
            .arg("--summary-json")
            .arg(summary)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        Logger(child)
    }

    fn signal(&self, sig: nix::sys::signal::Signal) {
        nix::sys::signal::kill(nix::unistd::Pid::from_raw(self.0.id() as i32), sig).unwrap();
    }

    /// Waits (≤ 10 s) for the exit; its status and stderr.
    fn wait(mut self) -> (ExitStatus, String) {
        let ended = wait_until(Duration::from_secs(10), || {
            self.0.try_wait().unwrap().is_some()
        });
        assert!(ended, "rtd-log did not end");
        let status = self.0.wait().unwrap();
        let mut err = String::new();
        self.0
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        (status, err)
    }
}

impl Drop for Logger {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn summary(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Every line of `text` is whole: the file ends with a newline and every row has the
/// header's number of cells.
fn assert_whole_lines(text: &str, what: &str) {
    assert!(
        text.ends_with('\n'),
        "{what} ends mid-row: …{:?}",
        tail(text)
    );
    let mut lines = text.lines();
    let cells = lines.next().expect("a header").split(',').count();
    for (i, l) in lines.enumerate() {
        assert_eq!(l.split(',').count(), cells, "{what}: line {} {l:?}", i + 2);
    }
}

fn tail(text: &str) -> &str {
    &text[text.len().saturating_sub(60)..]
}

/// The publisher with the named header (as the daemon publishes it), waiting for `n` loggers.
fn publisher(rig: &str, n: usize) -> (telemetry::TelemetryThread, telemetry::RtTelemetry) {
    let mut cfg = config(rig);
    cfg.csv_header = Some(schema().header());
    let (thread, rt) = telemetry::start(&cfg).unwrap();
    let seen = thread.wait_for_subscribers(n, Duration::from_secs(5), || false);
    assert_eq!(seen, n, "rtd-log never subscribed");
    (thread, rt)
}

/// The named schema of `telemetry_common::sample`'s shape.
fn schema() -> RunSchema {
    RunSchema::from_artifact(
        &ctl::testing::ArtifactBuilder::new(8, 2, 5, 2)
            .axis(ctl::AxisVar::Theta2, &[-0.5, 0.5])
            .axis(ctl::AxisVar::Payload, &[0.0, 0.2])
            .build(),
    )
}

/// Pushes samples `seqs` at about 10 per ms.
fn push(rt: &mut telemetry::RtTelemetry, seqs: std::ops::Range<u64>) {
    for k in seqs {
        assert!(rt.push_sample(&sample(k)));
        if k % 10 == 9 {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// The seqs of a run file's rows (`y0 = seq` in `telemetry_common::sample`).
fn seqs(csv: &Path) -> Vec<u64> {
    let run = RunCsv::read(csv).unwrap();
    assert_eq!(run.cut, None, "{}: a row cut short", csv.display());
    run.column("y0")
        .unwrap()
        .iter()
        .map(|&v| v as u64)
        .collect()
}

/// The rows of `csv` are exactly seqs `want`.
fn assert_rows(csv: &Path, want: std::ops::Range<u64>, what: &str) {
    let got = seqs(csv);
    assert!(
        got.iter().copied().eq(want.clone()),
        "{what}: {}: {} rows (seq {:?}..={:?}), expected seq {want:?}",
        csv.display(),
        got.len(),
        got.first(),
        got.last()
    );
}

/// SIGKILL 400 ms after the last sample (four times the 100 ms bound): every row is on the
/// file, whole. A new logger on the same `-o` leaves that file as it was and writes
/// `run.1.csv`.
#[test]
fn killed_and_restarted_on_the_same_output_it_keeps_every_row_of_the_first() {
    let rig = RigGuard::new("logkill");
    let dir = Dir::new(&rig.0);
    let csv = dir.0.join("run.csv");
    let first = Logger::spawn(&rig.0, &csv, &dir.0.join("first.json"));
    let (thread, mut rt) = publisher(&rig.0, 1);
    std::thread::sleep(Duration::from_millis(100));
    push(&mut rt, 0..1000);
    std::thread::sleep(Duration::from_millis(400));
    first.signal(nix::sys::signal::Signal::SIGKILL);
    let _ = first.wait();

    let text = std::fs::read_to_string(&csv).unwrap();
    assert_whole_lines(&text, "the killed logger's run.csv");
    assert_rows(
        &csv,
        0..1000,
        "every row older than the flush bound is on the file",
    );

    let second = Logger::spawn(&rig.0, &csv, &dir.0.join("second.json"));
    assert_eq!(
        thread.wait_for_subscribers(1, Duration::from_secs(5), || false),
        1
    );
    std::thread::sleep(Duration::from_millis(100));
    push(&mut rt, 1000..1500);
    std::thread::sleep(Duration::from_millis(200));
    second.signal(nix::sys::signal::Signal::SIGTERM);
    let (status, err) = second.wait();
    assert!(status.success(), "{status:?}: {err}");
    thread.shutdown().unwrap();

    assert_eq!(
        std::fs::read_to_string(&csv).unwrap(),
        text,
        "run.csv untouched by the second logger"
    );
    let next = dir.0.join("run.1.csv");
    assert_rows(&next, 1000..1500, "the second logger's rows");
    let s = summary(&dir.0.join("second.json"));
    assert_eq!(s["runs"][0]["csv"], next.display().to_string(), "{s}");
    assert_eq!((&s["rows"], &s["rows_unwritten"]), (&500.into(), &0.into()));
}

/// Two daemon runs one after the other (two publisher nodes, seq from 0 each time) under one
/// logger: two run files whose time increases, each with its own events beside it.
#[test]
fn a_daemon_restart_starts_a_new_run_file_with_its_events() {
    let rig = RigGuard::new("logrestart");
    let dir = Dir::new(&rig.0);
    let csv = dir.0.join("run.csv");
    let json = dir.0.join("s.json");
    let logger = Logger::spawn(&rig.0, &csv, &json);
    for (run, n) in [(0, 300u64), (1, 200)] {
        let (thread, mut rt) = publisher(&rig.0, 1);
        std::thread::sleep(Duration::from_millis(50));
        let start = Event::new(EventKind::StateChanged, LoopState::Running, 0, 0, "running");
        assert!(rt.push_event(start));
        push(&mut rt, 0..n);
        let end = Event::new(EventKind::Fault, LoopState::Fault, 4, n - 1, "JOINT_OUT");
        assert!(rt.push_event(end), "run {run}");
        thread.shutdown().unwrap();
    }
    std::thread::sleep(Duration::from_millis(200));
    logger.signal(nix::sys::signal::Signal::SIGTERM);
    let (status, err) = logger.wait();
    assert!(status.success(), "{status:?}: {err}");

    let second = dir.0.join("run.1.csv");
    assert_rows(&csv, 0..300, "the first daemon run");
    assert_rows(&second, 0..200, "the second daemon run");
    assert_eq!(
        RunCsv::read(&second).unwrap().schema,
        schema(),
        "the second run's header is the one its daemon published"
    );
    for (events, last) in [("run.events.jsonl", 299), ("run.1.events.jsonl", 199)] {
        let text = std::fs::read_to_string(dir.0.join(events)).unwrap();
        let lines: Vec<serde_json::Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 2, "{events}: {text}");
        assert_eq!(
            (&lines[0]["kind"], &lines[0]["state"]),
            (&"state_changed".into(), &"running".into())
        );
        assert_eq!(
            (&lines[1]["kind"], &lines[1]["seq"], &lines[1]["reason"]),
            (&"fault".into(), &last.into(), &"JOINT_OUT".into()),
            "{events}"
        );
    }
    let s = summary(&json);
    assert_eq!(
        (&s["restarts"], &s["rows"], &s["lost"]),
        (&1.into(), &500.into(), &0.into())
    );
    assert_eq!(s["runs"].as_array().unwrap().len(), 2, "{s}");
}

/// Mounts a 256 KiB tmpfs on a directory of its own; unmounts and removes it on drop.
struct SmallFs(PathBuf);

impl SmallFs {
    /// `None` (with the reason) when this process may not mount.
    fn mount(rig: &str) -> Result<SmallFs, String> {
        if !nix::unistd::geteuid().is_root() {
            return Err("not root".into());
        }
        let d = std::env::temp_dir().join(format!("rtdlog-fs-{rig}"));
        std::fs::create_dir_all(&d).unwrap();
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=256k", "tmpfs"])
            .arg(&d)
            .output()
            .map_err(|e| format!("mount: {e}"))?;
        if !out.status.success() {
            let _ = std::fs::remove_dir(&d);
            return Err(format!(
                "mount: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        Ok(SmallFs(d))
    }
}

impl Drop for SmallFs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir(&self.0);
    }
}

/// 5000 rows (≈ 750 KB) into 256 KiB: the file ends at its last whole row, the rows that did
/// not fit are counted in the summary and on stderr, and rtd-log exits non-zero.
#[test]
fn a_full_filesystem_leaves_whole_rows_counts_the_loss_and_exits_non_zero() {
    let rig = RigGuard::new("logfull");
    let fs = match SmallFs::mount(&rig.0) {
        Ok(fs) => fs,
        Err(why) => {
            eprintln!("SKIPPED: a full filesystem needs a small tmpfs ({why})");
            return;
        }
    };
    let dir = Dir::new(&rig.0);
    let csv = fs.0.join("run.csv");
    let json = dir.0.join("s.json");
    let logger = Logger::spawn(&rig.0, &csv, &json);
    let (thread, mut rt) = publisher(&rig.0, 1);
    std::thread::sleep(Duration::from_millis(100));
    push(&mut rt, 0..5000);
    let (status, err) = logger.wait();
    thread.shutdown().unwrap();

    assert_eq!(status.code(), Some(1), "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_whole_lines(&text, "run.csv on the full filesystem");
    let rows = seqs(&csv);
    assert!(!rows.is_empty() && rows.len() < 5000, "{} rows", rows.len());
    assert!(
        rows.iter().copied().eq(0..rows.len() as u64),
        "rows in order from seq 0"
    );
    let s = summary(&json);
    assert_eq!(s["rows"], rows.len(), "{s}");
    let unwritten = s["rows_unwritten"].as_u64().unwrap();
    assert!(unwritten > 0, "{s}");
    assert_eq!(
        s["samples"].as_u64().unwrap(),
        rows.len() as u64 + unwritten,
        "every sample received is on the file or counted: {s}"
    );
    eprintln!(
        "256 KiB tmpfs: {} rows on the file, {unwritten} counted unwritten; stderr: {}",
        rows.len(),
        err.trim()
    );
    let why = s["write_error"].as_str().unwrap();
    assert!(why.contains("No space left on device"), "{why}");
    assert!(
        err.contains("No space left on device") && err.contains(&format!("{unwritten} rows and")),
        "{err}"
    );
}
