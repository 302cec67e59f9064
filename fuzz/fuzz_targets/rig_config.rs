#![no_main]
//! Fuzz target `rig_config`: the body is [`fuzz_checks::rig::check`], which `cargo test` also
//! runs over `fuzz/corpus/rig_config/` (see fuzz/checks/tests/corpus.rs).

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fuzz_checks::rig::check(data));
