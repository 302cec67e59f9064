//! Rig files and the parameter database: the shipped rigs load, overrides apply, and every malformed
//! config gets an error naming the file, the field and the value.

mod common;
use model::config::{ActuatorOrder, BeamModel, Mounting, ParamDb};
use model::{ModelError, parse_rig};
use std::path::Path;

fn db() -> ParamDb {
    ParamDb::load(&common::configs().join("params.toml")).unwrap()
}

fn rig_text() -> String {
    std::fs::read_to_string(common::configs().join("rig1dof-horizontal.toml")).unwrap()
}

/// Parse a variant of the 1DOF rig, expecting an error; returns its message.
fn error_of(text: &str) -> String {
    let origin = Path::new("bad-rig.toml");
    match parse_rig(text, origin, &db()) {
        Ok(_) => panic!("accepted a malformed rig:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn assert_names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not name {p:?}");
    }
}

#[test]
fn shipped_rigs_load_with_their_components() {
    for (name, nj, mounting) in [
        ("rig1dof-horizontal", 1, Mounting::Horizontal),
        ("rig1dof-vertical", 1, Mounting::Vertical),
        ("rig2dof-horizontal", 2, Mounting::Horizontal),
        ("rig2dof-vertical", 2, Mounting::Vertical),
    ] {
        let r = common::rig(name);
        assert_eq!(r.name, name);
        assert_eq!(r.n_joints(), nj);
        assert_eq!(r.mounting, mounting);
        assert!(r.payload > 0.0 && r.payload <= r.payload_max && r.payload_max < 1.0);
        assert_eq!(r.digest.len(), 16);
        assert!(r.links.iter().all(|l| l.strain_gauges.len() == 2));
    }
    let r = common::rig("rig1dof-horizontal");
    assert_eq!(r.joints[0].motor.gear_ratio, 60.0);
    assert_eq!(r.links[0].beam.length, 0.6);
    assert_eq!(r.fidelity.beam, BeamModel::Modal);
    assert_eq!(r.fidelity.actuator, ActuatorOrder::Second);
}

#[test]
fn overrides_replace_database_fields_and_change_the_digest() {
    let base = parse_rig(&rig_text(), Path::new("a.toml"), &db()).unwrap();
    let text = rig_text()
        .replace(
            "motor = \"gm60\"",
            "motor = { name = \"gm60\", gear_ratio = 50.0 }",
        )
        .replace(
            "beam = \"alu600x3\"",
            "beam = { name = \"alu600x3\", length = 0.5 }",
        );
    let r = parse_rig(&text, Path::new("a.toml"), &db()).unwrap();
    assert_eq!(r.joints[0].motor.gear_ratio, 50.0);
    assert_eq!(r.joints[0].motor.inertia, base.joints[0].motor.inertia);
    assert_eq!(r.links[0].beam.length, 0.5);
    assert_ne!(r.digest, base.digest);
    let again = parse_rig(&text, Path::new("a.toml"), &db()).unwrap();
    assert_eq!(r.digest, again.digest);
}

#[test]
fn io_table_is_accepted_and_ignored() {
    let text = rig_text() + "\n[io.channels]\npot1 = { subdevice = 0, channel = 3 }\n";
    assert!(parse_rig(&text, Path::new("a.toml"), &db()).is_ok());
}

#[test]
fn fem_fidelity_reads_its_elements() {
    let r = parse_rig(
        &rig_text().replace("beam = \"modal\"", "beam = \"fem\""),
        Path::new("a.toml"),
        &db(),
    )
    .unwrap();
    assert_eq!(r.fidelity.beam, BeamModel::Fem { elements: 10 });
}

#[test]
fn unknown_component_name_is_reported() {
    let msg = error_of(&rig_text().replace("motor = \"gm60\"", "motor = \"gm99\""));
    assert_names(
        &msg,
        &[
            "bad-rig.toml",
            "joints[0].motor",
            "gm99",
            "params.toml",
            "gm60",
        ],
    );
}

#[test]
fn negative_length_is_reported() {
    let msg = error_of(&rig_text().replace(
        "beam = \"alu600x3\"",
        "beam = { name = \"alu600x3\", length = -0.6 }",
    ));
    assert_names(&msg, &["bad-rig.toml", "links[0].beam.length", "-0.6"]);
}

#[test]
fn missing_field_is_reported() {
    let msg = error_of(&rig_text().replace("mounting = \"horizontal\"\n", ""));
    assert_names(&msg, &["bad-rig.toml", "mounting"]);
    assert!(msg.contains("missing"), "{msg}");
    // a field missing from a database component
    let mut dbt = std::fs::read_to_string(common::configs().join("params.toml")).unwrap();
    dbt = dbt.replacen("gear_ratio = 60.0         # N\n", "", 1);
    let db = ParamDb::parse(&dbt, Path::new("db.toml")).unwrap();
    let e = parse_rig(&rig_text(), Path::new("r.toml"), &db)
        .unwrap_err()
        .to_string();
    assert_names(
        &e,
        &[
            "db.toml",
            "motors.gm60",
            "gear_ratio",
            "(missing)",
            "joints[0].motor",
            "r.toml",
        ],
    );
}

#[test]
fn zero_modes_is_reported() {
    let msg = error_of(&rig_text().replace("modes_per_link = 2", "modes_per_link = 0"));
    assert_names(
        &msg,
        &["bad-rig.toml", "fidelity.modes_per_link", "= 0", "1 to 5"],
    );
}

#[test]
fn unknown_mounting_is_reported() {
    let msg = error_of(&rig_text().replace("mounting = \"horizontal\"", "mounting = \"diagonal\""));
    assert_names(
        &msg,
        &[
            "bad-rig.toml",
            "mounting",
            "diagonal",
            "horizontal",
            "vertical",
        ],
    );
}

#[test]
fn other_malformed_values_are_reported() {
    for (from, to, parts) in [
        (
            "actuator = \"second\"",
            "actuator = \"third\"",
            vec!["fidelity.actuator", "third"],
        ),
        (
            "beam = \"modal\"",
            "beam = \"spline\"",
            vec!["fidelity.beam", "spline"],
        ),
        (
            "position = 0.30",
            "position = 0.9",
            vec!["links[0].strain_gauges[1].position", "0.9"],
        ),
        (
            "max = 0.3",
            "max = 0.05",
            vec!["payload.nominal.mass", "0.1"],
        ),
        (
            "range = [-2.5, 2.5]",
            "range = [2.5, -2.5]",
            vec!["joints[0].range", "2.5"],
        ),
        (
            "name = \"rig1dof-horizontal\"",
            "name = \"x\"\ncolour = \"red\"",
            vec!["colour"],
        ),
        (
            "dac = \"dac12\"",
            "dac = { name = \"dac12\", bits = 0 }",
            vec!["joints[0].dac.bits", "0"],
        ),
        (
            "pot = \"pot1turn\"",
            "pot = { name = \"pot1turn\", gian = 2.0 }",
            vec!["pots.pot1turn", "gian"],
        ),
    ] {
        let text = rig_text().replace(from, to);
        assert_ne!(text, rig_text(), "test replacement {from} not found");
        let msg = error_of(&text);
        assert_names(&msg, &parts);
        assert!(
            msg.contains("bad-rig.toml") || msg.contains("params.toml"),
            "{msg}"
        );
    }
}

#[test]
fn load_rig_reports_missing_files() {
    let e = model::load_rig(Path::new("/nonexistent/rig.toml")).unwrap_err();
    assert!(
        matches!(e, ModelError::File(model::files::FileError::Open { .. })),
        "{e:?}"
    );
    assert!(e.to_string().contains("/nonexistent/rig.toml"));
    // a rig whose database is missing
    let dir = std::env::temp_dir().join(format!("flexarm-model-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("r.toml");
    std::fs::write(
        &p,
        rig_text().replace("params = \"params.toml\"", "params = \"nope.toml\""),
    )
    .unwrap();
    let e = model::load_rig(&p).unwrap_err().to_string();
    assert!(e.contains("nope.toml"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn garbage_never_panics() {
    // Truncations of a valid file: each is either accepted or a clean error.
    let text = rig_text();
    for cut in (0..text.len()).step_by(7) {
        if text.is_char_boundary(cut) {
            let _ = parse_rig(&text[..cut], Path::new("t.toml"), &db());
        }
    }
}
