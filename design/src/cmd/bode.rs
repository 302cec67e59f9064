//! `design bode RIG --input u1 --output tip1 [--theta1 …] [-o bode.svg] [--json]`: the open-loop
//! plant's frequency response for one input/output pair at an operating point.

use super::{bad_input, print};
use crate::analysis::{AnalysisError, Plant, PlantArgs, response};
use crate::plot::{BodeData, bode_from_response, draw_plant_bode};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  design bode configs/rig1dof-horizontal.toml --input u1 --output tip1 -o bode.svg\n  \
design bode configs/rig2dof-vertical.toml --theta1 0.3 --theta2 -0.5 --input u2 --output sg2_1 --json\n\n\
G(jω) = C (jωI − A)⁻¹ B of the continuous linearisation (no sampling, no controller). Outputs: any \
measurement or controlled output (pot1, tacho1, sg1_1, tip1, dtip1 …). The text lists the response at \
about 30 frequencies and the resonance peaks (local maxima of |G|) and anti-resonances (minima).\n\
JSON keys: plant, input, output, unit, omega, mag, mag_db, phase_deg, peaks_rad_s, notches_rad_s."
)]
pub struct BodeArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    /// The input.
    #[arg(long, value_name = "NAME")]
    pub input: String,
    /// The output.
    #[arg(long, value_name = "NAME")]
    pub output: String,
    /// Lowest frequency, rad/s (default: a tenth of the slowest non-zero pole).
    #[arg(long, value_name = "RAD_S")]
    pub wmin: Option<f64>,
    /// Highest frequency, rad/s (default: ten times the fastest pole, at most 1e5).
    #[arg(long, value_name = "RAD_S")]
    pub wmax: Option<f64>,
    /// Log-spaced frequencies (the resonances are added).
    #[arg(long, value_name = "N", default_value_t = 400)]
    pub points: usize,
    /// Write the Bode plot (SVG or PNG by extension).
    #[arg(short, long, value_name = "FILE")]
    pub output_file: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: BodeArgs) -> ExitCode {
    match report(&args) {
        Ok(s) => print(&s),
        Err(e) => bad_input(e),
    }
}

/// The response of the chosen channel, with the plant it came from.
pub fn compute(args: &BodeArgs) -> Result<(Plant, BodeData), AnalysisError> {
    let plant = Plant::load(&args.plant)?;
    let (i, o) = (plant.input(&args.input)?, plant.output(&args.output)?);
    for (what, v) in [("--wmin", args.wmin), ("--wmax", args.wmax)] {
        if let Some(v) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(AnalysisError::Value {
                what,
                value: v.to_string(),
                expected: "a frequency > 0 rad/s".into(),
            });
        }
    }
    if let (Some(lo), Some(hi)) = (args.wmin, args.wmax)
        && lo >= hi
    {
        return Err(AnalysisError::Value {
            what: "--wmax",
            value: hi.to_string(),
            expected: format!("above --wmin = {lo}"),
        });
    }
    if !(2..=100_000).contains(&args.points) {
        return Err(AnalysisError::Value {
            what: "--points",
            value: args.points.to_string(),
            expected: "2 to 100000 frequencies".into(),
        });
    }
    let ss = plant.ss();
    let omega = response::grid(&ss, args.wmin, args.wmax, args.points);
    let resp = response::siso(&ss, i, o, &omega);
    Ok((plant, bode_from_response(&omega, &resp)))
}

/// Local extrema of |G| (interior points only): (maxima, minima), rad/s.
pub fn extrema(d: &BodeData) -> (Vec<f64>, Vec<f64>) {
    let (mut peaks, mut notches) = (Vec::new(), Vec::new());
    for k in 1..d.mag.len().saturating_sub(1) {
        let (a, b, c) = (d.mag[k - 1], d.mag[k], d.mag[k + 1]);
        if b > a && b > c {
            peaks.push(d.omega[k]);
        } else if b < a && b < c {
            notches.push(d.omega[k]);
        }
    }
    (peaks, notches)
}

/// The command's output text.
pub fn report(args: &BodeArgs) -> Result<String, AnalysisError> {
    let (plant, d) = compute(args)?;
    let unit = plant.output_unit(&args.output);
    let (peaks, notches) = extrema(&d);
    let title = format!("{} → {}: {}", args.input, args.output, plant.describe());
    if let Some(path) = &args.output_file {
        draw_plant_bode(&title, &d, path)?;
    }
    if args.json {
        let v = json!({
            "plant": plant.describe(),
            "input": args.input,
            "output": args.output,
            "unit": format!("{unit}/V"),
            "omega": d.omega,
            "mag": d.mag,
            "mag_db": d.mag_db,
            "phase_deg": d.phase_deg,
            "peaks_rad_s": peaks,
            "notches_rad_s": notches,
        });
        return Ok(serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    let mut s = format!(
        "{title}\n  {:>12} {:>14} {:>10} {:>10}\n",
        "ω [rad/s]",
        format!("|G| [{unit}/V]"),
        "dB",
        "phase °"
    );
    let step = (d.omega.len() / 30).max(1);
    for k in (0..d.omega.len()).step_by(step) {
        s += &format!(
            "  {:>12.4} {:>14.4e} {:>10.2} {:>10.1}\n",
            d.omega[k], d.mag[k], d.mag_db[k], d.phase_deg[k]
        );
    }
    let list = |v: &[f64]| {
        v.iter()
            .map(|w| format!("{w:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    s += &format!("resonances (|G| peaks) at {} rad/s\n", list(&peaks));
    s += &format!("anti-resonances (|G| minima) at {} rad/s", list(&notches));
    if let Some(p) = &args.output_file {
        s += &format!("\nwrote {}", p.display());
    }
    Ok(s)
}
