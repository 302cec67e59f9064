//! The bodies of flexarm's fuzz targets, one module per parser of untrusted input.
//!
//! Each module has a `check(data: &[u8])` that feeds the bytes to the parser and asserts what
//! must hold for any input, beyond "no panic": an accepted input satisfies the parser's
//! documented guarantees (a loaded `ctl.bin` re-encodes to the same bytes and builds a
//! controller whose output stays in its limits; a validated command is in range), a refused one
//! gets an error that names what is wrong. A failed assertion is a bug, found by the fuzzer.
//!
//! The same functions run in two places:
//! - `fuzz/fuzz_targets/<target>.rs` (cargo-fuzz, nightly, outside the workspace) calls them
//!   with libFuzzer's inputs;
//! - `tests/corpus.rs` (stable, in `cargo test`) replays every file of `fuzz/corpus/<target>/`
//!   and `fuzz/regressions/<target>/` through them.
//!
//! ```
//! // A well-formed artifact passes; garbage is refused with an error, not a panic.
//! let a = ctl::testing::ArtifactBuilder::new(2, 1, 2, 1).build();
//! fuzz_checks::ctl_bin::check(&ctl::to_bytes(&a).unwrap());
//! fuzz_checks::ctl_bin::check(b"FLEXCTL\0 not really");
//! ```

pub mod command;
pub mod ctl_bin;
pub mod design_file;
pub mod reference;
pub mod rig;

/// A target's body: panics (fails an assertion) on a bug.
pub type Check = fn(&[u8]);

/// The fuzz targets, by the name of their corpus folder, with their check.
pub const TARGETS: [(&str, Check); 5] = [
    ("ctl_bin", ctl_bin::check),
    ("rig_config", rig::check),
    ("design_config", design_file::check),
    ("reference_spec", reference::check),
    ("command", command::check),
];

/// The input as text, if it is UTF-8 (the TOML and spec parsers take `&str`).
fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}
