//! `design synth <rig.toml> --design <design.toml> -o ctl.bin [--json]` and
//! `design synth --model ss.json --design <design.toml> -o ctl.bin`: LQG synthesis over the
//! schedule, the stability certificate, and the artifact.

use super::{bad_input, print};
use crate::synth::{Design, Reduction, SynthError, Synthesis, synth_model, synth_rig_reduced};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  design synth configs/rig2dof-horizontal.toml --design configs/design-2dof.toml -o ctl.bin\n  \
design synth --model ss.json --design my-design.toml -o ctl.bin --json\n  \
design synth configs/rig1dof-horizontal.toml --design configs/design-1dof.toml --reduce modal:6 -o ctl.bin\n\n\
--reduce METHOD:N designs on a reduced model of N states (balanced or modal truncation at the nominal \
point, one basis for the whole schedule; `design reduce` shows its error); the reduced controller's \
closed loop with the full plant is checked at every grid point and an unstable one refused. On the shipped \
2-mode 1DOF rig (6 states) every N < 6 is refused (spillover); with 4 modes per link modal:6 passes \
(docs/analysis.md).\n\
ss.json: {\"continuous\": true|false, \"ts\": 0.001, \"a\": [[..]], \"b\": [[..]], \"c_m\": [[..]], \"c_p\": [[..]], \
\"c_v\": [[..]], \"states\": [..], \"measurements\": [..]} (row-major; one grid point).\n\
Exit status: 0 written, 1 synthesis failed (not stabilisable, certificate), 2 bad input.\n\
JSON keys: output, rig, axes, grid_size, checked, worst_rho, worst_at, worst_is_midpoint, slowest_pole \
{re, im, abs, tau_s}, max_residual, time_s, notes."
)]
pub struct SynthArgs {
    /// The rig description (omit with --model).
    #[arg(required_unless_present = "model", conflicts_with = "model")]
    pub rig: Option<PathBuf>,
    /// A user's state-space model (JSON) instead of a rig.
    #[arg(long, value_name = "SS_JSON")]
    pub model: Option<PathBuf>,
    /// The design file: period, weights, noise, schedule, limits, goals.
    #[arg(long, value_name = "DESIGN_TOML")]
    pub design: PathBuf,
    /// Where to write the controller artifact.
    #[arg(short, long, value_name = "CTL_BIN")]
    pub output: PathBuf,
    /// Design on a reduced model: balanced:N or modal:N (rig designs only).
    #[arg(long, value_name = "METHOD:N", conflicts_with = "model")]
    pub reduce: Option<Reduction>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: SynthArgs) -> ExitCode {
    let s = match synthesise(&args) {
        Ok(s) => s,
        Err(
            e @ (SynthError::Numerics { .. }
            | SynthError::Certificate { .. }
            | SynthError::FullPlant { .. }),
        ) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
        Err(e) => return bad_input(e),
    };
    if let Err(e) = ctl::save(&args.output, &s.artifact) {
        return bad_input(e);
    }
    for n in &s.notes {
        eprintln!("note: {n}");
    }
    print(&if args.json {
        summary_json(&s, &args)
    } else {
        summary_text(&s, &args)
    })
}

/// Load the design file and synthesise on the rig or the model (the artifact not yet written).
pub fn synthesise(args: &SynthArgs) -> Result<Synthesis, SynthError> {
    Design::load(&args.design).and_then(|design| match (&args.rig, &args.model) {
        (Some(rig), _) => synth_rig_reduced(rig, &design, args.reduce),
        (None, Some(model)) => synth_model(model, &design),
        (None, None) => Err(SynthError::Parse {
            path: "command line".into(),
            message: "give a rig or --model".into(),
        }),
    })
}

fn tau(s: &Synthesis) -> f64 {
    -s.artifact.ts / s.slowest_pole.norm().ln()
}

fn grid_text(s: &Synthesis) -> String {
    let a = &s.artifact.axes;
    if a.is_empty() {
        return "1 point (no schedule axes)".into();
    }
    let dims: Vec<String> = a.iter().map(|x| x.grid.len().to_string()).collect();
    let names: Vec<&str> = a.iter().map(|x| x.var.name()).collect();
    format!(
        "{} = {} points ({})",
        dims.join(" × "),
        s.grid_size,
        names.join(", ")
    )
}

/// The human summary table.
pub fn summary_text(s: &Synthesis, args: &SynthArgs) -> String {
    let p = s.slowest_pole;
    let mut t = format!(
        "synthesised {} -> {}\n",
        s.artifact.provenance.rig,
        args.output.display()
    );
    let row = |k: &str, v: String| format!("  {k:<16} {v}\n");
    t += &row("grid", grid_text(s));
    t += &row(
        "certificate",
        format!(
            "{} closed loops checked (grid points and midpoints)",
            s.checked
        ),
    );
    t += &row(
        "worst rho",
        format!(
            "{:.6} at {} {}",
            s.artifact.worst_rho,
            if s.worst_is_midpoint {
                "midpoint"
            } else {
                "grid point"
            },
            s.worst_at
        ),
    );
    t += &row(
        "slowest pole",
        format!(
            "z = {:.6}{:+.6}i  (|z| = {:.6}, tau = {:.3} s)",
            p.re,
            p.im,
            p.norm(),
            tau(s)
        ),
    );
    t += &row(
        "max residual",
        format!("{:.2e} (Riccati, relative)", s.max_residual),
    );
    t += &row(
        "states",
        format!(
            "{} ({} inputs, {} measurements, integral {})",
            s.artifact.states.len(),
            s.artifact.inputs.len(),
            s.artifact.measurements.len(),
            if s.artifact.integral { "on" } else { "off" }
        ),
    );
    t += &row("time", format!("{:.3} s", s.elapsed.as_secs_f64()));
    t
}

/// The JSON summary.
pub fn summary_json(s: &Synthesis, args: &SynthArgs) -> String {
    let p = s.slowest_pole;
    let axes: Vec<_> = s
        .artifact
        .axes
        .iter()
        .map(|a| json!({ "name": a.var.name(), "grid": a.grid }))
        .collect();
    json!({
        "output": args.output.display().to_string(),
        "rig": s.artifact.provenance.rig,
        "axes": axes,
        "grid_size": s.grid_size,
        "checked": s.checked,
        "worst_rho": s.artifact.worst_rho,
        "worst_at": s.worst_at,
        "worst_is_midpoint": s.worst_is_midpoint,
        "slowest_pole": { "re": p.re, "im": p.im, "abs": p.norm(), "tau_s": tau(s) },
        "max_residual": s.max_residual,
        "time_s": s.elapsed.as_secs_f64(),
        "notes": s.notes,
    })
    .to_string()
}
