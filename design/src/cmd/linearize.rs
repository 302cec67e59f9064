//! `design linearize <rig.toml> [--theta1 RAD] [--theta2 RAD] [--payload KG] [--json]`: the operating point
//! (equilibrium x0, holding input u0) and the continuous model A, B, C_m, C_c there.

use super::{bad_input, format_matrix, print, rows, vector};
use crate::analysis::OperatingPointArgs;
use clap::Args;
use model::{ModelError, linearize};
use serde_json::json;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  design linearize configs/rig2dof-vertical.toml --theta1 0.3 --theta2 -0.5 --payload 0.1 --json\n\n\
JSON keys: continuous, states, inputs, measurements, controlled (name and unit), a, b, c_m, c_c (row-major), \
x0, u0, y0, operating_point, static_load (vertical rigs: holding currents and gauges at rest, see `design modes \
--help`; null otherwise). Angles in rad from the horizontal (+x); θ_b2 relative to link 1's tip."
)]
pub struct LinearizeArgs {
    #[command(flatten)]
    pub at: OperatingPointArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: LinearizeArgs) -> ExitCode {
    match report(&args) {
        Ok(s) => print(&s),
        Err(e) => bad_input(e),
    }
}

/// The command's output text.
pub fn report(args: &LinearizeArgs) -> Result<String, ModelError> {
    let rig = model::load_rig(&args.at.rig)?;
    let op = args.at.operating_point(&rig)?;
    let lin = linearize(&rig, &op)?;
    let load = (rig.mounting == model::config::Mounting::Vertical)
        .then(|| model::holding::static_load(&rig, &lin));
    let sig = |v: &[model::Signal]| {
        v.iter()
            .map(|s| json!({ "name": s.name, "unit": s.unit }))
            .collect::<Vec<_>>()
    };
    if args.json {
        // The schema `design synth --model` reads (design/src/synth/source.rs).
        let v = json!({
            "continuous": true,
            "rig": rig.name,
            "digest": rig.digest,
            "operating_point": { "theta": op.theta, "payload": op.payload },
            "states": lin.states,
            "inputs": sig(&lin.inputs),
            "measurements": sig(&lin.measurements),
            "controlled": sig(&lin.controlled),
            "a": rows(&lin.a),
            "b": rows(&lin.b),
            "c_m": rows(&lin.c_m),
            "c_c": rows(&lin.c_c),
            "x0": vector(&lin.x0),
            "u0": vector(&lin.u0),
            "y0": vector(&lin.y0),
            "static_load": super::modes::static_load_json(&load),
        });
        return Ok(serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    let names = |v: &[model::Signal]| {
        v.iter()
            .map(|s| format!("{} [{}]", s.name, s.unit))
            .collect::<Vec<_>>()
    };
    let mut s = format!(
        "{} at θ = {:?} rad, payload {} kg\n",
        rig.name, op.theta, op.payload
    );
    s += &format!("x0 = {:?}\nu0 = {:?} V\n", vector(&lin.x0), vector(&lin.u0));
    if let Some(load) = &load {
        s += &load.to_string();
    }
    s += "\n";
    let inputs = names(&lin.inputs);
    s += &format_matrix("A", &lin.a, &lin.states, &lin.states);
    s += &format_matrix("B", &lin.b, &lin.states, &inputs);
    s += &format_matrix("C_m", &lin.c_m, &names(&lin.measurements), &lin.states);
    s += &format_matrix("C_c", &lin.c_c, &names(&lin.controlled), &lin.states);
    Ok(s)
}
