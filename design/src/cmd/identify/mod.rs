//! `design identify RUN.csv [RUN2.csv …] --rig RIG [--validate OTHER.csv] -o overrides.toml`:
//! the grey-box fit of the rig's physical parameters ([`crate::identify`]), its report, and the
//! overrides file a rig includes (`overrides = "…"`). Exit 0 with the file written, 1 when the
//! fit cannot be trusted (nothing written), 2 on bad input.

mod evaluate;
mod frf;

use super::{bad_input, read_run};
use crate::identify::{self, Experiment, IdentifyOptions, Param, params};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  \
design simulate configs/rig1dof-horizontal.toml --controller ctl.bin --plant-modes 3 --duration 25 \\\n      \
--reference 'seq:chirp:0.05,0.2,3,10@0.5;chirp:0.0003,3,40,8@10.5' -o excite.csv\n  \
design identify excite.csv --rig configs/rig1dof-horizontal.toml --modes 3 --validate other.csv \\\n      \
-o rig-calibrated.toml --plot validation.svg --frf sg1_1 --frf-plot frf.svg\n\n\
With --goals DESIGN --controller CTL --reference SPEC (the validation run's), the validation run\n\
is evaluated (design evaluate's table) beside its reference simulated on the catalogue and on\n\
the calibrated rig.\n\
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
    /// With --validate: the design file whose goals the validation run is evaluated against,
    /// beside its reference simulated under its controller on the catalogue and the calibrated
    /// rig (needs --controller and --reference).
    #[arg(long, value_name = "DESIGN", requires_all = ["validate", "controller", "reference"])]
    pub goals: Option<PathBuf>,
    /// The controller the validation run was made with (`design synth`'s artifact).
    #[arg(long, value_name = "CTL", requires = "goals")]
    pub controller: Option<PathBuf>,
    /// The validation run's reference spec (as given to `design simulate` or `rtd`).
    #[arg(long, value_name = "SPEC", requires = "goals")]
    pub reference: Option<String>,
    /// The payload the controller was fixed on during the validation run, kg (as given to
    /// `design simulate --controller-payload`; default: its estimator drove it).
    #[arg(long, value_name = "KG", requires = "goals")]
    pub controller_payload: Option<f64>,
    /// The overrides file to write (only for a trusted fit).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also print the measured frequency response (H1, from the first run) from u1 to this
    /// measurement (e.g. sg1_1) beside the catalogue's and the fitted model's.
    #[arg(long, value_name = "CHANNEL")]
    pub frf: Option<String>,
    /// Draw that comparison as a Bode plot (.svg or .png): the measured H1, the catalogue's and
    /// the fitted model's response, and the coherence under them.
    #[arg(long, value_name = "FILE")]
    pub frf_plot: Option<PathBuf>,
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

pub(crate) enum Failure {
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
        if let (Some(goals), Some(controller), Some(reference)) =
            (&args.goals, &args.controller, &args.reference)
        {
            let setup = evaluate::Setup {
                goals,
                controller,
                reference,
                controller_payload: args.controller_payload,
            };
            let (rows, t) = evaluate::side_by_side(&run, &rig, &fit.rig, &setup)?;
            text += &t;
            json["validation"]["evaluate"] = serde_json::json!({ "goals": goals, "rows": rows });
        }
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
        let (t, j) = frf::frf_views(&rig, &fit.rig, &runs[0], ch, args.frf_plot.as_deref())?;
        text += &t;
        json["frf"] = j;
    } else if args.frf_plot.is_some() {
        return Err(Failure::Bad("--frf-plot needs --frf CHANNEL".into()));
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
