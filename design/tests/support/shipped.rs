//! Shared by the tests on the shipped configs (included with `#[path]`): their paths, and the
//! default 1DOF design's artifact, synthesised once per test binary.
#![allow(dead_code)]

use ctl::Artifact;
use design::synth::{Design, synth_rig};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// `configs/<name>` of the workspace.
pub fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

/// design-1dof.toml on rig1dof-horizontal.toml.
pub fn art_1dof() -> &'static Artifact {
    static A: OnceLock<Artifact> = OnceLock::new();
    A.get_or_init(|| {
        let d = Design::load(&cfg("design-1dof.toml")).unwrap();
        synth_rig(&cfg("rig1dof-horizontal.toml"), &d)
            .unwrap()
            .artifact
    })
}
