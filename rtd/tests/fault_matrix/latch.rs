//! A fault latches, against the `rtd` binary on the simulated rig: a run that
//! faults exits 3 and keeps the reason in the state directory; every start after it is held
//! (exit 4, the reason and the reset command named, no backend opened) until `rtd reset`; a
//! run killed with SIGKILL leaves the next start held too.

use crate::common::*;
use crate::process::{Kill, reset, rtd, scratch, state_dir, write_ctl};
use crate::telemetry_common::wait_until;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Output, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A 3 V constant drive with the joint range narrowed to ±0.3 rad: JOINT_OUT_OF_RANGE within
/// ~0.15 s of plant time.
fn write_faulting_ctl(path: &Path) {
    let mut a = bound_artifact(3.0, 0.0);
    a.limits.joint_min = vec![-0.3];
    a.limits.joint_max = vec![0.3];
    ctl::save(path, &a).unwrap();
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A running `rtd` whose stderr is collected as it comes.
pub(crate) struct Watched {
    pub child: Kill,
    pub err: Arc<Mutex<String>>,
}

impl Watched {
    pub fn spawn(mut c: std::process::Command) -> Self {
        let mut child: Child = c
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let pipe = child.stderr.take().unwrap();
        let err = Arc::new(Mutex::new(String::new()));
        let e = err.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(pipe).lines().map_while(Result::ok) {
                let mut e = e.lock().unwrap();
                e.push_str(&line);
                e.push('\n');
            }
        });
        Watched {
            child: Kill(child),
            err,
        }
    }

    /// Waits (10 s at most) for the loop to be armed.
    pub fn wait_armed(&self) {
        assert!(
            wait_until(Duration::from_secs(10), || self
                .err
                .lock()
                .unwrap()
                .contains("[10/10] arm")),
            "never armed: {}",
            self.err.lock().unwrap()
        );
    }

    pub fn pid(&self) -> u32 {
        self.child.0.id()
    }
}

#[test]
fn a_fault_latches_and_every_start_is_held_until_the_operator_resets() {
    let dir = scratch("latch-fault");
    let rig = RIG_NAME;
    let ctl = dir.join("ctl.bin");
    write_faulting_ctl(&ctl);
    let fast = ["--fast", "--duration", "5", "--no-telemetry"];
    let out = rtd(&ctl, &fast).output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(3), "the fault status: {err}");
    assert!(err.contains("fault: joint limit"), "{err}");
    assert!(err.contains("fault latched in"), "{err}");
    // The reason is kept in the state directory.
    let kept = state_dir(&ctl).join(format!("{rig}.latch"));
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&kept).expect("the latch file")).unwrap();
    assert_eq!(rec["kind"], "fault");
    assert_eq!(rec["reason"], "joint limit");
    assert_eq!(rec["fault_word"], rtd::state::fault::JOINT_OUT_OF_RANGE);

    // Held: even a harmless controller of this rig does not run, twice in a row.
    let hold = dir.join("hold.bin");
    write_ctl(&hold, 0.0);
    for _ in 0..2 {
        let out = rtd(&hold, &fast).output().unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(4), "the held status: {err}");
        assert!(
            err.contains(&format!("rig {rig:?} is held: fault at"))
                && err.contains("joint limit")
                && err.contains(&format!("rtd reset --rig {rig} --state-dir")),
            "the reason and the reset are named: {err}"
        );
        assert!(err.contains("load and validate controller"), "{err}");
        assert!(
            !err.contains("open I/O backend") && !err.contains("preallocate"),
            "held before the backend: {err}"
        );
    }

    // The operator's reset names what it cleared; then the rig runs again.
    let r = reset(&hold, rig);
    let said = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{said}{}", stderr(&r));
    assert!(
        said.contains("cleared the latch of fault at") && said.contains("joint limit"),
        "{said}"
    );
    assert!(!kept.exists());
    let out = rtd(&hold, &["--fast", "--duration", "0.2", "--no-telemetry"])
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("rtd: safe after 200 cycles"), "{err}");
    // A second reset has nothing to clear.
    let r = reset(&hold, rig);
    assert!(r.status.success());
    assert!(String::from_utf8_lossy(&r.stdout).contains("not latched"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sigkilled_run_leaves_the_next_start_held() {
    let dir = scratch("latch-kill");
    let rig = RIG_NAME;
    let ctl = dir.join("ctl.bin");
    write_ctl(&ctl, CREEP_V);
    let first = Watched::spawn(rtd(&ctl, &["--duration", "30", "--no-telemetry"]));
    first.wait_armed();
    let pid = first.pid();
    let mut first = first;
    first.child.0.kill().unwrap();
    first.child.0.wait().unwrap();

    let out = rtd(&ctl, &["--fast", "--duration", "0.2", "--no-telemetry"])
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(4), "{err}");
    assert!(
        err.contains("is held: unclean end at")
            && err.contains(&format!("the previous run (pid {pid}, started"))
            && err.contains("did not end cleanly"),
        "{err}"
    );
    assert!(!err.contains("open I/O backend"), "{err}");
    let r = reset(&ctl, rig);
    assert!(
        String::from_utf8_lossy(&r.stdout).contains("cleared the latch of unclean end"),
        "{}",
        String::from_utf8_lossy(&r.stdout)
    );
    let out = rtd(&ctl, &["--fast", "--duration", "0.2", "--no-telemetry"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_stopped_run_does_not_latch() {
    // SIGTERM and the end of --duration are safe ends: the next start runs.
    let dir = scratch("latch-term");
    let rig = RIG_NAME;
    let ctl = dir.join("ctl.bin");
    write_ctl(&ctl, CREEP_V);
    let first = Watched::spawn(rtd(&ctl, &["--duration", "30", "--no-telemetry"]));
    first.wait_armed();
    let mut first = first;
    let pid = nix::unistd::Pid::from_raw(first.pid() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM).unwrap();
    assert!(first.child.0.wait().unwrap().success());
    let out = rtd(&ctl, &["--fast", "--duration", "0.1", "--no-telemetry"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(!state_dir(&ctl).join(format!("{rig}.latch")).exists());
    assert!(!state_dir(&ctl).join(format!("{rig}.running")).exists());
    let _ = std::fs::remove_dir_all(&dir);
}
