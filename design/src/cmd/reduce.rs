//! `design reduce RIG --order N [--method modal|balanced] [--json]`: a reduced-order model of the
//! plant at an operating point, with balanced truncation's error bound and the measured error.

use super::{bad_input, print};
use crate::analysis::reduce::{Method, Reduced, error_grid, hinf_error, reduce};
use crate::analysis::{AnalysisError, Plant, PlantArgs};
use clap::Args;
use serde_json::json;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  design reduce configs/rig1dof-horizontal.toml --elements 10 --order 6 --method balanced\n  \
design reduce configs/rig2dof-horizontal.toml --theta2 0.5 --order 8 --method modal --json\n\n\
The model reduced is (A, B, [C_m; C_c]): every measurement and controlled output, in their units. \
The marginally stable or unstable part (Re λ > −1e-9·ρ(A): the hub integrator of a horizontal rig) \
is kept exactly; the stable part is truncated — modal: its slowest poles, exactly; balanced: its \
largest Hankel singular values, with the H∞ error bound 2·Σ discarded σ. The measured error is \
max σ_max(G_s(jω) − G_rs(jω)) over ω = 0 and 2000 frequencies (resonances included).\n\
JSON keys: plant, method, order, full_order, kept_exactly, hsv, bound, hinf_error, poles [{re, im}], a, b, c."
)]
pub struct ReduceArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    /// States of the reduced model.
    #[arg(long, value_name = "N")]
    pub order: usize,
    /// Truncation method.
    #[arg(long, value_enum, default_value = "balanced")]
    pub method: Method,
    /// Print JSON (with the reduced matrices).
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: ReduceArgs) -> ExitCode {
    match report(&args) {
        Ok(s) => print(&s),
        Err(e) => bad_input(e),
    }
}

/// The reduction and its measured error.
pub fn compute(args: &ReduceArgs) -> Result<(Plant, Reduced, f64), AnalysisError> {
    let plant = Plant::load(&args.plant)?;
    let red = reduce(&plant.ss(), args.order, args.method)?;
    let err = hinf_error(&red.stable, &red.stable_reduced, &error_grid(&red.stable));
    Ok((plant, red, err))
}

/// The command's output text.
pub fn report(args: &ReduceArgs) -> Result<String, AnalysisError> {
    let (plant, red, err) = compute(args)?;
    let poles = crate::analysis::poles(&red.ss.a)?;
    if args.json {
        let v = json!({
            "plant": plant.describe(),
            "method": red.method,
            "order": args.order,
            "full_order": plant.lin.a.nrows(),
            "kept_exactly": red.n_unstable,
            "hsv": red.hsv,
            "bound": red.bound,
            "hinf_error": err,
            "poles": poles.iter().map(|p| json!({"re": p.re, "im": p.im})).collect::<Vec<_>>(),
            "outputs": plant.output_names(),
            "a": super::rows(&red.ss.a),
            "b": super::rows(&red.ss.b),
            "c": super::rows(&red.ss.c),
        });
        return Ok(serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    let mut s = format!("{}\n", plant.describe());
    s += &format!(
        "{} truncation to {} of {} states ({} kept exactly: marginally stable or unstable)\n",
        red.method,
        args.order,
        plant.lin.a.nrows(),
        red.n_unstable
    );
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.3e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    s += &format!(
        "Hankel singular values of the stable part: {}\n",
        fmt(&red.hsv)
    );
    if let Some(b) = red.bound {
        s += &format!("H∞ error bound 2·Σ discarded σ: {b:.4e}\n");
    }
    s += &format!("H∞ error measured (stable part, frequency grid): {err:.4e}\n");
    s += "poles of the reduced model:\n";
    for p in &poles {
        s += &format!("  {:>14.6} {:>+14.6}i  |λ| = {:.4}\n", p.re, p.im, p.norm());
    }
    Ok(s.trim_end().to_string())
}
