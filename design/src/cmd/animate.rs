//! `design animate run.csv --rig RIG -o arm.gif`: the arm of a run, each link with its bending
//! shape and the payload, as an animated GIF (any browser or image viewer plays it).

use super::{bad_input, read_run};
use crate::animate::{AnimateOptions, Source, animate, draw_gif};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  \
design animate run.csv --rig configs/rig1dof-horizontal.toml -o arm.gif\n  \
design animate run.csv --rig configs/rig2dof-horizontal.toml --source truth --exaggerate 10 --speed 0.5 -o arm.gif\n\n\
The links are drawn from the run's generalised coordinates through the rig's shape functions \
(modes or FEM nodes): the controller's estimate x̂ (every run) or, with --source truth, the simulated \
plant's own. --json prints the frames (t, row, links as [x, y] polylines in m, payload, tip) instead \
of drawing them.")]
pub struct AnimateArgs {
    /// The run file (from `design simulate` or `rtd-log`).
    pub run: PathBuf,
    /// The rig the run was made on (its links' shape functions).
    #[arg(long)]
    pub rig: PathBuf,
    /// Output GIF.
    #[arg(short, long, required_unless_present = "json")]
    pub output: Option<PathBuf>,
    /// Whose coordinates to draw.
    #[arg(long, value_enum, default_value_t = Source::Estimate)]
    pub source: Source,
    /// Frames per second.
    #[arg(long, default_value_t = 25.0)]
    pub fps: f64,
    /// Run seconds per second of animation.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Bending drawn K times its size (1: true scale).
    #[arg(long, default_value_t = 1.0)]
    pub exaggerate: f64,
    /// Image size in pixels (square).
    #[arg(long, default_value_t = 480)]
    pub size: u32,
    /// Print the frames as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: AnimateArgs) -> ExitCode {
    match animate_cmd(&args) {
        Ok(s) => super::print(&s),
        Err(e) => bad_input(e),
    }
}

fn animate_cmd(args: &AnimateArgs) -> Result<String, Box<dyn std::error::Error>> {
    if !(64..=4096).contains(&args.size) {
        return Err(format!("--size {}: expected 64 to 4096 pixels", args.size).into());
    }
    let rig = model::load_rig(&args.rig)?;
    let run = read_run(&args.run)?;
    let opts = AnimateOptions {
        fps: args.fps,
        speed: args.speed,
        exaggerate: args.exaggerate,
        source: args.source,
        ..AnimateOptions::default()
    };
    let anim = animate(&rig, &run, &opts)?;
    if args.json {
        return Ok(serde_json::to_string(&anim)?);
    }
    let out = args.output.as_ref().ok_or("give -o FILE.gif or --json")?;
    let gif = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
    if !gif {
        return Err(format!(
            "-o {}: expected a .gif file (or --json for the frames)",
            out.display()
        )
        .into());
    }
    draw_gif(&anim, out, (args.size, args.size))?;
    Ok(format!("{}: {} frames", out.display(), anim.frames.len()))
}
