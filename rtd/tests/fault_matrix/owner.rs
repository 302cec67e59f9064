//! One owner per rig, against the `rtd` binary on the simulated rig: a second
//! daemon on a rig name that a running one owns is refused (exit 5, the holder's pid named)
//! after loading its controller and before opening its backend, whichever backend; and the
//! lock goes with the holder, even when it is killed. (The same device under another rig
//! name: `comedi_rtd`.)

use crate::common::{CREEP_V, RIG_NAME};
use crate::latch::Watched;
use crate::process::{lock_dir, reset, rtd, scratch, write_ctl};

#[test]
fn a_second_rtd_on_the_same_rig_is_refused_before_opening_the_backend() {
    let dir = scratch("owner-rig");
    let rig = RIG_NAME;
    let ctl = dir.join("ctl.bin");
    write_ctl(&ctl, CREEP_V);
    let first = Watched::spawn(rtd(&ctl, &["--duration", "30", "--no-telemetry"]));
    first.wait_armed();
    // Another controller file of the same rig, the same lock directory.
    let other = dir.join("other.bin");
    write_ctl(&other, -CREEP_V);
    let out = rtd(&other, &["--fast", "--duration", "0.2", "--no-telemetry"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(5), "the busy status: {err}");
    assert!(
        err.contains(&format!(
            "rig {rig:?} is owned by another rtd (pid {}",
            first.pid()
        )),
        "the holder is named: {err}"
    );
    assert!(err.contains("load and validate controller"), "{err}");
    assert!(
        !err.contains("open I/O backend"),
        "refused before step 2: {err}"
    );
    // The refused start did not disturb the owner's state either.
    assert!(reset(&ctl, rig).status.code() == Some(5));
    // Killed, the owner's lock is gone with it (its unclean end holds the rig: reset it).
    let mut first = first;
    first.child.0.kill().unwrap();
    first.child.0.wait().unwrap();
    assert!(reset(&ctl, rig).status.success());
    let out = rtd(&other, &["--fast", "--duration", "0.2", "--no-telemetry"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(lock_dir(&ctl).join(format!("rig-{rig}.lock")).is_file());
    let _ = std::fs::remove_dir_all(&dir);
}
