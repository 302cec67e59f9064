//! Shared helpers for the model tests (included with `mod common;`).
#![allow(dead_code)]

use model::Rig;
use std::path::PathBuf;

pub fn configs() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs")
}

pub fn rig(name: &str) -> Rig {
    model::load_rig(&configs().join(format!("{name}.toml"))).unwrap_or_else(|e| panic!("{e}"))
}

/// max |a − b| / max(|b|, floor)
pub fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}
