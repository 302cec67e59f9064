//! `design export run.csv -o run.mat`: a run file in a format other tools read natively.

use super::{bad_input, read_run};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(after_help = "Example:\n  design export run.csv -o run.mat\n\n\
In MATLAB or Octave: `load run.mat; plot(run.t, run.yc_tip1); ylabel(units.yc_tip1)`. \
The file holds `run` (one N×1 double field per column), `units` and `columns` (each column's \
unit and CSV name, as text) and `source`. Python users read the CSV itself with \
`flexarm.read_run` (python/), which keeps the units.")]
pub struct ExportArgs {
    /// The run file (`design simulate` or `rtd-log`).
    pub run: PathBuf,
    /// Output file; its extension picks the format (`.mat`: MATLAB Level 5).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Run the command.
pub fn run(args: ExportArgs) -> ExitCode {
    if args.output.extension().and_then(|e| e.to_str()) != Some("mat") {
        return bad_input(format!(
            "{}: unknown export format; supported: .mat (MATLAB Level 5)",
            args.output.display()
        ));
    }
    let run = match read_run(&args.run) {
        Ok(r) => r,
        Err(e) => return bad_input(e),
    };
    match std::fs::write(&args.output, crate::export::run_to_mat(&run)) {
        Ok(()) => {
            println!(
                "{}: {} columns × {} rows",
                args.output.display(),
                run.columns.len(),
                run.len()
            );
            ExitCode::SUCCESS
        }
        Err(e) => bad_input(format!("{}: {e}", args.output.display())),
    }
}
