//! Rig config parser: text → [`model::parse_rig`] against the shipped parameter database
//! (`configs/params.toml`) → [`model::arm::ArmModel::new`].
//!
//! Invariants: a refused rig gets an error naming the rig file (or the database entry it
//! picked) and, for a value error, the field; an accepted rig holds only what validation
//! promises (1 or 2 joints and as many links, ranges with lo < hi around 0, payload within
//! 0..=max, gauges on their links, a 16-digit digest), and building its arm model returns,
//! with a model of 2·ndof states or an error, instead of panicking.

use model::config::{BeamModel, ParamDb};
use model::{ModelError, Rig};
use std::path::Path;
use std::sync::OnceLock;

/// The name the fuzzed text goes by in messages.
pub const ORIGIN: &str = "fuzz-rig.toml";

/// The shipped parameter database, parsed once.
pub fn db() -> &'static ParamDb {
    static DB: OnceLock<ParamDb> = OnceLock::new();
    DB.get_or_init(|| {
        ParamDb::parse(
            include_str!("../../../configs/params.toml"),
            Path::new("configs/params.toml"),
        )
        .expect("configs/params.toml parses")
    })
}

/// Check one input.
pub fn check(data: &[u8]) {
    let Some(text) = crate::text(data) else {
        return;
    };
    let _ = parse_and_build(text);
}

/// Parse `text` as a rig; check the invariants of the verdict. Returns it.
pub fn parse_and_build(text: &str) -> Result<Rig, ModelError> {
    let db = db();
    match model::parse_rig(text, Path::new(ORIGIN), db) {
        Ok(rig) => {
            accepted(&rig);
            build(&rig);
            Ok(rig)
        }
        Err(e) => {
            refused(&e, db, text);
            Err(e)
        }
    }
}

fn refused(e: &ModelError, db: &ParamDb, text: &str) {
    let msg = e.to_string();
    assert!(msg.len() <= 2048, "a {}-byte message: {msg}", msg.len());
    let origin = Path::new(ORIGIN);
    match e {
        ModelError::Syntax { file, message } => {
            assert_eq!(file, origin, "{msg}");
            assert!(!message.is_empty(), "syntax error without a message");
            // The source line is never quoted (the file may be anything: `/etc/shadow`).
            for line in text.lines().map(str::trim).filter(|l| l.len() >= 24) {
                assert!(!message.contains(line), "quotes the line {line:?}: {msg}");
            }
        }
        ModelError::Field { file, field, .. } => {
            assert!(file == origin || *file == db.file, "names no file: {msg}");
            assert!(!field.is_empty(), "field error names no field: {msg}");
            assert!(msg.contains(field.as_str()), "{msg}");
        }
        ModelError::UnknownComponent { file, field, .. } => {
            assert_eq!(file, origin, "{msg}");
            assert!(!field.is_empty(), "names no field: {msg}");
        }
        other => panic!("parse_rig returned a non-parse error: {other}"),
    }
}

fn accepted(rig: &Rig) {
    let n = rig.n_joints();
    assert!(n == 1 || n == 2, "{n} joints");
    assert_eq!(rig.links.len(), n, "links ≠ joints");
    assert!(!rig.name.trim().is_empty(), "empty name accepted");
    let f = &rig.fidelity;
    assert!((1..=5).contains(&f.modes_per_link), "{f:?}");
    if let BeamModel::Fem { elements } = f.beam {
        assert!((1..=40).contains(&elements), "{f:?}");
    }
    assert!(f.friction_smoothing.is_finite() && f.friction_smoothing > 0.0);
    for j in &rig.joints {
        let [lo, hi] = j.range;
        assert!(lo.is_finite() && hi.is_finite() && lo < hi && lo <= 0.0 && hi >= 0.0);
        let [a, b] = j.dac.range;
        assert!(a.is_finite() && b.is_finite() && a < b);
        assert!(j.motor.gear_ratio.is_finite() && j.motor.gear_ratio > 0.0);
    }
    for l in &rig.links {
        assert!(l.beam.length.is_finite() && l.beam.length > 0.0);
        for g in &l.strain_gauges {
            assert!(g.position > 0.0 && g.position <= l.beam.length, "{g:?}");
        }
    }
    assert!(rig.payload.is_finite() && rig.payload >= 0.0 && rig.payload <= rig.payload_max);
    assert!(
        rig.digest.len() == 16 && rig.digest.bytes().all(|b| b.is_ascii_hexdigit()),
        "digest {:?}",
        rig.digest
    );
}

fn build(rig: &Rig) {
    match model::arm::ArmModel::new(rig) {
        Ok(arm) => {
            assert_eq!(arm.n_joints(), rig.n_joints());
            assert!(arm.ndof > rig.n_joints(), "no flexible coordinates");
            assert_eq!(arm.m_rot.len(), arm.ndof * arm.ndof);
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}
