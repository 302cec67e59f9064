//! A defective ctl.bin is refused, with a message saying which defect, before the backend is
//! opened: the runs below name a rig file that does not exist, and the error is about the
//! controller, never the rig (with a good controller the same command fails on the rig).

use std::path::{Path, PathBuf};
use std::process::Command;

fn rig() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/rig1dof-horizontal.toml")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rtd-refuse-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// A valid controller with the 1DOF rig's dimensions, bound to it (stable: no integral action
/// without an integral gain).
fn good_artifact() -> ctl::Artifact {
    let rig = model::config::load_rig(&rig()).unwrap();
    let sim = model::sim::SimRig::new(&rig, 1).unwrap();
    let (p, m) = (sim.measurements().len(), sim.n_inputs());
    let mut a = ctl::testing::ArtifactBuilder::new(4, m, p, 1)
        .integral(false)
        .ts(1e-3)
        .build();
    ctl::testing::fit_to_rig(&mut a, &rig);
    a
}

fn rtd(controller: &Path, sim: &Path) -> (i32, String) {
    rtd_with(controller, sim, &[])
}

fn rtd_with(controller: &Path, sim: &Path, extra: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rtd"))
        .args(extra)
        .args(["--controller"])
        .arg(controller)
        .arg("--sim")
        .arg(sim)
        .args([
            "--fast",
            "--duration",
            "0.05",
            "--no-telemetry",
            "--allow-non-rt",
            "--allow-root",
        ])
        // This test's own latch and locks: other tests' runs use the same rig name.
        .arg("--state-dir")
        .arg(tmp("state"))
        .arg("--lock-dir")
        .arg(tmp("lock"))
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn every_defect_is_refused_before_the_backend_is_opened() {
    let good = ctl::to_bytes(&good_artifact()).unwrap();
    let no_rig = Path::new("/nonexistent/rig.toml");
    let mut cases: Vec<(&str, Vec<u8>, &str)> = Vec::new();
    cases.push(("truncated", good[..good.len() - 5].to_vec(), "truncated"));
    cases.push(("header only", good[..10].to_vec(), "truncated"));
    let mut magic = good.clone();
    magic[0] = b'X';
    cases.push(("bad magic", magic, "magic"));
    let mut version = good.clone();
    version[8] = 9;
    cases.push(("version", version, "version"));
    let mut crc = good.clone();
    let last = crc.len() - 1;
    crc[last] ^= 0x40;
    cases.push(("checksum", crc, "checksum"));
    cases.push(("empty", Vec::new(), "truncated"));
    for (what, bytes, expect) in cases {
        let path = tmp(&format!("{}.bin", what.replace(' ', "_")));
        std::fs::write(&path, &bytes).unwrap();
        let (code, err) = rtd(&path, no_rig);
        assert_eq!(code, 1, "{what}: {err}");
        assert!(
            err.contains("controller") && err.contains(expect),
            "{what}: {err}"
        );
        assert!(
            !err.contains("nonexistent/rig"),
            "{what}: the rig was looked at before the controller: {err}"
        );
    }
    // A missing file names the file.
    let (code, err) = rtd(Path::new("/nonexistent/ctl.bin"), no_rig);
    assert_eq!(code, 1);
    assert!(err.contains("/nonexistent/ctl.bin"), "{err}");
}

#[test]
fn a_good_controller_gets_as_far_as_the_backend_and_runs_on_the_simulated_rig() {
    let path = tmp("good.bin");
    ctl::save(&path, &good_artifact()).unwrap();
    let (code, err) = rtd(&path, Path::new("/nonexistent/rig.toml"));
    assert_eq!(code, 1);
    assert!(err.contains("rig") && err.contains("nonexistent"), "{err}");
    let (code, err) = rtd(&path, &rig());
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("safe after 50 cycles"), "{err}");
}

#[test]
fn a_controller_for_another_rig_is_refused_by_identity_and_under_the_override_by_dimension() {
    let b = ctl::testing::ArtifactBuilder::new(4, 1, 5, 1)
        .integral(false)
        .ts(1e-3);
    let path = tmp("wrongdims.bin");
    ctl::save(&path, &b.build()).unwrap();
    let (code, err) = rtd(&path, &rig());
    assert_eq!(code, 1);
    assert!(
        err.contains("designed for rig \"test\"") && err.contains("--foreign-controller"),
        "{err}"
    );
    let (code, err) = rtd_with(&path, &rig(), &["--foreign-controller"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("the controller has 5 measurements, the rig 4"),
        "{err}"
    );
}
