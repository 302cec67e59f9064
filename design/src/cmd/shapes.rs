//! `design shapes RIG [-o shapes.svg] [--json]`: the mode shapes of each link — clamped basis
//! functions and the arm's coupled modes — with their frequencies (the seed's Fig. 19.17).

use super::{bad_input, print};
use crate::analysis::shapes::shapes;
use crate::analysis::{AnalysisError, Plant, PlantArgs};
use crate::plot::shapes::draw_shapes;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  design shapes configs/rig1dof-horizontal.toml -o shapes.svg\n  \
design shapes configs/rig2dof-horizontal.toml --theta2 0.5 --modes 3 --json\n\n\
Left: each link's clamped-free modes with its tip body (the model's modal basis). Right: the arm's \
coupled elastic modes at the operating point (eigenvectors of K v = ω² M v, joints free, undamped) \
as each link's displacement W(x) = x·θ_j + w_j(x) in the link's own frame. Each shape is \
normalised to max |W| = 1 over the links.\n\
JSON keys: x (per link, m), clamped [[{hz, w}]] (per link), coupled [{hz, w (per link)}]."
)]
pub struct ShapesArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    /// Samples along each link.
    #[arg(long, value_name = "N", default_value_t = 101)]
    pub points: usize,
    /// Write the figure (SVG or PNG by extension).
    #[arg(short = 'o', long = "plot", value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: ShapesArgs) -> ExitCode {
    match report(&args) {
        Ok(s) => print(&s),
        Err(e) => bad_input(e),
    }
}

/// The command's output text.
pub fn report(args: &ShapesArgs) -> Result<String, AnalysisError> {
    if !(2..=10_000).contains(&args.points) {
        return Err(AnalysisError::Value {
            what: "--points",
            value: args.points.to_string(),
            expected: "2 to 10000 samples per link".into(),
        });
    }
    let plant = Plant::load(&args.plant)?;
    let sh = shapes(&plant, args.points)?;
    if let Some(p) = &args.plot {
        draw_shapes(&format!("mode shapes: {}", plant.describe()), &sh, p)?;
    }
    if args.json {
        return Ok(serde_json::to_string(&sh).unwrap_or_default());
    }
    let mut s = format!("{}\n", plant.describe());
    let hz = |v: Vec<f64>| {
        v.iter()
            .map(|f| format!("{f:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (j, c) in sh.clamped.iter().enumerate() {
        s += &format!(
            "link {} clamped (Hz): {}\n",
            j + 1,
            hz(c.iter().map(|m| m.hz).collect())
        );
    }
    s += &format!(
        "arm coupled modes (Hz): {}\n",
        hz(sh.coupled.iter().map(|m| m.hz).collect())
    );
    // Where each coupled mode's links cross zero (nodes), a quick check against a figure.
    for (i, m) in sh.coupled.iter().enumerate() {
        let nodes: Vec<String> =
            m.w.iter()
                .enumerate()
                .flat_map(|(j, w)| {
                    let x = &sh.x[j];
                    (1..w.len())
                        .filter(move |&k| w[k - 1] * w[k] < 0.0)
                        .map(move |k| format!("link {} x = {:.3} m", j + 1, x[k]))
                })
                .collect();
        s += &format!(
            "  mode {} ({:.3} Hz) nodes: {}\n",
            i + 1,
            m.hz,
            if nodes.is_empty() {
                "none".into()
            } else {
                nodes.join(", ")
            }
        );
    }
    if let Some(p) = &args.plot {
        s += &format!("wrote {}", p.display());
    }
    Ok(s.trim_end().to_string())
}
