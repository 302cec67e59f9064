//! `design tune RIG --design DESIGN.toml -o TUNED.toml [--budget N] [--json]`: search the design
//! weights against the design file's goals, robustly, print the trade-off, write the tuned file.

use super::{bad_input, print};
use crate::tune::{DEFAULT_DURATION, SearchSpec, TuneSpec, report, tune};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(after_help = "Example:\n  \
    design tune configs/rig1dof-horizontal.toml --design configs/design-1dof.toml -o tuned.toml\n  \
    design synth configs/rig1dof-horizontal.toml --design tuned.toml -o ctl.bin\n\n\
    Each candidate is synthesised and run on the nonlinear plant with one more mode per link than\n\
    the design model, sensor noise on, the payload nominal and 20 % off both ways (the online\n\
    estimator on). Score: the worst over those runs of value/goal for every [goals] entry (≤ 1:\n\
    met), plus a small effort term. The output is the design file with only the weights replaced.\n\
    Exit status: 0 written (the report says whether the goals are met), 2 bad input.\n\
    JSON keys: output, rig, design, reference, duration_s, seed, plant_modes_per_link, scenarios,\n\
    params, candidates, iterations, time_s, start, best, goals_met, validation {seed, start_score,\n\
    best_score, best_goals_met}, top, pareto, notes.")]
pub struct TuneArgs {
    /// The rig description.
    pub rig: PathBuf,
    /// The design file to start from; its `[goals]` are the aim.
    #[arg(long, value_name = "DESIGN_TOML")]
    pub design: PathBuf,
    /// Where to write the tuned design file.
    #[arg(short, long, value_name = "TUNED_TOML")]
    pub output: PathBuf,
    /// Most candidates to judge (each one synthesis and up to one run per scenario).
    #[arg(long, default_value_t = SearchSpec::default().budget)]
    pub budget: usize,
    /// The reference the goals are stated for (default: r2r:0.5,T@0.5 on every joint, T = 0.5 s or
    /// the shortest the rig's rate limits allow).
    #[arg(long)]
    pub reference: Option<String>,
    /// Simulated time of each run, s.
    #[arg(long, default_value_t = DEFAULT_DURATION)]
    pub duration: f64,
    /// Seed of the sensor noise (same seed, same result).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads judging candidates.
    #[arg(long, default_value_t = SearchSpec::default().threads)]
    pub threads: usize,
    /// The feedforward the candidates run with (default: the model's, as `design simulate`).
    #[arg(long, value_name = "MODE")]
    pub feedforward: Option<ctl::Feedforward>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: TuneArgs) -> ExitCode {
    let mut spec = TuneSpec::new(&args.rig, &args.design);
    spec.reference = args.reference.clone();
    spec.duration = args.duration;
    spec.seed = args.seed;
    spec.search.budget = args.budget;
    spec.search.threads = args.threads.max(1);
    spec.feedforward = args.feedforward;
    let tuned = match tune(&spec) {
        Ok(t) => t,
        Err(e) => return bad_input(e),
    };
    if let Err(e) = std::fs::write(&args.output, &tuned.text) {
        return bad_input(format!("cannot write {}: {e}", args.output.display()));
    }
    let out = args.output.display().to_string();
    print(&if args.json {
        report::json(&tuned, &out)
    } else {
        format!("{}wrote {out}", report::text(&tuned))
    })
}
