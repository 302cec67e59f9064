//! `design identify RUN.csv [RUN2.csv …] --rig RIG [--validate OTHER.csv] -o overrides.toml`:
//! the grey-box fit of the rig's physical parameters ([`crate::identify`]), its report, and the
//! overrides file a rig includes (`overrides = "…"`). Exit 0 with the file written, 1 when the
//! fit cannot be trusted (nothing written), 2 on bad input.

use super::{bad_input, read_run};
use crate::identify::{self, Experiment, IdentifyOptions, Param, params};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  \
design simulate configs/rig1dof-horizontal.toml --controller ctl.bin --plant-modes 3 --duration 25 \\\n      \
--reference 'seq:chirp:0.1,0.2,2,12@0.5;chirp:0.003,2,25,10@12.5' -o excite.csv\n  \
design identify excite.csv --rig configs/rig1dof-horizontal.toml --modes 3 --validate other.csv \\\n      \
-o rig-calibrated.toml --plot validation.svg\n\n\
Then add `overrides = \"rig-calibrated.toml\"` to the rig file (beside `params`): design modes, synth\n\
and simulate use the calibrated values; the database is never edited.\n\
Parameters (--fit, comma-separated; default: all but the viscous friction, which the tacho loop's\n\
electrical damping swamps): joints[J].motor.{tacho_gain,amplifier_gain,viscous,coulomb},\n\
joints[J].hub.inertia, links[L].beam.youngs_modulus, links[L].beam.damping[I],\n\
links[L].strain_gauges[G].{scale,offset}, payload.mass.")]
pub struct IdentifyArgs {
    /// Run files (from `design simulate` or `rtd-log`), fitted together.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// The rig the runs were made on: the starting (catalogue) values, sensors and limits.
    #[arg(long)]
    pub rig: PathBuf,
    /// Modes per link of the fitted model (default: the rig's fidelity).
    #[arg(long)]
    pub modes: Option<usize>,
    /// Modes whose damping is fitted, per link.
    #[arg(long, default_value_t = 2)]
    pub damped_modes: usize,
    /// The parameters to fit (names as listed below), comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub fit: Option<Vec<String>>,
    /// A run not used in the fit: the model is checked against it (catalogue and fitted).
    #[arg(long)]
    pub validate: Option<PathBuf>,
    /// Overlay of the validation run and the fitted model's prediction (.svg or .png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// The overrides file to write (only for a trusted fit).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also print the measured frequency response (H1, from the first run) from u1 to this
    /// measurement (e.g. sg1_1) beside the catalogue's and the fitted model's.
    #[arg(long, value_name = "CHANNEL")]
    pub frf: Option<String>,
    /// Most Levenberg–Marquardt iterations.
    #[arg(long, default_value_t = 25)]
    pub max_iter: usize,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: IdentifyArgs) -> ExitCode {
    match execute(&args) {
        Ok((text, trusted)) => {
            println!("{text}");
            if trusted {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Err(Failure::Untrusted(msg)) => {
            eprintln!("error: {msg}\nno overrides written");
            ExitCode::from(1)
        }
        Err(Failure::Bad(e)) => bad_input(e),
    }
}

enum Failure {
    Untrusted(String),
    Bad(String),
}

impl<E: std::fmt::Display> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Bad(e.to_string())
    }
}

fn execute(args: &IdentifyArgs) -> Result<(String, bool), Failure> {
    let mut rig = model::load_rig(&args.rig)?;
    if let Some(n) = args.modes {
        if !(1..=5).contains(&n) {
            return Err(Failure::Bad(format!(
                "--modes {n}: expected 1 to 5 modes per link"
            )));
        }
        rig = rig.with_modes(n);
    }
    let chosen: Vec<Param> = match &args.fit {
        None => params::default_set(&rig, args.damped_modes)
            .into_iter()
            .filter(|p| !matches!(p, Param::Viscous(_)))
            .collect(),
        Some(names) => names
            .iter()
            .map(|n| {
                params::parse(n, &rig, args.damped_modes).ok_or_else(|| {
                    Failure::Bad(format!(
                        "--fit: unknown parameter {n:?} for this rig (see --help for the names)"
                    ))
                })
            })
            .collect::<Result<_, _>>()?,
    };
    let runs: Vec<Experiment> = args
        .runs
        .iter()
        .map(|p| Ok::<_, Failure>(Experiment::from_run(&read_run(p)?, &rig)?))
        .collect::<Result<_, _>>()?;
    let mut opts = IdentifyOptions::new(chosen);
    opts.max_iter = args.max_iter;
    let fit = match identify::identify(&rig, &runs, &opts) {
        Ok(f) => f,
        Err(identify::IdentifyError::Untrusted(m)) => return Err(Failure::Untrusted(m)),
        Err(e) => return Err(e.into()),
    };
    let mut text = fit.report();
    let mut json = fit.json();
    if let Some(v) = &args.validate {
        let run = read_run(v)?;
        let exp = Experiment::from_run(&run, &rig)?;
        let before = identify::channel_fits(&rig, std::slice::from_ref(&exp))?;
        let after = identify::channel_fits(&fit.rig, std::slice::from_ref(&exp))?;
        text += &format!("\nvalidation on {} (not used in the fit):\n", v.display());
        text += &format!("{:<10} {:>16} {:>16}\n", "channel", "catalogue", "fitted");
        for (b, a) in before.iter().zip(&after) {
            text += &format!(
                "{:<10} {:>7.2} σ {:>5.1} % {:>7.2} σ {:>5.1} %\n",
                a.channel, b.rms_sigma, b.fit_pct, a.rms_sigma, a.fit_pct
            );
        }
        json["validation"] = serde_json::json!({ "run": v, "catalogue": before, "fitted": after });
        if let Some(plot) = &args.plot {
            let predicted = identify::report::predicted_run(&run, &fit.rig, &exp)?;
            let labels = vec!["measured".to_string(), "fitted model".to_string()];
            let select = crate::plot::parse_signals("")?;
            let panels = crate::plot::time_panels(&[&run, &predicted], &labels, &select)?;
            crate::plot::draw_time(&panels, plot)?;
            text += &format!("overlay: {}\n", plot.display());
        }
    } else if args.plot.is_some() {
        return Err(Failure::Bad("--plot needs --validate RUN".into()));
    }
    if let Some(ch) = &args.frf {
        let (t, j) = frf_table(&rig, &fit.rig, &runs[0], ch)?;
        text += &t;
        json["frf"] = j;
    }
    let trusted = fit.untrusted.is_empty();
    if trusted {
        let header = format!(
            "Calibrated by `design identify` from {} (s² = {:.3}).\n\
             Include it from the rig file: overrides = \"{}\"",
            args.runs
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            fit.s2,
            args.output
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        );
        let values: Vec<f64> = fit.estimates.iter().map(|e| e.value).collect();
        let body = params::overrides_toml(&rig, &fit.params, &values, &header);
        std::fs::write(&args.output, body)
            .map_err(|e| Failure::Bad(format!("{}: cannot write: {e}", args.output.display())))?;
        text += &format!("\nwrote {}\n", args.output.display());
    } else {
        text += "\nno overrides written\n";
    }
    if args.json {
        json["output"] = serde_json::json!(trusted.then(|| args.output.clone()));
        return Ok((json.to_string(), trusted));
    }
    Ok((text, trusted))
}

/// Segment of the H1 estimate: 4.096 s at 1 kHz (0.24 Hz between bins).
const FRF_SEGMENT: usize = 4096;

/// The H1 estimate from u1 to `channel` on the run against the two models, at the bins of
/// coherence ≥ 0.9 between 0.5 and 40 Hz (every fourth, for a readable table).
fn frf_table(
    catalogue: &model::Rig,
    fitted: &model::Rig,
    e: &Experiment,
    channel: &str,
) -> Result<(String, serde_json::Value), Failure> {
    let names = model::sensors::measurement_signals(catalogue);
    let c = names
        .iter()
        .position(|s| s.name == channel)
        .ok_or_else(|| Failure::Bad(format!("--frf: no measurement {channel:?} on this rig")))?;
    let u: Vec<f64> = e.u.iter().map(|u| u[0]).collect();
    let pts = identify::frf::h1(&u, &e.y[c], e.ts, FRF_SEGMENT, 0.5, 40.0);
    let pts: Vec<_> = pts
        .into_iter()
        .filter(|p| p.coherence >= 0.9)
        .step_by(4)
        .collect();
    let omega: Vec<f64> = pts.iter().map(|p| p.omega).collect();
    let g_cat = identify::frf::model_response(catalogue, 0, c, &omega)?;
    let g_fit = identify::frf::model_response(fitted, 0, c, &omega)?;
    let db = |z: nalgebra::Complex<f64>| 20.0 * z.norm().log10();
    let mut s = format!(
        "\nmeasured frequency response u1 → {channel} (H1, coherence ≥ 0.9) against the models, dB:\n\
         {:>9} {:>10} {:>10} {:>10} {:>6}\n",
        "Hz", "measured", "catalogue", "fitted", "γ²"
    );
    for ((p, a), b) in pts.iter().zip(&g_cat).zip(&g_fit) {
        s += &format!(
            "{:>9.3} {:>10.2} {:>10.2} {:>10.2} {:>6.3}\n",
            p.omega / std::f64::consts::TAU,
            db(p.value()),
            db(*a),
            db(*b),
            p.coherence
        );
    }
    let j = serde_json::json!({
        "channel": channel,
        "hz": omega.iter().map(|w| w / std::f64::consts::TAU).collect::<Vec<_>>(),
        "measured_db": pts.iter().map(|p| db(p.value())).collect::<Vec<_>>(),
        "catalogue_db": g_cat.iter().map(|z| db(*z)).collect::<Vec<_>>(),
        "fitted_db": g_fit.iter().map(|z| db(*z)).collect::<Vec<_>>(),
        "coherence": pts.iter().map(|p| p.coherence).collect::<Vec<_>>(),
    });
    Ok((s, j))
}
