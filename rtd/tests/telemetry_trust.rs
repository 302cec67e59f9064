//! RELIABILITY.md's telemetry promises, against the `rtd` and `rtd-log` binaries: logging never blocks
//! (a stalled stderr loses no telemetry sample, a command flood writes a bounded number of
//! lines), and telemetry stays available (a same-uid process hogging every slot it can locks
//! out neither the logger nor the stop; a root directory anyone may write is refused).

mod telemetry_common;

use iceoryx2::prelude::*;
use rtd::telemetry::{Command, Sample, services};
use std::io::{Read, Write};
use std::os::fd::OwnedFd;
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Proc, ExitStatus, Stdio};
use std::time::{Duration, Instant};
use telemetry_common::{RigGuard, wait_until};

/// The 1DOF rig's file: 4 measurements, 1 output.
fn rig_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/rig1dof-horizontal.toml")
}

/// A scratch directory for one test's files.
fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("telemetry-trust-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `ctl.bin` for the rig file: a controller holding 0 V (u = −k·(x̂₀ + x̂₁), k = 0); its
/// services are named by [`rtd`]'s `--telemetry-name`.
fn write_ctl(path: &Path) {
    let b = ctl::testing::ArtifactBuilder::new(4, 1, 4, 1)
        .ts(1e-3)
        .integral(false)
        .point(|_, p| {
            p.u0 = vec![0.0];
            p.k_c = ctl::Mat::from_rows(&[&[0.0, 0.0, 0.0, 0.0]]);
            p.k_est = ctl::Mat::scaled_identity(4, 0.5);
        });
    let mut a = b.build();
    ctl::testing::fit_to_rig(&mut a, &model::load_rig(&rig_file()).unwrap());
    ctl::save(path, &a).unwrap();
}

/// `rtd --sim` at the controller's 1 kHz in real time (not `--fast`), as the other process
/// tests run it.
fn rtd(ctl: &Path, rig: &str, extra: &[&str]) -> Proc {
    let mut c = Proc::new(env!("CARGO_BIN_EXE_rtd"));
    let dir = ctl.parent().unwrap();
    c.arg("--controller")
        .arg(ctl)
        .args(["--telemetry-name", rig])
        .arg("--state-dir")
        .arg(dir.join("state"))
        .arg("--lock-dir")
        .arg(dir.join("lock"))
        .arg("--sim")
        .arg(rig_file())
        .args([
            "--allow-non-rt",
            "--overrun-consecutive",
            "0",
            "--overrun-per-second",
            "0",
        ])
        .args(extra)
        .env("RUST_LOG", "info")
        .stdout(Stdio::null());
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } == 0 {
        c.arg("--allow-root");
    }
    c
}

/// `rtd-log` for `rig` until the daemon exits, its summary to `json`.
fn rtd_log(rig: &str, dir: &Path) -> Proc {
    let mut c = Proc::new(env!("CARGO_BIN_EXE_rtd-log"));
    c.args(["--rig", rig, "--until-daemon-exits", "-o"])
        .arg(dir.join("run.csv"))
        .arg("--summary-json")
        .arg(dir.join("summary.json"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

/// Kills the child on drop (a failed assertion must not leave a daemon running).
struct Kill(Child);
impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Kill {
    /// Waits up to `timeout` for the exit; `None` if the child is still running then.
    fn wait_for(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let until = Instant::now() + timeout;
        while Instant::now() < until {
            if let Some(s) = self.0.try_wait().unwrap() {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        None
    }

    /// Everything on the child's piped stderr (after it has exited).
    fn stderr(&mut self) -> String {
        let mut s = String::new();
        if let Some(mut e) = self.0.stderr.take() {
            let _ = e.read_to_string(&mut s);
        }
        s
    }
}

/// A pipe that nobody reads, already full (64 KiB of it): as a journal or a terminal that has
/// stopped taking output. Returns the read end (keep it open: closed, writes would fail fast
/// instead of blocking) and the write end for the child's stderr.
fn stalled_pipe() -> (OwnedFd, OwnedFd) {
    let (r, w) = nix::unistd::pipe().unwrap();
    let raw = std::os::fd::AsRawFd::as_raw_fd(&w);
    // SAFETY: fcntl on a descriptor we own; only the O_NONBLOCK status flag changes.
    let flags = unsafe { libc::fcntl(raw, libc::F_GETFL) };
    assert!(flags >= 0);
    // Non-blocking only while we fill it: the child shares the open file description and must
    // see a blocking pipe, as stderr is.
    assert_eq!(
        unsafe { libc::fcntl(raw, libc::F_SETFL, flags | libc::O_NONBLOCK) },
        0
    );
    let mut f = std::fs::File::from(w.try_clone().unwrap());
    let mut filled = 0;
    loop {
        match f.write(&[b'x'; 4096]) {
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
            Err(e) => panic!("filling the pipe: {e}"),
        }
    }
    assert!(filled >= 4096, "{filled} bytes");
    // SAFETY: as above.
    assert_eq!(unsafe { libc::fcntl(raw, libc::F_SETFL, flags) }, 0);
    (r, w)
}

fn node() -> Node<ipc::Service> {
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

/// The factory of `rig`'s service `leaf`, once the daemon has created it.
fn open_when_up<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    rig: &str,
    leaf: &str,
) -> iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()> {
    let mut f = None;
    assert!(
        wait_until(Duration::from_secs(20), || {
            f = services::open::<T>(node, rig, leaf).unwrap();
            f.is_some()
        }),
        "rtd never created flexarm/{rig}/{leaf}"
    );
    f.unwrap()
}

/// Sends malformed commands (kind 42) on `rig`'s command service as fast as it can until
/// `child` exits; returns how many it sent.
fn flood_until_exit(node: &Node<ipc::Service>, rig: &str, child: &mut Kill) -> u64 {
    let cmd = open_when_up::<Command>(node, rig, "command");
    let client = cmd.publisher_builder().create().unwrap();
    let bad = Command {
        kind: 42,
        id: 1,
        args: [0.0; 4],
    };
    let mut sent = 0;
    let until = Instant::now() + Duration::from_secs(30);
    while child.0.try_wait().unwrap().is_none() && Instant::now() < until {
        for _ in 0..64 {
            if client.send_copy(bad).is_ok() {
                sent += 1;
            }
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    sent
}

fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("rtd-log's summary");
    serde_json::from_str(&text).unwrap()
}

fn cycles(stats: &Path) -> u64 {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(stats).expect("stats json")).unwrap();
    v["cycles"].as_u64().expect("cycles")
}

/// Item 6. rtd's stderr is a full pipe nobody reads while a command flood makes the publisher
/// thread log all it can: today the first log line blocks (72 % of the samples were lost in
/// the original report's run, and the daemon never exits); now every sample reaches rtd-log, the final
/// one included, and rtd exits on time.
#[test]
fn a_stalled_stderr_loses_no_telemetry_sample() {
    let rig = RigGuard::new("stall");
    let dir = scratch("stall");
    let ctl = dir.join("ctl.bin");
    write_ctl(&ctl);
    let stats = dir.join("stats.json");
    let (_never_read, stderr) = stalled_pipe();
    let mut daemon = Kill(
        rtd(
            &ctl,
            &rig.0,
            &["--duration", "2", "--wait-for-subscribers", "1"],
        )
        .arg("--stats-json")
        .arg(&stats)
        .stderr(Stdio::from(stderr))
        .spawn()
        .unwrap(),
    );
    let mut logger = Kill(rtd_log(&rig.0, &dir).spawn().unwrap());
    let node = node();
    let sent = flood_until_exit(&node, &rig.0, &mut daemon);
    let status = daemon.wait_for(Duration::from_secs(20));
    assert!(
        status.is_some(),
        "rtd did not exit: blocked writing to its stalled stderr"
    );
    assert!(status.unwrap().success(), "rtd: {status:?}");
    let logged = logger.wait_for(Duration::from_secs(10));
    let err = logger.stderr();
    assert!(logged.is_some_and(|s| s.success()), "rtd-log: {err}");
    assert!(sent > 1000, "only {sent} commands sent");
    let n = cycles(&stats);
    let s = summary(&dir);
    eprintln!("{sent} commands sent; {n} cycles; rtd-log: {s}");
    assert_eq!(s["lost"], 0, "{s}");
    assert_eq!(s["first_seq"], 0, "{s}");
    assert_eq!(
        s["last_seq"], n,
        "the final sample (seq {n}) reached rtd-log: {s}"
    );
    assert_eq!(s["samples"], n + 1, "{s}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Item 6. A flood of malformed commands (tens of thousands a second) is answered in full
/// but logged at most 10 lines a second per kind, with a "… N more like this" summary, and
/// without ANSI colour since stderr is a pipe; today every rejection is a line (it once
/// measured 450 000 lines in 9 s).
#[test]
fn a_command_flood_writes_a_bounded_number_of_log_lines() {
    let rig = RigGuard::new("flood");
    let dir = scratch("flood");
    let ctl = dir.join("ctl.bin");
    write_ctl(&ctl);
    let mut daemon = Kill(
        rtd(&ctl, &rig.0, &["--duration", "2"])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    // Drained as it comes, so that only the rate limit bounds what is written.
    let mut pipe = daemon.0.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = pipe.read_to_string(&mut s);
        s
    });
    let node = node();
    let sent = flood_until_exit(&node, &rig.0, &mut daemon);
    let status = daemon.wait_for(Duration::from_secs(20));
    let err = reader.join().unwrap();
    assert!(status.is_some_and(|s| s.success()), "{err}");
    let rejected: u64 = err
        .split("commands_rejected: ")
        .nth(1)
        .and_then(|t| t.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no publisher stats in:\n{err}"));
    assert!(
        rejected > 5000,
        "{rejected} of {sent} commands answered: not a flood"
    );
    let lines = err.lines().count();
    let rejections = err.matches("unknown command kind 42").count();
    eprintln!("{sent} commands sent, {rejected} rejected, {lines} log lines");
    assert!(
        lines < 150 && rejections <= 10 * 4,
        "{lines} lines, {rejections} of them rejections, for {rejected} rejected commands:\n{err}"
    );
    assert!(err.contains("more like this in the last"), "{err}");
    assert!(!err.contains('\x1b'), "ANSI colour on a pipe:\n{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Item 8a. A process of the daemon's uid takes every slot it can on the public services —
/// every subscriber of `telemetry`, `events` and `schema`, every publisher of `command` — and
/// floods valid commands to keep the loop's command queue full. Today that locks out rtd-log
/// (no subscriber slot left) and the operator's stop (no publisher slot). rtd-log still
/// records through its own services, and a stop on the stop service ends the run safe.
#[test]
fn a_slot_hog_locks_out_neither_the_logger_nor_the_stop() {
    use rtd::telemetry::{CommandKind, Event, services::SchemaText};
    let rig = RigGuard::new("hog");
    let dir = scratch("hog");
    let ctl = dir.join("ctl.bin");
    write_ctl(&ctl);
    let stats = dir.join("stats.json");
    let mut daemon = Kill(
        rtd(&ctl, &rig.0, &[])
            .arg("--stats-json")
            .arg(&stats)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut pipe = daemon.0.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = pipe.read_to_string(&mut s);
        s
    });
    let hog = node();
    let tel = open_when_up::<Sample>(&hog, &rig.0, "telemetry");
    let ev = open_when_up::<Event>(&hog, &rig.0, "events");
    let sch = open_when_up::<SchemaText>(&hog, &rig.0, "schema");
    let cmd = open_when_up::<Command>(&hog, &rig.0, "command");
    let all = |mut make: Box<dyn FnMut() -> bool>| (0..1000).take_while(|_| make()).count();
    let mut held_tel = Vec::new();
    let mut held_ev = Vec::new();
    let mut held_sch = Vec::new();
    let mut held_cmd = Vec::new();
    let n_tel = all(Box::new(|| {
        tel.subscriber_builder()
            .create()
            .map(|s| held_tel.push(s))
            .is_ok()
    }));
    let n_ev = all(Box::new(|| {
        ev.subscriber_builder()
            .create()
            .map(|s| held_ev.push(s))
            .is_ok()
    }));
    let n_sch = all(Box::new(|| {
        sch.subscriber_builder()
            .create()
            .map(|s| held_sch.push(s))
            .is_ok()
    }));
    let n_cmd = all(Box::new(|| {
        cmd.publisher_builder()
            .create()
            .map(|p| held_cmd.push(p))
            .is_ok()
    }));
    let q = services::Qos::default();
    assert_eq!(
        (n_tel, n_ev, n_sch, n_cmd),
        (
            q.telemetry_subscribers,
            q.telemetry_subscribers,
            q.telemetry_subscribers,
            q.command_publishers
        ),
        "the hog holds every public slot"
    );
    // Valid commands, as fast as it can: the loop's command queue stays full.
    let flood = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
    let flooding = flood.clone();
    let hog_rig = rig.0.clone();
    let flooder = std::thread::spawn(move || {
        let n = node();
        let c = open_when_up::<Command>(&n, &hog_rig, "command");
        // Its own node's publisher: the hog's slots are all taken, so it frees one first.
        let p = loop {
            if let Ok(p) = c.publisher_builder().create() {
                break p;
            }
            std::thread::sleep(Duration::from_millis(1));
        };
        let hold = Command::new(CommandKind::Reference, 7, [0.0; 4]);
        let mut sent = 0u64;
        while flooding.load(std::sync::atomic::Ordering::Relaxed) {
            for _ in 0..32 {
                sent += p.send_copy(hold).is_ok() as u64;
            }
            std::thread::sleep(Duration::from_micros(100));
        }
        sent
    });
    drop(held_cmd.pop());

    // rtd-log gets in and records.
    let mut logger = Kill(rtd_log(&rig.0, &dir).spawn().unwrap());
    let log_tel = open_when_up::<Sample>(&hog, &rig.0, services::LOG_TELEMETRY);
    assert!(
        wait_until(Duration::from_secs(10), || log_tel
            .dynamic_config()
            .number_of_subscribers()
            >= 1),
        "rtd-log never subscribed"
    );
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        logger.0.try_wait().unwrap().is_none(),
        "rtd-log gave up: {}",
        logger.stderr()
    );

    // The operator's stop, on the stop service.
    let stop = open_when_up::<Command>(&hog, &rig.0, services::STOP);
    let op = stop.publisher_builder().create().expect("a stop publisher");
    op.send_copy(Command::new(CommandKind::Stop, 99, [0.0; 4]))
        .unwrap();
    let status = daemon.wait_for(Duration::from_secs(10));
    flood.store(false, std::sync::atomic::Ordering::Relaxed);
    let flooded = flooder.join().unwrap();
    let err = reader.join().unwrap();
    assert!(
        status.is_some_and(|s| s.success()),
        "the stop did not end the run ({status:?}):\n{err}"
    );
    assert!(err.contains("(stop command)"), "{err}");
    assert!(flooded > 1000, "{flooded} commands flooded");
    let logged = logger.wait_for(Duration::from_secs(10));
    let lerr = logger.stderr();
    assert!(logged.is_some_and(|s| s.success()), "rtd-log: {lerr}");
    let s = summary(&dir);
    let n = cycles(&stats);
    assert_eq!(s["lost"], 0, "{s}");
    assert_eq!(s["last_seq"], n, "rtd-log saw the run to its end: {s}");
    assert!(s["samples"].as_u64().unwrap() > 200, "{s}");
    drop((held_tel, held_ev, held_sch, held_cmd));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Item 8b. With `FLEXARM_IOX2_ROOT` the daemon and rtd-log meet in a directory of their own
/// (nothing of theirs under iceoryx2's default root); a root that anyone may write, or that
/// another user owns, is refused with the reason before any service exists.
#[test]
fn the_iceoryx2_root_is_private_and_a_writable_one_is_refused() {
    use std::os::unix::fs::PermissionsExt;
    let rig = RigGuard::new("root");
    let dir = scratch("root");
    let ctl = dir.join("ctl.bin");
    write_ctl(&ctl);
    let stats = dir.join("stats.json");

    // A root the daemon creates itself (mode 0700), shared with rtd-log through the variable.
    let root = dir.join("iox2");
    let mut daemon = Kill(
        rtd(
            &ctl,
            &rig.0,
            &["--duration", "0.5", "--wait-for-subscribers", "1"],
        )
        .arg("--stats-json")
        .arg(&stats)
        .env(rtd::telemetry::root::ENV, &root)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap(),
    );
    let mut logger = Kill(
        rtd_log(&rig.0, &dir)
            .env(rtd::telemetry::root::ENV, &root)
            .spawn()
            .unwrap(),
    );
    let status = daemon.wait_for(Duration::from_secs(20));
    let err = daemon.stderr();
    assert!(status.is_some_and(|s| s.success()), "{err}");
    let logged = logger.wait_for(Duration::from_secs(10));
    assert!(logged.is_some_and(|s| s.success()), "{}", logger.stderr());
    let s = summary(&dir);
    assert_eq!(s["last_seq"], cycles(&stats), "{s}");
    assert_eq!(s["lost"], 0, "{s}");
    let mode = std::fs::metadata(&root).unwrap().permissions().mode() & 0o777;
    // 0700 if the daemon made it, 0750 if rtd-log's iceoryx2 was first.
    assert_eq!(mode & 0o027, 0, "the root is the user's: {mode:o}");
    // The services never existed under the default root.
    let default = node();
    assert!(
        services::open::<Sample>(&default, &rig.0, "telemetry")
            .unwrap()
            .is_none()
    );

    // Pre-created world-writable, as another user could have left /tmp/iceoryx2.
    let open = dir.join("open");
    std::fs::create_dir(&open).unwrap();
    std::fs::set_permissions(&open, std::fs::Permissions::from_mode(0o777)).unwrap();
    let out = rtd(&ctl, &rig.0, &["--duration", "0.2"])
        .env(rtd::telemetry::root::ENV, &open)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "iceoryx2 root directory {}: mode 0777: anyone may write it",
            open.display()
        )),
        "{err}"
    );
    assert_eq!(
        std::fs::read_dir(&open).unwrap().count(),
        0,
        "nothing was created in it"
    );

    // Owned by another user (only root can make one here).
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } == 0 {
        let theirs = dir.join("theirs");
        std::fs::create_dir(&theirs).unwrap();
        std::os::unix::fs::chown(&theirs, Some(65534), Some(65534)).unwrap();
        let out = rtd(&ctl, &rig.0, &["--duration", "0.2"])
            .env(rtd::telemetry::root::ENV, &theirs)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("owned by uid 65534, not by this user"),
            "{err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Item 8b. `examples/subscriber.py` finds the daemon's private root through
/// `FLEXARM_IOX2_ROOT`, as rtd-log does. Skipped, with a message, where python3 cannot import
/// iceoryx2 (telemetry_python installs it).
#[test]
fn the_python_example_finds_a_private_root() {
    let has = Proc::new("python3")
        .args(["-c", "import iceoryx2"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !has {
        eprintln!("SKIPPED: python3 with iceoryx2 is not available");
        return;
    }
    let rig = RigGuard::new("pyroot");
    let dir = scratch("pyroot");
    let ctl = dir.join("ctl.bin");
    write_ctl(&ctl);
    let root = dir.join("iox2");
    let mut daemon = Kill(
        rtd(
            &ctl,
            &rig.0,
            &["--duration", "2", "--wait-for-subscribers", "1"],
        )
        .env(rtd::telemetry::root::ENV, &root)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap(),
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/subscriber.py");
    let out = Proc::new("python3")
        .arg(&script)
        .args([
            "--rig",
            &rig.0,
            "--count",
            "100",
            "--timeout",
            "10",
            "--json",
        ])
        .env(rtd::telemetry::root::ENV, &root)
        .env("IOX2_LOG_LEVEL", "Error")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "subscriber.py: {stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(stdout.trim().lines().last().unwrap()).unwrap();
    assert_eq!(v["received"], 100, "{v}");
    assert_eq!(v["lost"], 0, "{v}");
    let status = daemon.wait_for(Duration::from_secs(20));
    let err = daemon.stderr();
    assert!(status.is_some_and(|s| s.success()), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
