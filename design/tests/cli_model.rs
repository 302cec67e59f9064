//! End-to-end tests of `design modes` and `design linearize` (the built binary).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn configs() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs")
}

fn design(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_design"))
        .args(args)
        .output()
        .expect("run design")
}

fn json_of(args: &[&str]) -> Value {
    let out = design(args);
    assert!(
        out.status.success(),
        "design {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn rig(name: &str) -> String {
    configs().join(format!("{name}.toml")).display().to_string()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn modes_json_has_link_and_arm_frequencies() {
    let v = json_of(&["modes", &rig("rig2dof-horizontal"), "--json"]);
    let links = v["links"].as_array().unwrap();
    assert_eq!(links.len(), 2);
    for l in links {
        let (m, f) = (floats(&l["modal_hz"]), floats(&l["fem_hz"]));
        assert_eq!(m.len(), 2);
        for (a, b) in m.iter().zip(&f) {
            assert!((a - b).abs() < 1e-4 * a, "modal {a} vs FEM {b}");
        }
        assert!(
            m[0] > 1.0 && m[0] < 10.0,
            "first bending mode of a few hertz: {}",
            m[0]
        );
    }
    let arm = floats(&v["arm_hz"]);
    assert_eq!(arm.len(), 4);
    assert!(arm.windows(2).all(|w| w[0] <= w[1]));
}

#[test]
fn modes_payload_lowers_the_first_frequency() {
    let f = |p: &str| {
        floats(
            &json_of(&[
                "modes",
                &rig("rig1dof-horizontal"),
                "--payload",
                p,
                "--json",
            ])["links"][0]["modal_hz"],
        )[0]
    };
    let (light, heavy) = (f("0"), f("0.3"));
    assert!(heavy < 0.7 * light, "{light} → {heavy}");
    // bare aluminium bar 600×3 mm: f1 = 1.8751²/(2πL²)·sqrt(E t²/(12ρ))
    let want = 1.875104069_f64.powi(2) / (std::f64::consts::TAU * 0.36)
        * (70e9 * 9e-6 / (12.0 * 2700.0_f64)).sqrt();
    assert!((light - want).abs() < 1e-6 * want, "{light} vs {want}");
}

#[test]
fn linearize_json_has_the_model_with_consistent_dimensions() {
    let v = json_of(&[
        "linearize",
        &rig("rig2dof-vertical"),
        "--theta1",
        "0.3",
        "--theta2",
        "-0.5",
        "--payload",
        "0.2",
        "--json",
    ]);
    for k in [
        "states",
        "inputs",
        "measurements",
        "controlled",
        "a",
        "b",
        "c_m",
        "c_c",
        "x0",
        "u0",
    ] {
        assert!(v.get(k).is_some(), "missing key {k}");
    }
    let n = v["states"].as_array().unwrap().len();
    assert_eq!(n, 12);
    assert_eq!(v["a"].as_array().unwrap().len(), n);
    assert!(
        v["a"]
            .as_array()
            .unwrap()
            .iter()
            .all(|r| r.as_array().unwrap().len() == n)
    );
    assert_eq!(v["b"][0].as_array().unwrap().len(), 2);
    assert_eq!(
        v["c_m"].as_array().unwrap().len(),
        v["measurements"].as_array().unwrap().len()
    );
    assert_eq!(v["c_c"].as_array().unwrap().len(), 4);
    assert_eq!(v["measurements"][0]["name"], "pot1");
    assert_eq!(v["inputs"][1]["unit"], "V");
    let x0 = floats(&v["x0"]);
    assert_eq!((x0[0], x0[1]), (0.3, -0.5));
    let u0 = floats(&v["u0"]);
    assert!(u0[0] > 0.0 && u0[1] > 0.0, "holding gravity: {u0:?}");
    // A's top right block is the identity
    assert_eq!(v["a"][0][n / 2], 1.0);
}

#[test]
fn linearize_text_output_names_the_matrices() {
    let out = design(&["linearize", &rig("rig1dof-horizontal")]);
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    for k in [
        "A (6×6)",
        "B (6×1)",
        "C_m (4×6)",
        "C_c (2×6)",
        "theta_b1",
        "u0",
    ] {
        assert!(s.contains(k), "{k} missing in\n{s}");
    }
}

#[test]
fn theta2_on_a_1dof_rig_is_rejected() {
    let out = design(&["linearize", &rig("rig1dof-horizontal"), "--theta2", "0.1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--theta2"));
}

#[test]
fn operating_point_outside_the_joint_range_is_rejected() {
    let out = design(&["linearize", &rig("rig1dof-vertical"), "--theta1", "3.0"]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("theta_b1") && e.contains("3"), "{e}");
}

#[test]
fn malformed_config_exits_2_with_file_field_and_value() {
    let dir = std::env::temp_dir().join(format!("flexarm-cli-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(configs().join("params.toml"), dir.join("params.toml")).unwrap();
    let text = std::fs::read_to_string(configs().join("rig1dof-horizontal.toml")).unwrap();
    let bad = dir.join("bad-rig.toml");
    std::fs::write(
        &bad,
        text.replace("mounting = \"horizontal\"", "mounting = \"diagonal\""),
    )
    .unwrap();
    for cmd in ["modes", "linearize"] {
        let out = design(&[cmd, bad.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let e = String::from_utf8_lossy(&out.stderr);
        for part in ["bad-rig.toml", "mounting", "diagonal"] {
            assert!(e.contains(part), "{cmd}: {e:?} does not name {part}");
        }
        assert!(!e.contains("panicked"));
        assert!(out.stdout.is_empty());
    }
    let out = design(&[
        "modes",
        &Path::new("/nonexistent/rig.toml").display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn help_shows_an_example() {
    for cmd in ["modes", "linearize"] {
        let out = design(&[cmd, "--help"]);
        assert!(out.status.success());
        let s = String::from_utf8_lossy(&out.stdout);
        assert!(
            s.contains("Example:") && s.contains(&format!("design {cmd} configs/")),
            "{s}"
        );
    }
}

/// The drive's limits at rest: the vertical 2DOF rig at its maximum payload reads −760 µε of ±1000 on the
/// shoulder's root gauge and holds its shoulder with more than the winding's continuous rating;
/// `design modes` and `design linearize` now say so, in text and in JSON. Holding current by hand:
/// the linearisation's u0 through the amplifier at rest, i = k_p u0/R_a (params.toml: gm60 k_p 3,
/// R_a 1.5 Ω; gm30 k_p 3, R_a 2.2 Ω).
#[test]
fn vertical_rigs_report_holding_currents_and_gauges_at_rest() {
    let r = rig("rig2dof-vertical");
    let m = json_of(&["modes", &r, "--payload", "0.25", "--json"]);
    let l = json_of(&["linearize", &r, "--payload", "0.25", "--json"]);
    let u0 = floats(&l["u0"]);
    for v in [&m["static_load"], &l["static_load"]] {
        let joints = v["joints"].as_array().unwrap();
        assert_eq!(joints.len(), 2);
        for (j, (h, (kp, ra))) in joints.iter().zip([(3.0, 1.5), (3.0, 2.2)]).enumerate() {
            let i = kp * u0[j] / ra;
            let got = h["current"].as_f64().unwrap();
            assert!((got - i).abs() <= 1e-12 * i, "joint {j}: {got} A vs {i}");
            let p = h["power"].as_f64().unwrap();
            assert!((p - i * i * ra).abs() <= 1e-9 * p);
            let lim = h["current_limit"].as_f64().unwrap();
            assert!((h["limit_fraction"].as_f64().unwrap() - i / lim).abs() < 1e-12);
            let rating = h["continuous_current"].as_f64().unwrap();
            assert_eq!(h["over_rating"].as_bool().unwrap(), i > rating);
        }
        assert_eq!(joints[0]["over_rating"], Value::Bool(true));
        let g = &v["gauges"][0];
        assert_eq!(g["name"], "sg1_1");
        let reading = g["reading"].as_f64().unwrap();
        assert!((-800.0..-700.0).contains(&reading), "{reading}");
        assert_eq!(g["near_limit"], Value::Bool(true));
        let warnings: Vec<&str> = v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap())
            .collect();
        assert!(
            warnings
                .iter()
                .any(|w| w.starts_with("joint 1: holding current"))
        );
        assert!(warnings.iter().any(|w| w.starts_with("sg1_1: reads")));
    }
    // The text says what the JSON says.
    let reading = m["static_load"]["gauges"][0]["reading"].as_f64().unwrap();
    let current = l["static_load"]["joints"][0]["current"].as_f64().unwrap();
    let text = String::from_utf8(design(&["modes", &r, "--payload", "0.25"]).stdout).unwrap();
    assert!(text.contains("holding at rest"), "{text}");
    assert!(
        text.contains(&format!(
            "warning: sg1_1: reads {reading:.0} µstrain at rest"
        )),
        "{text}"
    );
    let text = String::from_utf8(design(&["linearize", &r, "--payload", "0.25"]).stdout).unwrap();
    assert!(
        text.contains(&format!("warning: joint 1: holding current {current:.2} A")),
        "{text}"
    );
    // A horizontal rig holds nothing: no section, null in JSON.
    let h = json_of(&["modes", &rig("rig2dof-horizontal"), "--json"]);
    assert_eq!(h["static_load"], Value::Null);
    let text = String::from_utf8(design(&["modes", &rig("rig1dof-horizontal")]).stdout).unwrap();
    assert!(!text.contains("holding"), "{text}");
}
