//! `design zeros RIG [--outputs tips|measured] [--input u1 --output tip1] [--json]`: the
//! transmission zeros of the continuous plant at an operating point, MIMO and per channel,
//! flagged minimum / non-minimum phase.

use super::{bad_input, print};
use crate::analysis::zeros::{Zero, classified};
use crate::analysis::{AnalysisError, OutputSet, Plant, PlantArgs, beam_zero};
use clap::Args;
use serde_json::json;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  design zeros configs/rig1dof-horizontal.toml --input u1 --output tip1\n  \
design zeros configs/rig1dof-horizontal.toml --elements 40 --input u1 --output tip1 --json\n  \
design zeros configs/rig2dof-horizontal.toml --theta2 0.5 --outputs measured\n\n\
The MIMO zeros are those of inputs × --outputs (tips: the tip angles, a square plant; measured: pots, \
tachos, strain gauges — a tall plant, which generically has none). --input/--output add one channel's \
zeros (output: any measurement or controlled output, e.g. pot1, tacho1, sg1_2, tip1, dtip1). \
NMP: Re z > 0. residual: σ_min/σ_max of [A−zI B; C D] at the zero. For a 1DOF rig the tip channel \
also prints the closed-form zeros of the undamped Euler–Bernoulli link (docs/analysis.md).\n\
JSON keys: plant, outputs, mimo [{re, im, nmp, residual}], channel {input, output, zeros, \
relative_degree}, closed_form_rad_s."
)]
pub struct ZerosArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    /// The outputs of the MIMO plant.
    #[arg(long, value_enum, default_value = "tips")]
    pub outputs: OutputSet,
    /// One channel's input (with --output).
    #[arg(long, value_name = "NAME", requires = "output")]
    pub input: Option<String>,
    /// One channel's output (with --input).
    #[arg(long, value_name = "NAME", requires = "input")]
    pub output: Option<String>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: ZerosArgs) -> ExitCode {
    match report(&args) {
        Ok(s) => print(&s),
        Err(e) => bad_input(e),
    }
}

/// The command's output text.
pub fn report(args: &ZerosArgs) -> Result<String, AnalysisError> {
    let plant = Plant::load(&args.plant)?;
    let (ss, names) = plant.ss_of(args.outputs);
    let mimo = classified(&ss)?;
    let channel = match (&args.input, &args.output) {
        (Some(i), Some(o)) => {
            let (iu, io) = (plant.input(i)?, plant.output(o)?);
            let z = classified(&plant.ss().channel(iu, io))?;
            Some((i.clone(), o.clone(), z))
        }
        _ => None,
    };
    let n = ss.states();
    // The closed form holds for the tip angle of a single link driven at its hub.
    let closed = match &channel {
        Some((_, o, _)) if plant.rig.n_joints() == 1 && o == "tip1" => {
            let b = &plant.rig.links[0].beam;
            beam_zero::tip_zeros(b.length, b.ei(), b.rho_a(), 3)
        }
        _ => Vec::new(),
    };
    if args.json {
        let ch = channel.as_ref().map(|(i, o, z)| {
            json!({ "input": i, "output": o, "zeros": z, "relative_degree": n - z.len() })
        });
        let v = json!({
            "plant": plant.describe(),
            "outputs": names,
            "mimo": mimo,
            "channel": ch,
            "closed_form_rad_s": closed,
        });
        return Ok(serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    let mut s = format!("{}\n", plant.describe());
    s += &format!(
        "MIMO zeros, {} × {} ({} finite):\n",
        plant.input_names().join(", "),
        names.join(", "),
        mimo.len()
    );
    s += &table(&mimo);
    if let Some((i, o, z)) = &channel {
        s += &format!(
            "\n{i} → {o}: {} finite zero(s), relative degree {}:\n",
            z.len(),
            n - z.len()
        );
        s += &table(z);
    }
    if !closed.is_empty() {
        s += &format!(
            "\nclosed form (undamped Euler–Bernoulli link, tip angle): s = {} rad/s\n",
            closed
                .iter()
                .map(|z| format!("±{z:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(s.trim_end().to_string())
}

fn table(z: &[Zero]) -> String {
    if z.is_empty() {
        return "  (none)\n".into();
    }
    let mut s = format!(
        "  {:>14} {:>14} {:>12} {:>6} {:>9}\n",
        "Re [1/s]", "Im [rad/s]", "|z| [rad/s]", "", "residual"
    );
    for v in z {
        s += &format!(
            "  {:>14.6} {:>14.6} {:>12.4} {:>6} {:>9.1e}\n",
            v.re,
            v.im,
            v.re.hypot(v.im),
            if v.nmp { "NMP" } else { "min" },
            v.residual
        );
    }
    s
}
