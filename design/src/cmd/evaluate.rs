//! `design evaluate run.csv [--goals design.toml] [--json]`: the metrics of a run and, with
//! goals, the pass/fail table. Exit 0 when every goal is met, 1 when one fails, 2 on bad input.

use crate::eval::{self, GoalRow, Goals, Metrics, StepMetrics};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(after_help = "Example:\n  design evaluate run.csv --goals configs/design_1dof.toml")]
pub struct EvaluateArgs {
    /// The run file (from `design simulate` or `rtd-log`).
    pub run: PathBuf,
    /// A design TOML whose `[goals]` table the run is checked against.
    #[arg(long)]
    pub goals: Option<PathBuf>,
    /// Print the metrics and the table as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Report<'a> {
    run: String,
    metrics: &'a Metrics,
    goals: Option<&'a [GoalRow]>,
    pass: bool,
}

/// Run the command; errors are printed to stderr.
pub fn run(args: EvaluateArgs) -> ExitCode {
    match evaluate(&args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => super::bad_input(e),
    }
}

fn evaluate(args: &EvaluateArgs) -> Result<bool, Box<dyn std::error::Error>> {
    let goals = args.goals.as_deref().map(Goals::read).transpose()?;
    let run = super::read_run(&args.run)?;
    let metrics = eval::evaluate(&run)?;
    let rows = goals.map(|g| eval::check(&metrics, &g));
    let pass = rows.iter().flatten().all(|r| r.pass);
    if args.json {
        let report = Report {
            run: run.path.clone(),
            metrics: &metrics,
            goals: rows.as_deref(),
            pass,
        };
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", format_metrics(&run.path, &metrics));
        if let Some(rows) = &rows {
            println!();
            print!("{}", eval::format_table(rows));
        }
    }
    Ok(pass)
}

/// The metrics as text.
pub fn format_metrics(path: &str, m: &Metrics) -> String {
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
    let mut s = format!("{path}: {:.3} s\n", m.duration_s);
    s += &format!(
        "{:<14} {:>9} {:>10} {:>10} {:>10} {:>10} {:>10} {:>14}\n",
        "joint",
        "step",
        "at [s]",
        "rise [s]",
        "overshoot%",
        "peak t [s]",
        "settle [s]",
        "rms err [rad]"
    );
    for j in &m.joints {
        let row = |step: String, at: Option<f64>, st: Option<&StepMetrics>| {
            format!(
                "{:<14} {:>9} {:>10} {:>10} {:>10} {:>10} {:>10} {:>14.4e}\n",
                j.joint,
                step,
                f(at),
                f(st.and_then(|s| s.rise_time)),
                f(st.map(|s| s.overshoot_pct)),
                f(st.and_then(|s| s.peak_time)),
                f(st.and_then(|s| s.settling_time)),
                j.rms_tip_error_rad
            )
        };
        if j.steps.is_empty() {
            s += &row("no step".into(), None, None);
        }
        for (i, st) in j.steps.iter().enumerate() {
            s += &row(
                format!("{}/{}", i + 1, j.steps.len()),
                Some(st.t_step),
                Some(st),
            );
        }
        if let (Some(w), true) = (&j.worst, j.steps.len() > 1) {
            s += &format!(
                "{:<14} {:>9} {:>10} {:>10} {:>10} {:>10} {:>10}\n",
                j.joint,
                "worst",
                "",
                f(w.rise_time),
                f(Some(w.overshoot_pct)),
                "",
                f(w.settling_time)
            );
        }
    }
    let e = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4e}"));
    for g in &m.strains {
        s += &format!(
            "strain {:<12} residual rms {:>11}  peak {:>11}  (after t = {} s)\n",
            g.name,
            e(g.rms),
            e(g.peak),
            f(g.from_s)
        );
    }
    for u in &m.inputs {
        s += &format!(
            "input  {:<12} effort {:>11.4e} V²s  peak |u| {:>8.4} V\n",
            u.name, u.effort_v2s, u.peak_abs_v
        );
    }
    s
}
