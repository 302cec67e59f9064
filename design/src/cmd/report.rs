//! `design report <rig.toml> --design design.toml -o report/`: synthesis, simulation, evaluation
//! and robustness of a design as Markdown and HTML with PNG and SVG figures (see [`crate::report`]).

use crate::report::{ReportSpec, report};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(after_help = "Example:\n  \
    design report configs/rig1dof-horizontal.toml --design configs/design-1dof.toml -o report/\n\n\
    Writes report/report.md, report/report.html and the figures (step, bode_<input>, poles, payload when the controller estimates it) as PNG and SVG.")]
pub struct ReportArgs {
    /// The rig description.
    pub rig: PathBuf,
    /// The design file (weights, schedule, limits, goals).
    #[arg(long)]
    pub design: PathBuf,
    /// Output directory.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Monte Carlo trials of the robustness section.
    #[arg(long, default_value_t = 8)]
    pub trials: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, default_value = "step:0.5@0.5")]
    pub reference: String,
    /// Simulated time of the step response and of each trial, s.
    #[arg(long, default_value_t = 4.0)]
    pub duration: f64,
}

pub fn run(args: ReportArgs) -> ExitCode {
    let spec = ReportSpec {
        trials: args.trials,
        seed: args.seed,
        reference: args.reference.clone(),
        duration: args.duration,
    };
    match report(&args.rig, &args.design, &args.output, &spec) {
        Ok(files) => {
            println!("{}\n{}", files.markdown.display(), files.html.display());
            for f in &files.figures {
                println!("{}", f.display());
            }
            if !files.goals_pass {
                println!("note: the nominal step response fails a goal (see the evaluation table)");
            }
            ExitCode::SUCCESS
        }
        Err(e) => super::bad_input(e),
    }
}
