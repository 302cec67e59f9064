#![no_main]
//! Fuzz target `ctl_bin`: the body is [`fuzz_checks::ctl_bin::check`], which `cargo test` also
//! runs over `fuzz/corpus/ctl_bin/` (see fuzz/checks/tests/corpus.rs).

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fuzz_checks::ctl_bin::check(data));
