//! The hand-offs to the users' own tools, on a run `design simulate` wrote: Python's
//! `flexarm.read_run` (python/) reads every column with its unit and every value bit for bit, and
//! the `.mat` file of `design export`, read by an independent reader (scipy.io.loadmat), holds the
//! same columns, units and values.

use design::run::Run;
use std::path::PathBuf;
use std::process::Command;

#[path = "support/cli.rs"]
mod cli;

use cli::{Scratch, design_ok, root};

/// A 1 s simulated run of the shipped 1DOF design, in a scratch directory.
fn simulated_run() -> (Scratch, PathBuf) {
    let scratch = Scratch::new("handoff");
    let dir = scratch.0.clone();
    let cfg = |f: &str| root().join("configs").join(f).display().to_string();
    design_ok(
        &dir,
        &[
            "synth",
            &cfg("rig1dof-horizontal.toml"),
            "--design",
            &cfg("design-1dof.toml"),
            "-o",
            "ctl.bin",
        ],
    );
    design_ok(
        &dir,
        &[
            "simulate",
            &cfg("rig1dof-horizontal.toml"),
            "--controller",
            "ctl.bin",
            "--reference",
            "move:0.5@0.2",
            "--duration",
            "1",
            "-o",
            "run.csv",
        ],
    );
    (scratch, dir.join("run.csv"))
}

/// Runs `script` with the repository's python/ on the path; its stdout lines.
fn python(script: &str) -> Vec<String> {
    let out = Command::new("python3")
        .args(["-c", script])
        .env("PYTHONPATH", root().join("python"))
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "python: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

/// Each column as `name|unit|bits bits …` (the f64 bit patterns, so that equality is exact).
fn rust_lines(run: &Run) -> Vec<String> {
    run.columns
        .iter()
        .zip(&run.data)
        .map(|(c, d)| {
            let bits: Vec<String> = d.iter().map(|v| v.to_bits().to_string()).collect();
            format!("{}|{}|{}", c.name, c.unit, bits.join(" "))
        })
        .collect()
}

const BITS: &str = "import struct\n\
def bits(values):\n    return ' '.join(str(struct.unpack('<Q', struct.pack('<d', float(v)))[0]) for v in values)\n";

#[test]
fn pandas_reads_every_column_with_its_unit_bit_for_bit() {
    let (_scratch, csv) = simulated_run();
    let run = Run::read(&csv).unwrap();
    assert!(run.len() >= 1000 && run.columns.len() >= 8);
    let lines = python(&format!(
        "{BITS}import flexarm\nrun = flexarm.read_run({csv:?})\n\
         for c in run.columns:\n    print(c + '|' + run.attrs['units'][c] + '|' + bits(run[c]))\n",
        csv = csv.display().to_string()
    ));
    assert_eq!(lines, rust_lines(&run));
}

#[test]
fn the_mat_file_holds_the_runs_columns_units_and_values() {
    let (scratch, csv) = simulated_run();
    design_ok(&scratch.0, &["export", "run.csv", "-o", "run.mat"]);
    let run = Run::read(&csv).unwrap();
    let mat = scratch.0.join("run.mat").display().to_string();
    let lines = python(&format!(
        "{BITS}import scipy.io\nm = scipy.io.loadmat({mat:?}, squeeze_me=True)\n\
         data, units, names = m['run'], m['units'], m['columns']\n\
         assert str(m['source']).endswith('run.csv')\n\
         for f in data.dtype.names:\n    \
         print(str(names[f].item()) + '|' + str(units[f].item()) + '|' + bits(data[f].item()))\n"
    ));
    assert_eq!(lines, rust_lines(&run));
}

#[test]
fn export_refuses_an_unknown_format_naming_the_supported_one() {
    let out = Command::new(env!("CARGO_BIN_EXE_design"))
        .args(["export", "run.csv", "-o", "run.parquet"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("supported: .mat"), "{err}");
}
