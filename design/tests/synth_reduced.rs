//! Synthesis on a reduced design model (`design synth --reduce METHOD:N`): the artifact holds the
//! reduced states, passes the daemon's checks, and its closed loop with the full plant is
//! checked — a reduction that destabilises the full plant (spillover) is refused.

use design::analysis::reduce::Method;
use design::synth::{Design, Reduction, synth_rig, synth_rig_reduced};
use std::path::{Path, PathBuf};
use std::process::Command;

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

/// The 1DOF rig with `modes` modes per link, in a fresh temporary directory.
fn rig_with_modes(modes: usize) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flexarm-reduced-{modes}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(cfg("params.toml"), dir.join("params.toml")).unwrap();
    let text = std::fs::read_to_string(cfg("rig1dof-horizontal.toml")).unwrap();
    let text = text.replace("modes_per_link = 2 ", &format!("modes_per_link = {modes} "));
    assert!(text.contains(&format!("modes_per_link = {modes} ")));
    let rig = dir.join("rig1dof-horizontal.toml");
    std::fs::write(&rig, text).unwrap();
    rig
}

fn design() -> Design {
    Design::load(&cfg("design-1dof.toml")).unwrap()
}

#[test]
fn a_modal_reduction_runs_on_the_reduced_states_and_passes_the_checks() {
    let rig = rig_with_modes(4);
    let red = Reduction {
        method: Method::Modal,
        order: 6,
    };
    let s = synth_rig_reduced(&rig, &design(), Some(red)).unwrap();
    let a = &s.artifact;
    assert_eq!(a.states.len(), 6 + a.disturbance_states, "{:?}", a.states);
    assert!(a.states[0] == "xr1");
    ctl::verify::recertify(a).unwrap();
    let note = s.notes.iter().find(|n| n.contains("full plant")).unwrap();
    assert!(note.contains("6 of 10 states"), "{note}");
    // `design inspect --rig` accepts what was written.
    let out_file = rig.parent().unwrap().join("ctl.bin");
    ctl::save(&out_file, a).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_design"))
        .args([
            "inspect",
            out_file.to_str().unwrap(),
            "--rig",
            rig.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(rig.parent().unwrap()).ok();
}

#[test]
fn a_full_order_reduction_is_the_unreduced_design() {
    // N = n is a change of state basis only: the same closed loop.
    let rig = cfg("rig1dof-horizontal.toml");
    let full = synth_rig(&rig, &design()).unwrap();
    for method in [Method::Modal, Method::Balanced] {
        let same =
            synth_rig_reduced(&rig, &design(), Some(Reduction { method, order: 6 })).unwrap();
        let (a, b) = (full.artifact.worst_rho, same.artifact.worst_rho);
        assert!((a - b).abs() < 1e-9, "{method:?}: {a} vs {b}");
    }
}

#[test]
fn a_reduction_that_destabilises_the_full_plant_is_refused() {
    // Dropping the shipped model's second mode (200 rad/s) spills over at the heavier payloads.
    let e = synth_rig_reduced(
        &cfg("rig1dof-horizontal.toml"),
        &design(),
        Some(Reduction {
            method: Method::Modal,
            order: 5,
        }),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("destabilises the full 6-state plant") && e.contains("ρ ="),
        "{e}"
    );
}

#[test]
fn a_malformed_reduce_argument_is_named() {
    for (arg, want) in [
        ("balanced", "METHOD:N"),
        ("hankel:4", "hankel"),
        ("modal:x", "`x`"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_design"))
            .args([
                "synth",
                cfg("rig1dof-horizontal.toml").to_str().unwrap(),
                "--design",
            ])
            .arg(cfg("design-1dof.toml"))
            .args(["-o", "/nonexistent/ctl.bin", "--reduce", arg])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{arg}: {err}");
        assert!(err.contains(want), "{arg}: {err}");
    }
}
