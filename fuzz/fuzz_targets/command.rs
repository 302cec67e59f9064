#![no_main]
//! Fuzz target `command`: the body is [`fuzz_checks::command::check`], which `cargo test` also
//! runs over `fuzz/corpus/command/` (see fuzz/checks/tests/corpus.rs).

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fuzz_checks::command::check(data));
