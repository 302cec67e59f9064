//! Synthesis on the shipped rigs: residuals over the whole schedule, the certificate, the
//! artifact, and `design inspect --json`'s keys.

use design::synth::{Design, synth_rig};
use std::path::PathBuf;

fn configs(f: &str) -> PathBuf {
    PathBuf::from(format!("{}/../configs/{f}", env!("CARGO_MANIFEST_DIR")))
}

fn check(rig: &str, design: &Design, expected_points: usize) -> design::synth::Synthesis {
    let s = synth_rig(&configs(rig), design).unwrap_or_else(|e| panic!("{rig}: {e}"));
    assert_eq!(s.grid_size, expected_points, "{rig}");
    assert!(
        s.max_residual <= 1e-10,
        "{rig}: Riccati residual {:e}",
        s.max_residual
    );
    assert!(s.artifact.worst_rho < 1.0);
    assert!(
        s.artifact
            .points
            .iter()
            .all(|p| p.rho <= s.artifact.worst_rho)
    );
    ctl::validate(&s.artifact).unwrap();
    s
}

#[test]
fn default_1dof_and_2dof_horizontal_schedules() {
    let d1 = Design::load(&configs("design-1dof.toml")).unwrap();
    let s1 = check("rig1dof-horizontal.toml", &d1, 6);
    assert_eq!(s1.artifact.axes.len(), 1);
    let d2 = Design::load(&configs("design-2dof.toml")).unwrap();
    let s2 = check("rig2dof-horizontal.toml", &d2, 27);
    assert_eq!(s2.checked, 17 * 5);
    // Horizontal: no gravity, so no holding input anywhere.
    assert!(
        s2.artifact
            .points
            .iter()
            .all(|p| p.u0.iter().all(|u| u.abs() < 1e-12))
    );
}

#[test]
fn vertical_rigs_schedule_over_the_shoulder_angle() {
    // Reduced grids keep the test fast; the shipped vertical designs use finer ones.
    let text = std::fs::read_to_string(configs("design-1dof-vertical.toml")).unwrap();
    let d1 = Design::parse(
        &text.replace("points = 7", "points = 4"),
        "design-1dof-vertical.toml",
    )
    .unwrap();
    let s1 = check("rig1dof-vertical.toml", &d1, 4 * 6);
    // Gravity: the holding input changes sign with the shoulder angle around the horizontal.
    let u0: Vec<f64> = s1.artifact.points.iter().map(|p| p.u0[0]).collect();
    assert!(
        u0.iter().any(|u| *u > 1e-3) || u0.iter().any(|u| *u < -1e-3),
        "{u0:?}"
    );
    let text = std::fs::read_to_string(configs("design-2dof-vertical.toml")).unwrap();
    let small = text
        .replace("points = 9", "points = 3")
        .replace("points = 5", "points = 2")
        .replace("grid = [0.0, 0.125, 0.25]", "grid = [0.0, 0.25]");
    let d2 = Design::parse(&small, "design-2dof-vertical.toml").unwrap();
    check("rig2dof-vertical.toml", &d2, 2 * 3 * 2);
}

#[test]
fn inspect_json_has_exactly_the_documented_keys() {
    let d1 = Design::load(&configs("design-1dof.toml")).unwrap();
    let s = synth_rig(&configs("rig1dof-horizontal.toml"), &d1).unwrap();
    let v = design::cmd::inspect::to_json(&s.artifact);
    let keys = |v: &serde_json::Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(
        keys(&v),
        [
            "axes",
            "config_digest",
            "controlled",
            "format_version",
            "inputs",
            "integral",
            "joint_angle_measurement",
            "limits",
            "measurements",
            "points",
            "rig",
            "rig_digest",
            "states",
            "tool_version",
            "ts",
            "worst_rho"
        ]
    );
    // The names the text shows, in the artifact's order.
    let a = &s.artifact;
    let names: Vec<String> = serde_json::from_value(v["states"].clone()).unwrap();
    assert_eq!(names, a.states);
    for (key, signals) in [
        ("inputs", &a.inputs),
        ("measurements", &a.measurements),
        ("controlled", &a.controlled),
    ] {
        let got: Vec<(String, String)> = v[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| {
                (
                    s["name"].as_str().unwrap().into(),
                    s["unit"].as_str().unwrap().into(),
                )
            })
            .collect();
        let want: Vec<(String, String)> = signals
            .iter()
            .map(|s| (s.name.clone(), s.unit.clone()))
            .collect();
        assert_eq!(got, want, "{key}");
    }
    let p = &v["points"][2];
    assert_eq!(
        keys(p),
        [
            "a_d", "at", "b_d", "c_c", "c_m", "k_c", "k_est", "k_z", "rho", "u0", "x0"
        ]
    );
    assert_eq!(p["at"]["payload"], serde_json::json!(0.1));
    assert_eq!(v["axes"][0]["name"], "payload");
    assert_eq!(v["rig"], "rig1dof-horizontal");
    // Row-major: k_c is 1×n.
    assert_eq!(p["k_c"].as_array().unwrap().len(), 1);
    assert_eq!(
        p["k_c"][0].as_array().unwrap().len(),
        s.artifact.states.len()
    );
    assert!(!design::cmd::inspect::to_text(&s.artifact).is_empty());
}

#[test]
fn grid_outside_the_rig_is_an_error_naming_the_axis() {
    let text = std::fs::read_to_string(configs("design-1dof.toml")).unwrap();
    let d = Design::parse(&text.replace("0.2, 0.25]", "0.2, 0.9]"), "design-1dof.toml").unwrap();
    let e = synth_rig(&configs("rig1dof-horizontal.toml"), &d)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("schedule.axes[0].grid") && e.contains("payload_max"),
        "{e}"
    );
    let d2 = Design::load(&configs("design-2dof.toml")).unwrap();
    let e = synth_rig(&configs("rig1dof-horizontal.toml"), &d2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("theta_b2"), "{e}");
}

/// A period that cannot see the rig's bending modes is synthesised with a note naming each mode
/// above the Nyquist frequency; the shipped period gets none.
#[test]
fn a_period_blind_to_the_modes_is_noted() {
    let text = std::fs::read_to_string(configs("design-1dof.toml")).unwrap();
    let slow = Design::parse(&text.replace("ts = 0.001", "ts = 0.1"), "design-1dof.toml").unwrap();
    let s = synth_rig(&configs("rig1dof-horizontal.toml"), &slow).unwrap();
    let above: Vec<&String> = s
        .notes
        .iter()
        .filter(|n| n.contains("above the Nyquist frequency 5.000 Hz of ts = 0.1 s"))
        .collect();
    assert!(!above.is_empty(), "{:?}", s.notes);
    let shipped = Design::load(&configs("design-1dof.toml")).unwrap();
    let s = synth_rig(&configs("rig1dof-horizontal.toml"), &shipped).unwrap();
    assert!(
        s.notes.iter().all(|n| !n.contains("Nyquist")),
        "{:?}",
        s.notes
    );
}
