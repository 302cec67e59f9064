//! `rtd` end to end against the C-ABI test double, loaded in place of libcomedi.so.0 through
//! LD_LIBRARY_PATH: `rtd probe`, a run with `--comedi` (one input list per cycle, heartbeat,
//! safe output at the end), and an injected fault that ends the run safe with the cause named
//! and latches: the next start writes only the safe output. A second `rtd` on the same card
//! is refused before it opens it.
#![cfg(feature = "comedi")]

mod comedi_common;

use std::path::Path;
use std::process::{Command, Output};

use comedi_common::*;

/// strain_1 reads AI 7 on 0..10 V; 0 V there is code 0, a range limit: give it 1 V.
const STRAIN_1: &str = "[[inputs]]\nsubdevice = 0\nchannel = 7\nvolts = [1.0]\n";

fn rtd(dir: &Path, board: &str, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rtd"))
        .args(args)
        .envs(double_env(dir, board))
        .env("RUST_LOG", "warn")
        .current_dir(dir)
        .output()
        .expect("run rtd")
}

/// A constant-output controller for RIG_IO's 4 measurements and 2 outputs: u = u0 = (2, 3), on
/// the whole rig `rtd` verifies it against.
fn write_controller(dir: &Path) {
    std::fs::write(dir.join("rig.toml"), rig_io_full()).expect("write rig");
    let a = rig_io_controller(&dir.join("rig.toml"), [2.0, 3.0]);
    std::fs::write(dir.join("ctl.bin"), ctl::to_bytes(&a).expect("serialise"))
        .expect("write ctl.bin");
}

const RUN: [&str; 18] = [
    "--controller",
    "ctl.bin",
    "--comedi",
    "/dev/comedi0",
    "--rig",
    "rig.toml",
    "--fast",
    "--duration",
    "0.2",
    "--no-telemetry",
    "--allow-non-rt",
    "--allow-root",
    "--stats-json",
    "stats.json",
    "--state-dir",
    "state",
    "--lock-dir",
    "lock",
];

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn rtd_probe_lists_the_double_board() {
    let dir = scratch("rtd-probe");
    let out = rtd(&dir, &board(""), &["probe", "/dev/comedi0"]);
    let s = text(&out);
    assert!(out.status.success(), "{s}");
    assert!(
        s.contains("board: test-card") && s.contains("subdevice 1: analog output, 2 channels"),
        "{s}"
    );
    assert!(s.contains("[io]") && s.contains("[io.heartbeat]"), "{s}");
    let out = rtd(&dir, &board(""), &["probe", "--json"]);
    assert!(out.status.success(), "{}", text(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["board"], "test-card");
    assert_eq!(v["subdevices"].as_array().map(Vec::len), Some(4));
    assert_eq!(v["subdevices"][0]["ranges"][2]["max"], 10.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rtd_runs_against_the_double_one_input_list_per_cycle_and_ends_safe() {
    let dir = scratch("rtd-run");
    write_controller(&dir);
    let out = rtd(&dir, &board(STRAIN_1), &RUN);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).expect("stats"))
            .expect("JSON");
    let cycles = stats["cycles"].as_u64().expect("cycles");
    assert_eq!(cycles, 200, "0.2 s at 1 ms");
    let r = record(&dir.join("record.json"));
    let reads = lists(&r)
        .iter()
        .filter(|l| insns(l).iter().any(|i| kind(i) == "read"))
        .count() as u64;
    assert_eq!(
        reads, cycles,
        "one instruction list with the inputs per cycle"
    );
    let beats = lists(&r)
        .iter()
        .filter(|l| insns(l).iter().any(|i| kind(i) == "bits"))
        .count() as u64;
    assert_eq!(beats, cycles, "the heartbeat once per cycle");
    // The controller drove u = (2, 3): u1 ±10 V → code 39321; u2 = 3 → (3 − 1)/2 = 1 V of 0..5 V →
    // 13107. The last writes are the safe output.
    let writes = dac_writes(&r);
    assert!(
        writes.iter().any(|w| (w.0, w.1, w.2) == (1, 1, 39321)),
        "{:?}",
        &writes[..4]
    );
    assert!(writes.iter().any(|w| (w.0, w.1, w.2) == (1, 0, 13107)));
    let tail: Vec<_> = writes[writes.len() - 2..]
        .iter()
        .map(|w| (w.0, w.1, w.2))
        .collect();
    assert_eq!(tail, [(1, 1, 32768), (1, 0, 0)]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rtd_faults_on_an_injected_read_error_and_ends_safe_naming_it() {
    let dir = scratch("rtd-fault");
    write_controller(&dir);
    let out = rtd(
        &dir,
        &board(&format!("{STRAIN_1}[faults]\nread_error_at = 50\n")),
        &RUN,
    );
    let s = text(&out);
    assert_eq!(out.status.code(), Some(3), "ends in a latched fault: {s}");
    assert!(s.contains("fault: I/O read"), "the cause is named: {s}");
    let r = record(&dir.join("record.json"));
    let all = lists(&r);
    let failed = all
        .iter()
        .position(|l| l["returned"] == -1)
        .expect("the failed read");
    let after = &all[failed + 1..];
    assert!(
        after
            .iter()
            .all(|l| insns(l).iter().all(|i| kind(i) == "write")),
        "only safe writes after the fault"
    );
    let safe: Vec<_> = after
        .iter()
        .flat_map(insns)
        .map(|i| (spec(&i).0, spec(&i).1, word(&i, 0)))
        .collect();
    assert!(
        safe.contains(&(1, 1, 32768)) && safe.contains(&(1, 0, 0)),
        "{safe:?}"
    );
    let beats = all[..failed]
        .iter()
        .filter(|l| insns(l).iter().any(|i| kind(i) == "bits"))
        .count();
    assert_eq!(beats, 49, "49 good cycles, then the heartbeat stops");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The rig name of the controller in `dir`.
fn rig_of(dir: &Path) -> String {
    ctl::load(&dir.join("ctl.bin"))
        .expect("ctl.bin")
        .provenance
        .rig
}

fn reset(dir: &Path, rig: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rtd"))
        .args([
            "reset",
            "--rig",
            rig,
            "--state-dir",
            "state",
            "--lock-dir",
            "lock",
        ])
        .current_dir(dir)
        .output()
        .expect("run rtd reset")
}

#[test]
fn after_a_fault_the_next_start_writes_only_the_safe_output_until_reset() {
    let dir = scratch("rtd-held");
    write_controller(&dir);
    let faulty = board(&format!("{STRAIN_1}[faults]\nread_error_at = 50\n"));
    let out = rtd(&dir, &faulty, &RUN);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out));
    // A healthy card now, and a fresh record: the rig is held all the same.
    std::fs::remove_file(dir.join("record.json")).expect("the fault run's record");
    let out = rtd(&dir, &board(STRAIN_1), &RUN);
    let s = text(&out);
    assert_eq!(out.status.code(), Some(4), "held: {s}");
    assert!(
        s.contains("is held: fault at") && s.contains("I/O read"),
        "the kept reason: {s}"
    );
    assert!(
        s.contains("the safe output was written to /dev/comedi0"),
        "{s}"
    );
    let r = record(&dir.join("record.json"));
    let all = lists(&r);
    assert!(
        all.iter().flat_map(insns).all(|i| kind(&i) == "write"),
        "no read, no heartbeat while held: {all:?}"
    );
    let writes: Vec<_> = dac_writes(&r).iter().map(|w| (w.0, w.1, w.2)).collect();
    assert!(!writes.is_empty(), "the safe output was written");
    assert!(
        writes
            .iter()
            .all(|w| matches!(w, (1, 1, 32768) | (1, 0, 0))),
        "only the safe codes: {writes:?}"
    );
    // The operator's reset; then the loop runs (200 cycles of reads) again.
    let rig = rig_of(&dir);
    let rs = reset(&dir, &rig);
    assert!(rs.status.success(), "{}", text(&rs));
    let out = rtd(&dir, &board(STRAIN_1), &RUN);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let reads = lists(&record(&dir.join("record.json")))
        .iter()
        .filter(|l| insns(l).iter().any(|i| kind(i) == "read"))
        .count();
    assert_eq!(reads, 200);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_second_rtd_on_the_same_card_is_refused_before_it_opens_it() {
    use std::io::{BufRead, BufReader};
    let dir = scratch("rtd-owner-1");
    write_controller(&dir);
    let mut first = Command::new(env!("CARGO_BIN_EXE_rtd"))
        .args(&RUN[..6])
        .args(["--duration", "20", "--no-telemetry", "--allow-non-rt"])
        .args(["--allow-root", "--state-dir", "state", "--lock-dir", "lock"])
        .envs(double_env(&dir, &board(STRAIN_1)))
        .env("RUST_LOG", "info")
        .current_dir(&dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("first rtd");
    let mut lines = BufReader::new(first.stderr.take().expect("stderr")).lines();
    let armed = lines
        .by_ref()
        .map_while(Result::ok)
        .any(|l| l.contains("[10/10] arm"));
    assert!(armed, "the first rtd never armed");
    std::thread::spawn(move || lines.for_each(drop));

    // Another rig name, its own double record, the same card and lock directory.
    let second = scratch("rtd-owner-2");
    let other_rig = rig_io_full().replace("rig-under-test", "another-rig");
    std::fs::write(second.join("rig.toml"), other_rig).expect("rig");
    let a = rig_io_controller(&second.join("rig.toml"), [0.0, 0.0]);
    ctl::save(&second.join("ctl.bin"), &a).expect("ctl.bin");
    let lock = dir.join("lock");
    let mut args: Vec<&str> = RUN.to_vec();
    let n = args.len();
    let lock_arg = lock.to_str().expect("utf-8 path");
    args[n - 1] = lock_arg;
    let out = rtd(&second, &board(STRAIN_1), &args);
    let s = text(&out);
    let _ = nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(first.id() as i32),
        nix::sys::signal::Signal::SIGTERM,
    );
    let ended = first.wait().expect("first rtd");
    assert_eq!(out.status.code(), Some(5), "busy: {s}");
    assert!(
        s.contains(&format!(
            "device /dev/comedi0 is owned by another rtd (pid {}",
            first.id()
        )),
        "the holder is named: {s}"
    );
    assert!(
        !second.join("record.json").exists(),
        "the second rtd never called comedi_open (the double records from the first open)"
    );
    assert!(ended.success(), "the owner ran on undisturbed");
    assert!(dir.join("record.json").is_file());
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&second);
}
