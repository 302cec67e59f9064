//! `design evaluate run.csv [--rig rig.toml] [--goals design.toml] [--json]`: the metrics of a
//! run and, with goals, the pass/fail table. Exit 0 when every goal is met, 1 when one fails, 2
//! on bad input.

use crate::eval::{self, GoalRow, Goals, JointMetrics, Metrics, StepMetrics, TipSource};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  design evaluate run.csv --rig configs/rig1dof-horizontal.toml --goals configs/design-1dof.toml\n\n\
    A simulated run is judged on the plant's true tip (`true_<joint>`), a run of the rig on the\n\
    controller's estimate; the output says which. See docs/evaluation.md."
)]
pub struct EvaluateArgs {
    /// The run file (from `design simulate` or `rtd-log`).
    pub run: PathBuf,
    /// The rig the run was made on: its strain gauges' noise σ scales the residual strain
    /// (`residual_strain_sigma`).
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// A design TOML whose `[goals]` table the run is checked against.
    #[arg(long)]
    pub goals: Option<PathBuf>,
    /// Print the metrics and the table as JSON.
    #[arg(long)]
    pub json: bool,
}

/// A run judged: its metrics and, with goals, the table (the command's `--json` output).
#[derive(Debug, Serialize)]
pub struct Judged {
    pub run: String,
    pub metrics: Metrics,
    pub goals: Option<Vec<GoalRow>>,
    pub pass: bool,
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
    let j = judge(args)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        print!("{}", format_metrics(&j.run, &j.metrics));
        if let Some(rows) = &j.goals {
            println!();
            print!("{}", eval::format_table(rows));
        }
    }
    Ok(j.pass)
}

/// The metrics of the run and the goals' table: the command's work, for the CLI and the panel.
pub fn judge(args: &EvaluateArgs) -> Result<Judged, Box<dyn std::error::Error>> {
    let goals = args.goals.as_deref().map(Goals::read).transpose()?;
    let noise = match &args.rig {
        Some(path) => eval::gauge_noise(&model::load_rig(path)?),
        None => Vec::new(),
    };
    let run = super::read_run(&args.run)?;
    let metrics = eval::evaluate_with(&run, &noise)?;
    let rows = goals.map(|g| eval::check(&metrics, &g));
    let pass = rows.iter().flatten().all(|r| r.pass);
    Ok(Judged {
        run: run.path.clone(),
        metrics,
        goals: rows,
        pass,
    })
}

/// The metrics as text.
pub fn format_metrics(path: &str, m: &Metrics) -> String {
    let mut s = format!("{path}: {:.3} s\n", m.duration_s);
    for j in &m.joints {
        s += &format_joint(j);
    }
    let e = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4e}"));
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
    for g in &m.strains {
        s += &format!(
            "strain {:<12} residual rms {:>11}  peak {:>11}  (after 2 % settling, t = {} s)\n",
            g.name,
            e(g.rms),
            e(g.peak),
            f(g.from_s)
        );
        s += &format!(
            "strain {:<12} after arrival rms {:>11} = {} σ (σ = {}{})  (from t = {} s)\n",
            g.name,
            e(g.after_arrival_rms),
            f(g.residual_sigma),
            e(g.noise_sigma),
            if g.noise_sigma.is_none() {
                ": give --rig"
            } else {
                ""
            },
            f(g.after_arrival_from_s)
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

/// One joint: where its tip comes from, then its hold, or its moves and steps.
fn format_joint(j: &JointMetrics) -> String {
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
    let e = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3e}"));
    let mut s = format!(
        "joint {}: tip {} ({}), rms tip error over the run {:.4e} rad\n",
        j.joint,
        j.tip,
        match j.tip_source {
            TipSource::True => "the plant's true tip",
            TipSource::Estimate => "the controller's estimate: the run has no true tip",
        },
        j.rms_tip_error_rad
    );
    if let Some(h) = &j.hold {
        s += &format!(
            "  told to hold (judged on regulation): excursion {:.4e} rad from t = {:.4} s\n",
            h.excursion_rad, h.from_s
        );
        return s;
    }
    s += &format!(
        "  {:<6} {:>8} {:>8} {:>9} {:>10} {:>10} {:>10} {:>10} {:>10}\n",
        "move",
        "at [s]",
        "arr. [s]",
        "travel",
        "peak err",
        "rms err",
        "arr. err",
        "overshoot%",
        "1% [s]"
    );
    if j.moves.is_empty() {
        s += "  no move (the reference never rests)\n";
    }
    for (i, mv) in j.moves.iter().enumerate() {
        s += &format!(
            "  {:<6} {:>8.4} {:>8.4} {:>9.4} {:>10} {:>10} {:>10} {:>10.4} {:>10}\n",
            format!("{}/{}", i + 1, j.moves.len()),
            mv.t_move,
            mv.t_arrival,
            mv.target - mv.from,
            e(Some(mv.tracking.peak_tracking_error_rad)),
            e(Some(mv.tracking.rms_tracking_error_rad)),
            e(Some(mv.tracking.arrival_error_rad)),
            mv.tracking.overshoot_pct,
            f(mv.tracking.settle_1pct_after_arrival_s)
        );
    }
    s += &format!(
        "  steps against {}{}\n",
        j.step_reference,
        match (j.shaped, j.shaped_by_rad) {
            (true, Some(by)) => format!(
                " (the step that was asked for: the range/rate limits shaped the reference by up to {by:.4} rad)"
            ),
            _ => String::new(),
        }
    );
    s += &format!(
        "  {:<6} {:>8} {:>10} {:>10} {:>10} {:>10}\n",
        "step", "at [s]", "rise [s]", "overshoot%", "peak t [s]", "settle [s]"
    );
    let row = |step: String, at: Option<f64>, st: Option<&StepMetrics>| {
        format!(
            "  {:<6} {:>8} {:>10} {:>10} {:>10} {:>10}\n",
            step,
            f(at),
            f(st.and_then(|s| s.rise_time)),
            f(st.map(|s| s.overshoot_pct)),
            f(st.and_then(|s| s.peak_time)),
            f(st.and_then(|s| s.settling_time)),
        )
    };
    if j.steps.is_empty() {
        s += &row("none".into(), None, None);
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
            "  {:<6} {:>8} {:>10} {:>10} {:>10} {:>10}\n",
            "worst",
            "",
            f(w.rise_time),
            f(Some(w.overshoot_pct)),
            "",
            f(w.settling_time)
        );
    }
    s
}
