//! A checksummed but wrong ctl.bin is refused by the verification that
//! `rtd` and `design inspect` run at load and `design synth` before it writes, and the design
//! tool refuses up front what exceeds the rig's envelope.

#[path = "support/shipped.rs"]
mod shipped;

use ctl::verify::{Override, verify};
use design::synth::{Design, synth_rig};
use shipped::{art_1dof, cfg};

fn rig(name: &str) -> model::Rig {
    model::load_rig(&cfg(name)).unwrap()
}

fn refused(a: &ctl::Artifact, rig_name: &str) -> String {
    match verify(a, Some(&rig(rig_name)), Override::default()) {
        Ok(_) => panic!("a forged artifact was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_shipped_design_verifies_on_its_rig() {
    let v = verify(
        art_1dof(),
        Some(&rig("rig1dof-horizontal.toml")),
        Override::default(),
    )
    .unwrap();
    let a = art_1dof();
    // Grid points: the design's own numbers, recomputed to the last bit.
    let declared = a.points.iter().map(|p| p.rho).fold(0.0, f64::max);
    assert!((v.certificate.grid_rho - declared).abs() <= ctl::verify::RHO_TOLERANCE);
    assert!(v.certificate.midpoint_rho < 1.0 && v.certificate.midpoint_rho > 0.9);
    assert_eq!(v.certificate.checked, 2 * a.points.len() - 1);
    assert!(v.notes.is_empty());
}

#[test]
fn positive_feedback_with_the_certificate_left_stable_is_refused() {
    let mut a = art_1dof().clone();
    for p in &mut a.points {
        p.k_c.data.iter_mut().for_each(|k| *k = -*k);
    }
    // Still a valid file: the checks of the format pass, only the recomputation sees it.
    ctl::validate(&a).unwrap();
    let e = refused(&a, "rig1dof-horizontal.toml");
    assert!(e.contains("declares rho") || e.contains("unstable"), "{e}");
    // With the declared values rewritten to the truth it is refused as unstable.
    for p in &mut a.points {
        p.rho = 0.5;
    }
    a.worst_rho = 0.5;
    let e = refused(&a, "rig1dof-horizontal.toml");
    assert!(e.contains("certificate"), "{e}");
}

#[test]
fn every_widened_or_rewired_limit_is_refused_naming_the_field() {
    type Edit = fn(&mut ctl::Artifact);
    let cases: [(&str, Edit, &str); 6] = [
        (
            "joints ±1e300",
            |a| {
                a.limits.joint_min = vec![-1e300];
                a.limits.joint_max = vec![1e300];
            },
            "limits.joint_min[0]",
        ),
        (
            "u ±1e300",
            |a| {
                a.limits.u_min = vec![-1e300];
                a.limits.u_max = vec![1e300];
            },
            "limits.u_min[0]",
        ),
        (
            "rate 1e300",
            |a| a.limits.rate_max = vec![1e300],
            "limits.rate_max[0]",
        ),
        (
            "y wider than the gauges measure",
            |a| a.limits.y_max[2] = 1e9,
            "limits.y_min[2]",
        ),
        (
            "joint angle from a strain gauge",
            |a| a.joint_angle_measurement = vec![2],
            "joint_angle_measurement[0] = 2 (sg1_1)",
        ),
        (
            "payload axis beyond the rig's",
            |a| {
                let g = &mut a.axes[0].grid;
                let last = g.len() - 1;
                g[last] = 5.0;
                for p in a.points.iter_mut().filter(|p| p.at[0] > 0.24) {
                    p.at[0] = 5.0;
                }
            },
            "payload spans",
        ),
    ];
    for (what, edit, named) in cases {
        let mut a = art_1dof().clone();
        edit(&mut a);
        let e = refused(&a, "rig1dof-horizontal.toml");
        assert!(e.contains(named), "{what}: {e}");
    }
    // A u range that excludes the safe output is refused by the format's own validation.
    let mut a = art_1dof().clone();
    a.limits.u_min = vec![5.0];
    let e = ctl::validate(&a).unwrap_err().to_string();
    assert!(e.contains("does not contain 0 V"), "{e}");
}

#[test]
fn a_vertical_controller_is_refused_on_the_horizontal_rig_unless_the_operator_overrides() {
    let d = Design::load(&cfg("design-1dof-vertical.toml")).unwrap();
    let vertical = synth_rig(&cfg("rig1dof-vertical.toml"), &d)
        .unwrap()
        .artifact;
    let e = refused(&vertical, "rig1dof-horizontal.toml");
    assert!(
        e.contains("rig1dof-vertical") && e.contains("--foreign-controller"),
        "{e}"
    );
    let horizontal = rig("rig1dof-horizontal.toml");
    let ovr = Override {
        foreign_controller: true,
    };
    let v = verify(&vertical, Some(&horizontal), ovr).unwrap();
    assert!(v.notes[0].contains("operator override"), "{:?}", v.notes);
    // The physics digest ignores the envelope and the I/O map, not the physics.
    assert_ne!(
        rig("rig1dof-vertical.toml").physics_digest(),
        horizontal.physics_digest()
    );
}

fn synth_with_limits(limits: &str) -> String {
    let text = std::fs::read_to_string(cfg("design-1dof.toml")).unwrap();
    let i = text.find("[limits]").unwrap();
    let j = i + text[i..].find("\n[").unwrap();
    let edited = format!("{}[limits]\n{limits}\n{}", &text[..i], &text[j..]);
    let dir = std::env::temp_dir().join(format!("design-trust-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("d{}.toml", limits.len()));
    std::fs::write(&path, edited).unwrap();
    let d = Design::load(&path).unwrap();
    match synth_rig(&cfg("rig1dof-horizontal.toml"), &d) {
        Ok(_) => panic!("synth accepted limits {limits}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn design_synth_refuses_limits_outside_the_rig_up_front() {
    let e = synth_with_limits("u_min = 5.0\nu_max = 10.0");
    assert!(e.contains("0 V (the safe output)"), "{e}");
    let e = synth_with_limits("u_max = 1e6");
    assert!(
        e.contains("limits.u_min[0] .. u_max[0]") && e.contains("[-10, 10]"),
        "{e}"
    );
    let e = synth_with_limits("u_max = 10.0\njoint_max = 1e300");
    assert!(e.contains("limits.joint_min[0] .. joint_max[0]"), "{e}");
    let e = synth_with_limits("u_max = 10.0\nrate_max = 50.0");
    assert!(
        e.contains("limits.rate_max[0]") && e.contains("safety.rate_max"),
        "{e}"
    );
}

#[test]
fn a_rig_whose_joint_range_exceeds_what_its_pot_measures_is_refused() {
    let text = std::fs::read_to_string(cfg("rig1dof-horizontal.toml")).unwrap();
    let edited = text.replace("range = [-2.5, 2.5]", "range = [-1e308, 1e308]");
    let db = model::config::ParamDb::load(&cfg("params.toml")).unwrap();
    let e = model::parse_rig(&edited, &cfg("wide.toml"), &db)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joints[0].range") && e.contains("what the pot measures"),
        "{e}"
    );
}
