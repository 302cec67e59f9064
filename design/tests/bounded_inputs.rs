//! Every input of `design` is bounded (RELIABILITY.md, "Bounded inputs"): grid sizes, sampling periods and
//! simulated durations are checked before anything is allocated, files must be regular and of
//! a bounded size, and no error quotes a file that is not of its kind. The binary cases run in a
//! child under `RLIMIT_AS` and a hang guard (`support/child.rs`). On the code before the fix: a
//! 1000 × 1000 grid and `ts = 1e-300` were accepted, `design simulate --duration 1e9` aborted on
//! its allocation, `/dev/zero` as a model was read until memory ran out, and a rig whose
//! `params` named a shadow-like file printed its first line.

#[path = "support/child.rs"]
mod child;
#[path = "support/shipped.rs"]
mod shipped;

use child::{SECRET, fifo, sparse};
use design::synth::{Design, SynthError};
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    child::tmp("design", name)
}

fn design(args: &[&std::ffi::OsStr]) -> child::Outcome {
    let mut c = Command::new(env!("CARGO_BIN_EXE_design"));
    c.args(args);
    child::run(c)
}

const BASE: &str = "[weights]\nq_p = 1.0\nq_v = 1.0\nq_i = 1.0\nr = 1.0\n";

fn field_error(text: &str) -> (String, String) {
    match Design::parse(text, "d.toml") {
        Err(SynthError::Field {
            field, expected, ..
        }) => (field, expected),
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn a_1000_by_1000_grid_is_refused_before_any_synthesis() {
    let text = format!(
        "{BASE}[[schedule.axes]]\nvar = \"theta_b1\"\nmin = -1.0\nmax = 1.0\npoints = 1000\n\
         [[schedule.axes]]\nvar = \"payload\"\nmin = 0.0\nmax = 0.5\npoints = 1000\n"
    );
    let (field, expected) = field_error(&text);
    assert_eq!(field, "schedule.axes");
    assert!(expected.contains("at most 1024 grid points"), "{expected}");
    let msg = Design::parse(&text, "d.toml").unwrap_err().to_string();
    assert!(msg.contains("1000 × 1000"), "{msg}");
    // At the bound it is accepted: 32 × 32.
    let ok = text.replace("points = 1000", "points = 32");
    assert!(Design::parse(&ok, "d.toml").is_ok());
}

#[test]
fn an_explicit_grid_longer_than_the_axis_bound_is_refused_and_quoted_short() {
    let grid: Vec<String> = (0..5000).map(|k| format!("{k}.0")).collect();
    let text = format!(
        "{BASE}[[schedule.axes]]\nvar = \"payload\"\ngrid = [{}]\n",
        grid.join(", ")
    );
    let msg = Design::parse(&text, "d.toml").unwrap_err().to_string();
    assert!(msg.contains("schedule.axes[0].grid = 5000 values"), "{msg}");
    assert!(msg.len() < 300, "{msg}");
    // A long value in a message is cut (here a decreasing grid of 900 values).
    let grid: Vec<String> = (0..900).rev().map(|k| format!("{k}.0")).collect();
    let text = format!(
        "{BASE}[[schedule.axes]]\nvar = \"payload\"\ngrid = [{}]\n",
        grid.join(", ")
    );
    let msg = Design::parse(&text, "d.toml").unwrap_err().to_string();
    assert!(msg.contains("strictly increasing"), "{msg}");
    assert!(msg.contains("… ("), "not cut: {msg}");
    assert!(msg.len() < 400, "{} bytes: {msg}", msg.len());
}

#[test]
fn ts_outside_what_rtd_runs_is_refused_by_the_design_file() {
    for ts in ["1e-300", "5e-6", "2.0"] {
        let (field, expected) = field_error(&format!("ts = {ts}\n{BASE}"));
        assert_eq!(field, "ts", "{ts}");
        assert!(expected.contains("[0.00001, 1] s"), "{ts}: {expected}");
    }
    assert!(Design::parse(&format!("ts = 1e-5\n{BASE}"), "d.toml").is_ok());
    assert!(Design::parse(&format!("ts = 1.0\n{BASE}"), "d.toml").is_ok());
}

#[test]
fn simulate_refuses_a_duration_of_more_samples_than_the_bound() {
    let bin = tmp("ctl-1dof.bin");
    ctl::save(&bin, shipped::art_1dof()).unwrap();
    let rig = shipped::cfg("rig1dof-horizontal.toml");
    let out = tmp("never.csv");
    let o = design(&[
        "simulate".as_ref(),
        rig.as_os_str(),
        "--controller".as_ref(),
        bin.as_os_str(),
        "--duration".as_ref(),
        "1e9".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert!(
        o.code.is_some_and(|c| c != 0) && o.signal.is_none(),
        "{o:?}"
    );
    assert!(
        o.stderr.contains("duration = 1000000000 s")
            && o.stderr.contains("more than 10000000 samples"),
        "{}",
        o.stderr
    );
    // The library says the same, before allocating.
    assert!(matches!(
        design::simulate::sample_count(1e9, 1e-3),
        Err(design::simulate::SimError::TooLong { .. })
    ));
    assert_eq!(design::simulate::sample_count(5.0, 1e-3).unwrap(), 5000);
}

#[test]
fn a_model_or_design_file_that_is_a_device_a_fifo_or_huge_is_refused() {
    let f = tmp("model.fifo");
    fifo(&f);
    let big = tmp("big-design.toml");
    sparse(&big, BASE.as_bytes(), 100 << 20);
    let design_toml = shipped::cfg("design-1dof.toml");
    let out = tmp("never.bin");
    for (model, dfile, expect) in [
        (
            Path::new("/dev/zero"),
            design_toml.as_path(),
            "found a character device",
        ),
        (f.as_path(), design_toml.as_path(), "found a FIFO"),
        (
            Path::new("/dev/null"),
            big.as_path(),
            "design file is 104857600 bytes",
        ),
    ] {
        let o = design(&[
            "synth".as_ref(),
            "--model".as_ref(),
            model.as_os_str(),
            "--design".as_ref(),
            dfile.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        assert!(
            o.code.is_some_and(|c| c != 0) && o.signal.is_none(),
            "{o:?}"
        );
        assert!(o.stderr.contains(expect), "{expect}: {}", o.stderr);
        assert!(o.stderr_len < 4096, "a {}-byte error", o.stderr_len);
    }
    let _ = std::fs::remove_file(&big);
}

#[test]
fn a_rig_whose_params_is_a_secret_file_is_refused_without_quoting_it() {
    let dir = tmp("secret");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("shadow"), format!("{SECRET}\n")).unwrap();
    let rig = std::fs::read_to_string(shipped::cfg("rig1dof-horizontal.toml"))
        .unwrap()
        .replace("params = \"params.toml\"", "params = \"shadow\"");
    let rig_path = dir.join("rig.toml");
    std::fs::write(&rig_path, rig).unwrap();
    let o = design(&["modes".as_ref(), rig_path.as_os_str()]);
    assert!(
        o.code.is_some_and(|c| c != 0) && o.signal.is_none(),
        "{o:?}"
    );
    assert!(o.stderr.contains("shadow"), "names no file: {}", o.stderr);
    assert!(o.stderr.contains("line 1, column"), "{}", o.stderr);
    assert!(
        !o.stderr.contains("S3cr3t"),
        "printed the secret: {}",
        o.stderr
    );
    assert!(
        !o.stderr.contains("root:"),
        "printed the secret: {}",
        o.stderr
    );
}

#[test]
fn evaluate_on_a_file_that_is_not_a_run_does_not_print_it() {
    let p = tmp("shadow.csv");
    std::fs::write(&p, format!("{SECRET}\nalice,hunter2\n")).unwrap();
    let o = design(&["evaluate".as_ref(), p.as_os_str()]);
    assert!(
        o.code.is_some_and(|c| c != 0) && o.signal.is_none(),
        "{o:?}"
    );
    assert!(o.stderr.contains("not a run file"), "{}", o.stderr);
    assert!(
        !o.stderr.contains("S3cr3t"),
        "printed the secret: {}",
        o.stderr
    );
    let o = design(&["evaluate".as_ref(), "/dev/zero".as_ref()]);
    assert!(
        o.code.is_some_and(|c| c != 0) && o.signal.is_none(),
        "{o:?}"
    );
    assert!(
        o.stderr.contains("found a character device"),
        "{}",
        o.stderr
    );
}
