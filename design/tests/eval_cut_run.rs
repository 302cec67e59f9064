//! A run file cut mid-row (a logger killed, a full disk): `design evaluate` and `design plot`
//! read its whole rows, warn about the cut one, and succeed.

#[path = "eval_support.rs"]
mod support;

use design::eval::evaluate;
use design::run::Run;
use std::process::Command;
use support::{Synth, scratch};

fn design(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_design"))
        .args(args)
        .output()
        .unwrap()
}

/// The synthetic run's text and the same text cut in the middle of its last row.
fn whole_and_cut() -> (String, String, usize) {
    let whole = Synth::default().csv();
    let last_row_start = whole[..whole.len() - 1].rfind('\n').unwrap() + 1;
    let last_row = &whole[last_row_start..];
    // Halfway through the last row, inside a number: what a 64 KiB buffer flush leaves.
    let cut = whole[..last_row_start + last_row.len() / 2].to_string();
    let rows = whole.lines().count() - 1;
    (whole, cut, rows)
}

#[test]
fn evaluate_reads_the_whole_rows_of_a_file_cut_mid_row_with_a_warning() {
    let (whole, cut, rows) = whole_and_cut();
    let dir = scratch("eval_cut_run");
    let path = dir.join("cut.csv");
    std::fs::write(&path, &cut).unwrap();

    let out = design(&["evaluate".as_ref(), path.as_os_str(), "--json".as_ref()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("warning:")
            && stderr.contains(&format!("line {}", rows + 1))
            && stderr.contains("cut short")
            && stderr.contains(&format!("{} whole rows", rows - 1)),
        "{stderr}"
    );
    // The metrics are those of the whole rows: the run without its last row.
    let kept = &whole[..whole[..whole.len() - 1].rfind('\n').unwrap() + 1];
    let expected = evaluate(&Run::parse(kept, "kept.csv").unwrap()).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["metrics"]["duration_s"], expected.duration_s, "{v}");

    let table = Run::read(&path).unwrap();
    assert_eq!(table.len(), rows - 1);
    assert_eq!(table.cut.as_ref().map(|c| c.line), Some(rows + 1));
    // A file that ends with its newline reads whole, with nothing to warn about.
    std::fs::write(&path, &whole).unwrap();
    let table = Run::read(&path).unwrap();
    assert_eq!((table.len(), table.cut), (rows, None));
}

#[test]
fn plot_draws_a_file_cut_mid_row_with_a_warning() {
    let (_, cut, _) = whole_and_cut();
    let dir = scratch("plot_cut_run");
    let path = dir.join("cut.csv");
    std::fs::write(&path, &cut).unwrap();
    let fig = dir.join("cut.svg");
    let out = design(&[
        "plot".as_ref(),
        path.as_os_str(),
        "-o".as_ref(),
        fig.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("cut short"), "{stderr}");
    assert!(std::fs::metadata(&fig).unwrap().len() > 0);
}
