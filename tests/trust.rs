//! A checksummed but wrong `ctl.bin` never moves the arm. The forged artifacts are
//! refused by the binaries a user runs, `rtd` before it opens the backend and `design inspect`,
//! with the reason named.

use flexarm_tests::{config, synthesise_coarse, unique_name, workspace_bin};
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(unique_name("flexarm-trust"));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `rtd --sim rig` on `ctl` (fast, no telemetry): exit code and stderr.
fn rtd(ctl: &Path, rig: &str, dir: &Path) -> (Option<i32>, String) {
    let out = Command::new(workspace_bin("rtd"))
        .arg("--controller")
        .arg(ctl)
        .arg("--sim")
        .arg(config(rig))
        .args([
            "--fast",
            "--duration",
            "0.05",
            "--no-telemetry",
            "--allow-non-rt",
        ])
        .arg("--allow-root")
        .arg("--state-dir")
        .arg(dir.join("state"))
        .arg("--lock-dir")
        .arg(dir.join("lock"))
        .env("RUST_LOG", "info")
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn inspect(ctl: &Path, rig: Option<&str>) -> (Option<i32>, String) {
    let mut c = Command::new(workspace_bin("design"));
    c.arg("inspect").arg(ctl);
    if let Some(r) = rig {
        c.arg("--rig").arg(config(r));
    }
    let out = c.output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_forged_positive_feedback_controller_is_refused_by_rtd_and_design_inspect() {
    let dir = scratch();
    let good = synthesise_coarse("rig1dof-horizontal.toml", "design-1dof.toml", 3);
    let good_path = dir.join("good.bin");
    ctl::save(&good_path, &good).unwrap();
    let (code, err) = rtd(&good_path, "rig1dof-horizontal.toml", &dir);
    assert_eq!(code, Some(0), "the genuine controller runs: {err}");

    // k_c negated, the declared certificate left as it was, the limits widened: a valid file.
    let mut forged = good.clone();
    for p in &mut forged.points {
        p.k_c.data.iter_mut().for_each(|k| *k = -*k);
    }
    forged.limits.joint_min = vec![-1e300];
    forged.limits.joint_max = vec![1e300];
    let path = dir.join("forged.bin");
    ctl::save(&path, &forged).unwrap();
    let (code, err) = rtd(&path, "rig1dof-horizontal.toml", &dir);
    assert_eq!(code, Some(1), "{err}");
    // The reported measurement: the true radius of its points was 1.02; with the gear's efficiency
    // (η = 0.75 on the gm60, b_u × 0.75) it is 1.0195.
    assert!(
        err.contains("certificate: unstable closed loop")
            && err.contains("recomputed rho = 1.0195"),
        "{err}"
    );
    assert!(
        !err.contains("open I/O backend"),
        "refused before the backend: {err}"
    );
    let (code, err) = inspect(&path, None);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("certificate"), "{err}");

    // Only the limits widened: the certificate holds, the rig's envelope does not.
    let mut wide = good.clone();
    wide.limits.joint_min = vec![-1e300];
    wide.limits.joint_max = vec![1e300];
    let path = dir.join("wide.bin");
    ctl::save(&path, &wide).unwrap();
    let (code, err) = rtd(&path, "rig1dof-horizontal.toml", &dir);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("limits.joint_min[0] .. joint_max[0]"), "{err}");
    let (code, err) = inspect(&path, Some("rig1dof-horizontal.toml"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("exceeds the rig's"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_vertical_controller_is_refused_on_the_horizontal_rig() {
    let dir = scratch();
    let vertical = synthesise_coarse("rig1dof-vertical.toml", "design-1dof-vertical.toml", 3);
    let path = dir.join("vertical.bin");
    ctl::save(&path, &vertical).unwrap();
    let (code, err) = rtd(&path, "rig1dof-horizontal.toml", &dir);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("designed for rig \"rig1dof-vertical\"") && !err.contains("open I/O backend"),
        "{err}"
    );
    let (code, err) = rtd(&path, "rig1dof-vertical.toml", &dir);
    assert_eq!(code, Some(0), "on its own rig it runs: {err}");
    let _ = std::fs::remove_dir_all(&dir);
}
