//! What the tests that run the `design` binary share: a scratch directory removed when the test
//! ends (passed or failed), a run of `design` that must succeed, and the measurement noise a
//! linearised model's design file needs. Included with `#[path]`.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// A directory of its own, created empty and removed on drop.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(tag: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("design-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs `design args` in `dir`; panics with its stderr unless it succeeds; its stdout.
pub fn design_ok(dir: &Path, args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_design"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "design {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// One noise variance per measurement of `design linearize --json`'s output, by unit (pot rad²,
/// tacho (rad/s)², strain gauge µε²), as a design file for a `--model` needs them.
pub fn noise_by_unit(model: &serde_json::Value) -> Vec<f64> {
    model["measurements"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| match m["unit"].as_str() {
            Some("rad") => 1e-7,
            Some("rad/s") => 1e-5,
            _ => 0.25,
        })
        .collect()
}
