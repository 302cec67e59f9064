//! Process-level faults: SIGTERM and SIGINT in mid-motion (each in a child process of this
//! test binary, since a signal reaches the whole process), SIGKILL of `rtd` followed by a
//! restart, and `ctl.bin` replaced while `rtd` runs (ignored until a restart, which validates
//! the new file like any other).

use crate::common::*;
use crate::telemetry_common::{RigGuard, dead_node_named, wait_until};
use iceoryx2::prelude::*;
use rtd::daemon::{self, RtOptions};
use rtd::state::{State, StopReason};
use rtd::telemetry::{EventKind, Sample, services};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// A 1 ms real-time in-process run until `sig` arrives 300 cycles in (SCHED_FIFO 10 where
/// this process may: the loop sleeps every period).
fn signal_mid_motion(sig: libc::c_int) {
    // 1 V: the held reference's following-error bound (0.5 rad at 0.54 rad/s) leaves ~0.9 s
    // for the signal to arrive.
    let a = artifact(1.0, 0.0);
    let (r, log) = rec();
    let opts = RtOptions {
        duration: None,
        fast: false,
        priority: 10,
        ..fast(0)
    };
    let tel = crate::loop_common::RecTel::default();
    let seen = tel.seen.clone();
    let killer = std::thread::spawn(move || {
        // Once the loop runs (the handler is installed before the first cycle).
        let running = wait_until(Duration::from_secs(20), || {
            seen.load(std::sync::atomic::Ordering::SeqCst) >= 300
        });
        // SAFETY: signalling our own process (this child runs this case alone).
        unsafe { libc::kill(libc::getpid(), sig) };
        running
    });
    let s = daemon::run_with_port(
        &a,
        law(&a),
        r,
        None,
        "sim+rec".into(),
        Vec::new(),
        &opts,
        (),
        Some(Box::new(tel.clone())),
    )
    .unwrap();
    assert!(killer.join().unwrap(), "the loop never ran 300 cycles");
    assert_eq!(
        (s.outcome.final_state, s.outcome.stop, s.outcome.fault),
        (State::Safe, StopReason::Signal, 0)
    );
    assert_eq!(s.supervisor.signal, Some(sig));
    // The stop was announced with its reason; no fault.
    let states: Vec<(u32, String)> = tel
        .events_of(EventKind::StateChanged)
        .iter()
        .map(|e| (e.state, e.reason_str().into_owned()))
        .collect();
    assert!(
        states.contains(&(State::Stopping as u32, "signal".into())),
        "{states:?}"
    );
    assert!(tel.events_of(EventKind::Fault).is_empty());
    // In motion when the signal came: the last controller output was the 1 V drive.
    let ops = log.lock().unwrap().clone();
    let last_write = ops.iter().rev().find_map(|o| match o {
        crate::loop_common::Op::Write(u) => Some(u[0]),
        _ => None,
    });
    assert_eq!(last_write, Some(1.0));
    assert_ends_safe(&log);
    assert_final_sample(&tel, State::Safe);
    let samples = tel.samples.lock().unwrap();
    assert!(samples.len() > 100, "{} samples", samples.len());
    assert!(
        samples.windows(2).all(|w| w[1].seq == w[0].seq + 1),
        "the log is complete"
    );
}

#[test]
fn sigterm_mid_motion_stops_safe() {
    if isolated("process::sigterm_mid_motion_stops_safe") {
        signal_mid_motion(libc::SIGTERM);
    }
}

#[test]
fn sigint_mid_motion_stops_safe() {
    if isolated("process::sigint_mid_motion_stops_safe") {
        signal_mid_motion(libc::SIGINT);
    }
}

/// A scratch directory for the files of an `rtd` run.
pub(crate) fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fault-matrix-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `ctl.bin` for the rig file: the constant-drive controller of `u0` volts (a few [`CREEP_V`]
/// at most, for runs of more than ~0.3 s; its services are named by `--telemetry-name`).
pub(crate) fn write_ctl(path: &Path, u0: f64) {
    ctl::save(path, &bound_artifact(u0, 0.0)).unwrap();
}

/// `rtd --sim` in real time at normal priority (as a dry run from whatever user runs the test).
pub(crate) fn rtd(ctl: &Path, extra: &[&str]) -> Command {
    rtd_on(ctl, false, extra)
}

/// The same against the rig file's `[io]` map on `/dev/comedi0` if `comedi`, else `--sim`.
/// The latch and the owner locks live in `state/` and `lock/` beside `ctl`, so that runs from
/// one scratch directory share them and other tests' runs do not.
pub(crate) fn rtd_on(ctl: &Path, comedi: bool, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rtd"));
    c.arg("--controller").arg(ctl);
    if comedi {
        c.args(["--comedi", "/dev/comedi0", "--rig"]);
    } else {
        c.arg("--sim");
    }
    c.arg(rig_file())
        .args([
            "--allow-non-rt",
            "--overrun-consecutive",
            "0",
            "--overrun-per-second",
            "0",
        ])
        .arg("--state-dir")
        .arg(state_dir(ctl))
        .arg("--lock-dir")
        .arg(lock_dir(ctl))
        .args(extra)
        .env("RUST_LOG", "info");
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } == 0 {
        c.arg("--allow-root");
    }
    c
}

/// The state directory of the runs of `ctl` (see [`rtd_on`]).
pub(crate) fn state_dir(ctl: &Path) -> PathBuf {
    ctl.parent().unwrap().join("state")
}

/// The lock directory of the runs of `ctl`.
pub(crate) fn lock_dir(ctl: &Path) -> PathBuf {
    ctl.parent().unwrap().join("lock")
}

/// `rtd reset` of `rig`'s latch in the state directory of `ctl`'s runs.
pub(crate) fn reset(ctl: &Path, rig: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rtd"))
        .args(["reset", "--rig", rig, "--state-dir"])
        .arg(state_dir(ctl))
        .arg("--lock-dir")
        .arg(lock_dir(ctl))
        .output()
        .unwrap()
}

pub(crate) struct Kill(pub(crate) Child);
impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Subscribes to `rig`'s telemetry once the daemon has created it.
fn subscribe(
    node: &Node<ipc::Service>,
    rig: &str,
) -> iceoryx2::port::subscriber::Subscriber<ipc::Service, Sample, ()> {
    let mut f = None;
    assert!(
        wait_until(Duration::from_secs(10), || {
            f = services::open::<Sample>(node, rig, "telemetry").unwrap();
            f.is_some()
        }),
        "rtd never created its services"
    );
    services::telemetry_subscriber(f.as_ref().unwrap(), rig).unwrap()
}

fn node() -> Node<ipc::Service> {
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

fn receive_all(
    sub: &iceoryx2::port::subscriber::Subscriber<ipc::Service, Sample, ()>,
    into: &mut Vec<Sample>,
) {
    while let Some(s) = sub.receive().unwrap() {
        into.push(*s.payload());
    }
}

/// Receives until `child` has exited (a sample still queued when its publisher leaves is gone
/// with it).
fn drain_until_exit(
    sub: &iceoryx2::port::subscriber::Subscriber<ipc::Service, Sample, ()>,
    child: &mut Child,
    into: &mut Vec<Sample>,
) {
    while child.try_wait().unwrap().is_none() {
        receive_all(sub, into);
        std::thread::sleep(Duration::from_millis(2));
    }
    receive_all(sub, into);
}

#[test]
fn sigkill_of_rtd_then_a_restart_cleans_the_stale_state_and_serves_again() {
    let rig = RigGuard::new("sigkill");
    let dir = scratch("sigkill");
    let ctl = dir.join("ctl.bin");
    write_ctl(&ctl, CREEP_V);
    let node = node();
    let first = Kill(
        rtd(&ctl, &["--telemetry-name", &rig.0])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let sub = subscribe(&node, &rig.0);
    let mut got = Vec::new();
    assert!(wait_until(Duration::from_secs(5), || {
        receive_all(&sub, &mut got);
        got.iter().any(|s| s.state == State::Running as u8)
    }));
    drop(sub);
    let pid = nix::unistd::Pid::from_raw(first.0.id() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGKILL).unwrap();
    let mut first = first;
    first.0.wait().unwrap();
    // SIGKILL leaves the node behind; any process that creates an iceoryx2 node meanwhile (a
    // concurrent test) may already remove it, so only the end state is asserted.
    let name = services::daemon_node_name(&rig.0);

    // The next start is held (the run did not end cleanly: fault_matrix::latch) until reset.
    let held = rtd(&ctl, &["--duration", "1.0"]).output().unwrap();
    assert_eq!(
        held.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&held.stderr)
    );
    assert!(reset(&ctl, RIG_NAME).status.success());

    // The restart cleans up by itself and serves the telemetry of a new run.
    let second = rtd(&ctl, &["--telemetry-name", &rig.0, "--duration", "1.0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Subscribe only once the stale service is gone (else this might open the dead one).
    assert!(wait_until(Duration::from_secs(10), || !dead_node_named(
        &name
    )));
    let sub = subscribe(&node, &rig.0);
    let mut second = second;
    let mut again = Vec::new();
    drain_until_exit(&sub, &mut second, &mut again);
    let out = second.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the restart failed: {err}");
    assert!(
        err.contains("dead nodes cleaned: CleanupReport { dead: "),
        "{err}"
    );
    assert!(!dead_node_named(&name), "the dead node was not removed");
    let last = again.last().expect("samples of the new run");
    assert_eq!(last.state, State::Safe as u8, "the new run ended safe");
    assert_eq!(last.u[0], 0.0);
    assert!(err.contains("rtd: safe after 1000 cycles"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_ctl_bin_replaced_while_running_is_ignored_until_restart() {
    let rig = RigGuard::new("replace");
    let dir = scratch("replace");
    let ctl = dir.join("ctl.bin");
    write_ctl(&ctl, CREEP_V);
    let node = node();
    let run = rtd(&ctl, &["--telemetry-name", &rig.0, "--duration", "1.5"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let sub = subscribe(&node, &rig.0);
    let mut got = Vec::new();
    std::thread::sleep(Duration::from_millis(400));
    receive_all(&sub, &mut got);
    // Replaced by another valid controller (−2 creep drives), the way an install would
    // (rename) …
    let other = dir.join("other.bin");
    write_ctl(&other, -2.0 * CREEP_V);
    std::fs::rename(&other, &ctl).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    receive_all(&sub, &mut got);
    // … then overwritten in place with garbage.
    std::fs::write(&ctl, b"not a controller").unwrap();
    let mut run = run;
    drain_until_exit(&sub, &mut run, &mut got);
    let out = run.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let running: Vec<f64> = got
        .iter()
        .filter(|s| s.state == State::Running as u8)
        .map(|s| s.u[0])
        .collect();
    assert!(running.len() > 500, "{} running samples", running.len());
    assert!(
        running.iter().all(|&u| u == CREEP_V),
        "the controller changed while running"
    );
    let last = got.last().unwrap();
    assert_eq!((last.state, last.u[0]), (State::Safe as u8, 0.0));
    // A restart loads the file as it is now, and refuses it before touching an actuator.
    let again = rtd(&ctl, &["--telemetry-name", &rig.0, "--duration", "0.2"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("controller {}", ctl.display())),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// SIGTERM mid-motion through the libcomedi test double hosting the simulated rig: the DAC
/// codes the double recorded end with the 0 V code, after a 1 V drive.
#[cfg(feature = "comedi")]
#[test]
fn sigterm_mid_motion_through_the_comedi_double_leaves_the_dac_at_0v() {
    use crate::comedi_common::{dac_writes, double_env, record, scratch};
    let rig = RigGuard::new("comedi-term");
    let dir = scratch("fault-matrix-sigterm");
    let board = format!(
        include_str!("../../../tests/comedi_board.toml"),
        rig = rig_file().display()
    );
    let ctl = dir.join("ctl.bin");
    // 1 V: the held reference's following-error bound (0.5 rad at 0.54 rad/s) leaves ~0.9 s
    // for the 300 cycles to be seen and the signal sent.
    write_ctl(&ctl, 1.0);
    let mut child = Kill(
        rtd_on(&ctl, true, &["--telemetry-name", &rig.0])
            .envs(double_env(&dir, &board))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let node = node();
    let sub = subscribe(&node, &rig.0);
    let mut got = Vec::new();
    assert!(wait_until(Duration::from_secs(10), || {
        receive_all(&sub, &mut got);
        got.iter()
            .filter(|s| s.state == State::Running as u8)
            .count()
            > 300
    }));
    let pid = nix::unistd::Pid::from_raw(child.0.id() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM).unwrap();
    drain_until_exit(&sub, &mut child.0, &mut got);
    let status = child.0.wait().unwrap();
    let mut err = String::new();
    use std::io::Read;
    child
        .0
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(status.success(), "{err}");
    assert!(err.contains("rtd: safe after"), "{err}");
    // u1 is AO 1/0, ±10 V over 16 bits: 0 V is code 32768, the 1 V drive 36045.
    let u1: Vec<(u64, i64)> = dac_writes(&record(&dir.join("record.json")))
        .into_iter()
        .filter(|w| (w.0, w.1) == (1, 0))
        .map(|w| (w.2, w.3))
        .collect();
    let last_drive = u1.iter().rposition(|w| w.0 != 32768).expect("a drive");
    assert!(u1[last_drive].0 > 36000, "{:?}", u1[last_drive]);
    let after = &u1[last_drive + 1..];
    assert!(
        !after.is_empty() && after.iter().all(|w| w.0 == 32768 && w.1 > 0),
        "{after:?}"
    );
    let last = got.last().unwrap();
    assert_eq!((last.state, last.u[0]), (State::Safe as u8, 0.0));
    let _ = std::fs::remove_dir_all(&dir);
}
