//! The mode shapes and the s-plane pole–zero map, and every analysis command's --help example
//! run as written.

use design::analysis::shapes::shapes;
use design::analysis::{Plant, PlantArgs};
use design::plot::{wn_zeta, z_to_s};
use nalgebra::Complex;
use std::path::{Path, PathBuf};
use std::process::Command;

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

fn close(a: &[f64], b: &[f64], rel: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= rel * y.abs())
}

#[test]
fn shapes_carry_the_frequencies_of_design_modes_and_are_normalised() {
    for rig in ["rig1dof-horizontal.toml", "rig2dof-horizontal.toml"] {
        let plant = Plant::load(&PlantArgs::rig(cfg(rig))).unwrap();
        let sh = shapes(&plant, 201).unwrap();
        let rep =
            model::modes::mode_report(&plant.rig, &plant.op.theta, plant.op.payload, 20).unwrap();
        for (j, l) in rep.links.iter().enumerate() {
            let hz: Vec<f64> = sh.clamped[j].iter().map(|m| m.hz).collect();
            assert!(
                close(&hz, &l.modal_hz, 1e-9),
                "{rig} link {j}: {hz:?} vs {:?}",
                l.modal_hz
            );
            for m in &sh.clamped[j] {
                let w = &m.w[0];
                // Clamped at the hub: W(0) = 0 and W'(0) = 0 (the first step is O(h²)).
                let h = sh.x[j][1];
                assert!(
                    w[0].abs() < 1e-12 && (w[1] / h).abs() < 0.1 / sh.x[j][200],
                    "{rig}"
                );
                let max = w.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                assert!((max - 1.0).abs() < 1e-12);
            }
        }
        let hz: Vec<f64> = sh.coupled.iter().map(|m| m.hz).collect();
        assert!(
            close(&hz, &rep.arm_hz[..hz.len()], 1e-9),
            "{rig}: {hz:?} vs {:?}",
            rep.arm_hz
        );
        for m in &sh.coupled {
            let max = m.w.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs()));
            assert!((max - 1.0).abs() < 1e-12);
            assert!(
                m.w.iter().all(|w| w[0].abs() < 1e-12),
                "W(0) = 0 on every link"
            );
        }
    }
}

#[test]
fn z_to_s_inverts_the_sampling_map() {
    let ts = 1e-3;
    for s in [
        Complex::new(-2.0, 22.0),
        Complex::new(-458.0, 0.0),
        Complex::new(-0.1, -3000.0),
    ] {
        let z = (s * ts).exp();
        let back = z_to_s(z, ts).unwrap();
        assert!((back - s).norm() < 1e-9 * s.norm(), "{s} → {z} → {back}");
        let (wn, zeta) = wn_zeta(s);
        assert!((wn - s.norm()).abs() < 1e-12 && (zeta + s.re / s.norm()).abs() < 1e-15);
    }
    assert!(z_to_s(Complex::new(0.0, 0.0), ts).is_none());
}

fn design_in(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_design"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run design")
}

// Every example of these commands' --help runs in tests/help_examples.rs, with the rest.

#[test]
fn bad_input_exits_2_naming_the_value() {
    let dir = std::env::temp_dir();
    let rig = cfg("rig1dof-horizontal.toml").display().to_string();
    for (args, want) in [
        (
            vec!["bode", &rig, "--input", "u1", "--output", "sg9_9"],
            "sg9_9",
        ),
        (
            vec!["zeros", &rig, "--input", "u7", "--output", "tip1"],
            "u7",
        ),
        (vec!["reduce", &rig, "--order", "99"], "--order"),
        (vec!["shapes", &rig, "--modes", "0"], "--modes"),
        (
            vec!["pzmap", &rig, "--controller", "/nonexistent/ctl.bin"],
            "/nonexistent/ctl.bin",
        ),
    ] {
        let out = design_in(&dir, &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}
