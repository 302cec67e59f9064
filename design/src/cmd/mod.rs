//! One module per `design` subcommand: each has its clap `Args` and a `run(args) -> ExitCode` that
//! prints the result (human text, or JSON with `--json`) and maps errors to exit codes
//! (0 success, 2 bad input such as a malformed config; messages on stderr).

pub mod animate;
pub mod bode;
pub mod evaluate;
pub mod example;
pub mod export;
pub mod identify;
pub mod inspect;
pub mod linearize;
pub mod modes;
pub mod panel;
pub mod plot;
pub mod pzmap;
pub mod reduce;
pub mod replay;
pub mod report;
pub mod robustness;
pub mod shapes;
pub mod shell;
pub mod simulate;
pub mod synth;
pub mod tune;
pub mod zeros;

use nalgebra::{DMatrix, DVector};
use std::process::ExitCode;

/// A matrix as row-major nested arrays (the file convention).
pub fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

/// A vector as an array.
pub fn vector(v: &DVector<f64>) -> Vec<f64> {
    v.iter().copied().collect()
}

/// Print a bad-input error and return exit code 2.
pub fn bad_input(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(2)
}

/// Reads a run file; a last row cut short (a logger killed, a full disk) is left out with a
/// warning on stderr, so the whole rows before it are still evaluated or plotted.
pub fn read_run(path: &std::path::Path) -> Result<crate::run::Run, crate::run::RunError> {
    let run = crate::run::Run::read(path)?;
    if let Some(cut) = &run.cut {
        eprintln!("warning: {}", cut.warning(&run.path, run.len()));
    }
    Ok(run)
}

/// Print `out` (JSON text or a report) and return success.
pub fn print(out: &str) -> ExitCode {
    use std::io::Write;
    // A closed pipe (`design inspect ctl.bin | head`) is not an error worth a panic.
    let _ = writeln!(std::io::stdout(), "{out}");
    ExitCode::SUCCESS
}

/// A matrix as aligned text rows, labelled.
pub fn format_matrix(
    name: &str,
    m: &DMatrix<f64>,
    row_names: &[String],
    col_names: &[String],
) -> String {
    let mut s = format!("{name} ({}×{}):\n", m.nrows(), m.ncols());
    s += &format!("{:>12}", "");
    for c in col_names {
        s += &format!(" {c:>11.11}");
    }
    s.push('\n');
    for r in 0..m.nrows() {
        s += &format!(
            "{:>12.12}",
            row_names.get(r).map(String::as_str).unwrap_or("")
        );
        for c in 0..m.ncols() {
            s += &format!(" {:>11.4e}", m[(r, c)]);
        }
        s.push('\n');
    }
    s
}
