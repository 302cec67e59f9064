//! `design pzmap RIG [--controller ctl.bin] [-o pz.svg] [--json]`: the poles and transmission
//! zeros of the open-loop plant at an operating point, and a controller's closed-loop poles
//! over its schedule (z → s = ln(z)/T), in the s-plane with a ζ/ωₙ grid on a log-polar scale.

use super::{bad_input, print};
use crate::analysis::zeros::zeros;
use crate::analysis::{AnalysisError, OutputSet, Plant, PlantArgs};
use crate::plot::{PoleSet, draw_s_plane, schedule_pole_sets, wn_zeta, z_to_s};
use clap::Args;
use nalgebra::Complex;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  design pzmap configs/rig1dof-horizontal.toml -o pz.svg\n  \
design pzmap configs/rig2dof-horizontal.toml --theta2 0.5 --input u1 --output tip1 --json\n  \
design pzmap configs/rig1dof-horizontal.toml --controller ctl.bin -o pz-closed.png\n\n\
Poles (×) of the continuous plant and its zeros (○): the MIMO zeros of inputs × tip angles, or of one \
channel with --input/--output. With --controller, the closed-loop poles of every grid point \
of its schedule are added, mapped from z to s = ln(z)/T. The figure is log-polar: a point keeps its \
angle (rays of constant ζ) at radius log10(ωₙ/ω₀), so that 0.1 rad/s and 10⁵ rad/s are both readable.\n\
JSON keys: plant, poles, zeros, closed_loop (each [{re, im, wn, zeta}]), ts."
)]
pub struct PzmapArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    /// One channel's input for the zeros (with --output).
    #[arg(long, value_name = "NAME", requires = "output")]
    pub input: Option<String>,
    /// One channel's output for the zeros (with --input).
    #[arg(long, value_name = "NAME", requires = "input")]
    pub output: Option<String>,
    /// A controller artifact: add its closed-loop poles.
    #[arg(long, value_name = "CTL_BIN")]
    pub controller: Option<PathBuf>,
    /// Write the map (SVG or PNG by extension).
    #[arg(short = 'o', long = "plot", value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: PzmapArgs) -> ExitCode {
    match report(&args) {
        Ok(s) => print(&s),
        Err(e) => bad_input(e),
    }
}

/// The sets drawn: plant poles, zeros, closed-loop poles (if a controller) and its period.
pub fn sets(args: &PzmapArgs) -> Result<(Plant, Vec<PoleSet>, Option<f64>), AnalysisError> {
    let plant = Plant::load(&args.plant)?;
    let poles = crate::analysis::poles(&plant.lin.a)?;
    let (zs, what) = match (&args.input, &args.output) {
        (Some(i), Some(o)) => {
            let ch = plant.ss().channel(plant.input(i)?, plant.output(o)?);
            (zeros(&ch)?, format!("zeros {i} → {o}"))
        }
        _ => (
            zeros(&plant.ss_of(OutputSet::Tips).0)?,
            "zeros (inputs × tips)".to_string(),
        ),
    };
    let mut sets = vec![
        PoleSet {
            label: "open-loop poles".into(),
            poles,
            closed: false,
        },
        PoleSet {
            label: what,
            poles: zs,
            closed: true,
        },
    ];
    let mut ts = None;
    if let Some(path) = &args.controller {
        let art = ctl::load(path).map_err(|e| AnalysisError::Artifact {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let cl = schedule_pole_sets(&art)?
            .into_iter()
            .find(|s| s.closed)
            .map(|s| s.poles)
            .unwrap_or_default();
        sets.push(PoleSet {
            label: format!(
                "closed loop, s = ln(z)/T ({} grid points)",
                art.points.len()
            ),
            poles: cl.iter().filter_map(|&z| z_to_s(z, art.ts)).collect(),
            closed: false,
        });
        ts = Some(art.ts);
    }
    Ok((plant, sets, ts))
}

fn entries(v: &[Complex<f64>]) -> Vec<serde_json::Value> {
    v.iter()
        .map(|&s| {
            let (wn, zeta) = wn_zeta(s);
            json!({ "re": s.re, "im": s.im, "wn": wn, "zeta": zeta })
        })
        .collect()
}

/// The command's output text.
pub fn report(args: &PzmapArgs) -> Result<String, AnalysisError> {
    let (plant, sets, ts) = sets(args)?;
    if let Some(p) = &args.plot {
        draw_s_plane(&plant.describe(), &sets, p)?;
    }
    if args.json {
        let v = json!({
            "plant": plant.describe(),
            "poles": entries(&sets[0].poles),
            "zeros": entries(&sets[1].poles),
            "closed_loop": sets.get(2).map(|s| entries(&s.poles)),
            "ts": ts,
        });
        return Ok(serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    let mut s = format!("{}\n", plant.describe());
    for set in &sets {
        s += &format!("{} ({}):\n", set.label, set.poles.len());
        let mut v = set.poles.clone();
        v.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)));
        // Conjugate pairs once (the upper one) for the table.
        for p in v.iter().filter(|p| p.im >= 0.0) {
            let (wn, zeta) = wn_zeta(*p);
            s += &format!(
                "  {:>14.4} {:>+13.4}i   ωₙ = {:>11.4} rad/s   ζ = {:>8.4}\n",
                p.re, p.im, wn, zeta
            );
        }
    }
    if let Some(p) = &args.plot {
        s += &format!("wrote {}", p.display());
    }
    Ok(s.trim_end().to_string())
}
