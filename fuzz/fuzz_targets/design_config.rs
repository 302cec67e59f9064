#![no_main]
//! Fuzz target `design_config`: the body is [`fuzz_checks::design_file::check`], which `cargo test` also
//! runs over `fuzz/corpus/design_config/` (see fuzz/checks/tests/corpus.rs).

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fuzz_checks::design_file::check(data));
