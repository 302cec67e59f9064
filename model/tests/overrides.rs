//! A rig's overrides file: its values replace the database's in the loaded rig (the database
//! file untouched), change the digests, reach the model (the gauges' scale in C_m, their offset
//! in the simulated readings), and a malformed one is refused naming file and field.

mod common;
use model::load_rig;
use std::path::{Path, PathBuf};

/// A temp dir with the 1DOF rig (including `overrides.toml` when given) and the database.
struct Dir(PathBuf);

impl Dir {
    fn new(tag: &str, overrides: Option<&str>) -> Dir {
        let d =
            std::env::temp_dir().join(format!("flexarm-overrides-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let configs = common::configs();
        let mut rig = std::fs::read_to_string(configs.join("rig1dof-horizontal.toml")).unwrap();
        if let Some(o) = overrides {
            rig = rig.replace(
                "params = \"params.toml\"",
                "params = \"params.toml\"\noverrides = \"overrides.toml\"",
            );
            std::fs::write(d.join("overrides.toml"), o).unwrap();
        }
        std::fs::write(d.join("rig.toml"), rig).unwrap();
        std::fs::copy(configs.join("params.toml"), d.join("params.toml")).unwrap();
        Dir(d)
    }
    fn rig(&self) -> Result<model::Rig, model::ModelError> {
        load_rig(&self.0.join("rig.toml"))
    }
    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

const CALIBRATED: &str = r#"
[[joints]]
motor = { tacho_gain = 0.021, coulomb = 1.8e-3, stiction = 2.6e-3 }
hub = { inertia = 2.4e-3 }
[[links]]
beam = { youngs_modulus = 6.5e10, damping = [0.012, 0.009, 0.007] }
strain_gauges = [{ scale = 1.05, offset = 3.0 }]
[payload]
mass = 0.12
"#;

#[test]
fn the_overrides_replace_the_catalogue_values_and_reach_the_model() {
    let plain = Dir::new("plain", None);
    let cal = Dir::new("cal", Some(CALIBRATED));
    let db_before = std::fs::read(cal.path().join("params.toml")).unwrap();
    let (a, b) = (plain.rig().unwrap(), cal.rig().unwrap());
    assert_eq!(
        std::fs::read(cal.path().join("params.toml")).unwrap(),
        db_before
    );
    let (ma, mb) = (&a.joints[0].motor, &b.joints[0].motor);
    assert_eq!(
        (mb.tacho_gain, mb.coulomb, mb.stiction),
        (0.021, 1.8e-3, 2.6e-3)
    );
    // Fields not named keep the database's values.
    assert_eq!(
        (mb.amplifier_gain, mb.inertia),
        (ma.amplifier_gain, ma.inertia)
    );
    assert_eq!(b.joints[0].hub.inertia, 2.4e-3);
    assert_eq!(b.links[0].beam.youngs_modulus, 6.5e10);
    assert_eq!(b.links[0].beam.damping, [0.012, 0.009, 0.007]);
    assert_eq!(b.payload, 0.12);
    let (g0, g1) = (&b.links[0].strain_gauges[0], &b.links[0].strain_gauges[1]);
    assert_eq!(
        (g0.scale, g0.offset, g1.scale, g1.offset),
        (1.05, 3.0, 1.0, 0.0)
    );
    assert_ne!(a.physics_digest(), b.physics_digest());
    assert_ne!(a.digest, b.digest);

    // The gauge's scale multiplies its row of C_m; the offset is in what the rig reads.
    let arm_a = model::arm::ArmModel::new(&a).unwrap();
    let mut same = b.clone();
    same.links[0].beam = a.links[0].beam.clone();
    let arm_s = model::arm::ArmModel::new(&same.with_payload(a.payload)).unwrap();
    let (ca, cs) = (
        model::sensors::c_m(&a, &arm_a),
        model::sensors::c_m(&same, &arm_s),
    );
    for k in 0..ca.ncols() {
        assert!((cs[(2, k)] - 1.05 * ca[(2, k)]).abs() <= 1e-12 * ca[(2, k)].abs().max(1.0));
        assert_eq!(cs[(3, k)], ca[(3, k)]);
    }
    let mut sim = model::SimRig::new(&b, 1).unwrap();
    let n = 2000;
    let mut y = vec![0.0; 4];
    let mut mean = 0.0;
    for _ in 0..n {
        sim.read(&mut y);
        mean += y[2] / n as f64;
    }
    // At rest the first gauge reads its offset (noise σ 0.5 µstrain: the mean within 0.05).
    assert!((mean - 3.0).abs() < 0.05, "mean {mean}");
}

#[test]
fn a_malformed_overrides_file_is_refused_naming_it() {
    for (text, names) in [
        (
            "[[joints]]\nmotor = { name = \"gm30\" }\n",
            "joints[0].motor.name",
        ),
        ("[[joints]]\nmotor = { torque = 1.0 }\n", "torque"),
        ("[[joints]]\n[[joints]]\n", "joints"),
        (
            "[[links]]\nstrain_gauges = [{}, {}, {}]\n",
            "links[0].strain_gauges",
        ),
        (
            "[[links]]\nstrain_gauges = [{ scale = -1.0 }]\n",
            "strain_gauges[0].scale",
        ),
        ("[payload]\nmass = 0.5\n", "payload.nominal.mass"),
        ("[motor]\n", "unknown field"),
    ] {
        let d = Dir::new("bad", Some(text));
        let e = d.rig().unwrap_err().to_string();
        assert!(e.contains(names), "{text:?}: {e}");
    }
    let d = Dir::new("missing", Some(""));
    std::fs::remove_file(d.path().join("overrides.toml")).unwrap();
    let e = d.rig().unwrap_err().to_string();
    assert!(e.contains("overrides.toml"), "{e}");
}
