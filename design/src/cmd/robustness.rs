//! `design robustness <rig.toml> --controller ctl.bin --trials N [--seed S] [--json]`: Monte Carlo
//! over payload, plant parameters and initial conditions (see [`crate::robust`]).

use crate::eval::format_stats;
use crate::robust::{Perturbation, RobustSpec, robustness};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(after_help = "Example:\n  \
    design robustness configs/rig1dof-horizontal.toml --controller ctl.bin --trials 64 --seed 7\n\n\
    Each trial: payload uniform over the controller's payload axis, beam EI and mass and motor gains\n\
    ±10 % (see --beam, --motor), friction on/off, initial modal deflection and rate, estimator\n\
    started at the operating point. Same seed, same result, whatever the number of threads.\n\
    With an online payload estimator in the controller, the same trials also run with the payload\n\
    fixed at the nominal value, and the estimator's effect and its final error are reported.")]
pub struct RobustnessArgs {
    /// The rig description (the nominal plant).
    pub rig: PathBuf,
    /// The controller artifact from `design synth`.
    #[arg(long)]
    pub controller: PathBuf,
    /// Number of trials.
    #[arg(long, default_value_t = 32)]
    pub trials: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, default_value = "step:0.5@0.5")]
    pub reference: String,
    /// Simulated time per trial, s.
    #[arg(long, default_value_t = 4.0)]
    pub duration: f64,
    /// Relative half-width of the beam EI and mass draws.
    #[arg(long, default_value_t = 0.1)]
    pub beam: f64,
    /// Relative half-width of the motor gain draws.
    #[arg(long, default_value_t = 0.1)]
    pub motor: f64,
    /// Print JSON (statistics and every trial's draw).
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: RobustnessArgs) -> ExitCode {
    match robust_cmd(&args) {
        Ok(text) => super::print(&text),
        Err(e) => super::bad_input(e),
    }
}

fn robust_cmd(args: &RobustnessArgs) -> Result<String, Box<dyn std::error::Error>> {
    for (name, v) in [("--beam", args.beam), ("--motor", args.motor)] {
        if !(v.is_finite() && (0.0..0.9).contains(&v)) {
            return Err(format!("{name} {v}: expected a relative half-width in [0, 0.9)").into());
        }
    }
    let rig = model::load_rig(&args.rig)?;
    let art = ctl::load(&args.controller)?;
    let spec = RobustSpec {
        trials: args.trials,
        seed: args.seed,
        reference: args.reference.clone(),
        duration: args.duration,
        perturbation: Perturbation {
            beam: args.beam,
            motor: args.motor,
            ..Perturbation::default()
        },
    };
    let study = robustness(&rig, &art, &spec)?;
    let faulted = study.trials.iter().filter(|t| t.faults != 0).count();
    // The estimator's effect: the same draws with the schedule held at the nominal payload.
    let fixed = match art.payload_estimator {
        Some(_) => {
            let mut f = spec.clone();
            f.perturbation.fixed_payload = true;
            Some(robustness(&rig, &art, &f)?)
        }
        None => None,
    };
    let est_err: Vec<Option<f64>> = study
        .trials
        .iter()
        .map(|t| Some(100.0 * (t.payload_est - t.payload).abs() / t.payload.max(1e-3)))
        .collect();
    let est_stats = crate::eval::stats_of("payload_error_pct", &est_err);
    if args.json {
        let trials: Vec<_> = study
            .trials
            .iter()
            .map(|t| {
                json!({ "index": t.index, "payload": t.payload, "payload_est": t.payload_est, "ei_scale": t.ei_scale, "mass_scale": t.mass_scale,
                        "kt_scale": t.kt_scale, "amp_scale": t.amp_scale, "friction": t.friction,
                        "initial_offset": t.initial_offset, "faults": t.faults })
            })
            .collect();
        let v = json!({ "rig": rig.name, "trials": args.trials, "seed": args.seed, "reference": args.reference,
                        "duration": args.duration, "faulted": faulted, "stats": study.stats, "draws": trials,
                        "payload_error_pct": est_stats,
                        "stats_fixed_payload": fixed.as_ref().map(|f| &f.stats) });
        return Ok(serde_json::to_string_pretty(&v)?);
    }
    let mut out = format!(
        "{}: {} trials, seed {}, reference {}, {} s; {} trial(s) faulted\n{}",
        rig.name,
        args.trials,
        args.seed,
        args.reference,
        args.duration,
        faulted,
        format_stats(&study.stats)
    );
    if let Some(f) = &fixed {
        out.push_str(&format!(
            "\nonline payload estimation: final |estimate − truth| / truth (%)\n{}\n\
             the same trials with the payload fixed at the nominal {} kg:\n{}",
            format_stats(std::slice::from_ref(&est_stats)),
            rig.payload,
            format_stats(&f.stats)
        ));
    }
    Ok(out)
}
