#![no_main]
//! Fuzz target `reference_spec`: the body is [`fuzz_checks::reference::check`], which `cargo test` also
//! runs over `fuzz/corpus/reference_spec/` (see fuzz/checks/tests/corpus.rs).

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fuzz_checks::reference::check(data));
