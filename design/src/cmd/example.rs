//! `design example servo|flex [RIG] -o fig.png`: the two classic lab figures (see
//! [`crate::simulate::examples`]), regenerated from the model; `design example payload RIG
//! --controller ctl.bin -o fig.png`: the online payload estimate against the true payload.

use crate::plot::{draw_time, time_panels};
use crate::simulate::{ServoExample, flex_example, payload_panel, servo_example};
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Which {
    /// Fig. 19.9: a stiff-link position servo, friction on and off.
    Servo,
    /// Fig. 19.12: the flexible arm simulated with one and with two modes.
    Flex,
    /// The online payload estimate against the true payload (needs --controller).
    Payload,
}

#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  \
    design example servo -o docs/figures/servo-friction.png\n  \
    design example flex -o docs/figures/flex-modes.png\n  \
    design example payload --controller ctl.bin --duration 4 -o docs/figures/payload-estimate.png")]
pub struct ExampleArgs {
    pub which: Which,
    /// The 1DOF rig description [default: configs/rig1dof-horizontal.toml, looked for in the
    /// working directory, then $FLEXARM_CONFIGS, then beside the `design` binary (an installed
    /// `share/flexarm/configs` or the repository of a cargo build)].
    pub rig: Option<PathBuf>,
    /// Position gain of the P loop around the tacho loop, V/rad.
    #[arg(long, default_value_t = 8.0)]
    pub kp: f64,
    /// Step size, rad.
    #[arg(long)]
    pub step: Option<f64>,
    #[arg(long, default_value_t = 2.0)]
    pub duration: f64,
    /// Servo only: how many times stiffer (EI) than the rig's link.
    #[arg(long, default_value_t = 100.0)]
    pub stiffness: f64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Payload only: the controller (with its estimator) from `design synth`.
    #[arg(long)]
    pub controller: Option<PathBuf>,
    /// Payload only: the true payloads, kg.
    #[arg(long, value_delimiter = ',', default_value = "0.075,0.15,0.225")]
    pub plant_payload: Vec<f64>,
    /// The figure (.png or .svg).
    #[arg(short, long)]
    pub output: PathBuf,
}

pub fn run(args: ExampleArgs) -> ExitCode {
    match example(&args) {
        Ok(()) => {
            println!("{}", args.output.display());
            ExitCode::SUCCESS
        }
        Err(e) => super::bad_input(e),
    }
}

/// The shipped 1DOF rig when none is given: the first of the places `rig`'s help names that
/// holds it, or an error listing where it looked.
fn default_rig() -> Result<PathBuf, String> {
    const FILE: &str = "rig1dof-horizontal.toml";
    let mut places = vec![PathBuf::from("configs")];
    if let Some(dir) = std::env::var_os("FLEXARM_CONFIGS") {
        places.push(PathBuf::from(dir));
    }
    if let Some(bin) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(PathBuf::from))
    {
        places.push(bin.join("../share/flexarm/configs"));
        // target/<profile>/design in a cargo build of the repository.
        places.push(bin.join("../../configs"));
    }
    places
        .iter()
        .map(|dir| dir.join(FILE))
        .find(|p| p.is_file())
        .ok_or_else(|| {
            let looked: Vec<String> = places.iter().map(|p| p.display().to_string()).collect();
            format!(
                "no rig given and {FILE} is in none of {}: name the rig file \
                 (design example servo path/to/rig.toml -o fig.png) or set FLEXARM_CONFIGS",
                looked.join(", ")
            )
        })
}

fn example(args: &ExampleArgs) -> Result<(), Box<dyn std::error::Error>> {
    let rig_path = match &args.rig {
        Some(p) => p.clone(),
        None => default_rig()?,
    };
    let rig = model::load_rig(&rig_path)?;
    if let Which::Payload = args.which {
        let path = args
            .controller
            .as_ref()
            .ok_or("design example payload needs --controller ctl.bin")?;
        let art = ctl::load(path)?;
        let panel = payload_panel(&rig, &art, &args.plant_payload, args.duration, args.seed)?;
        draw_time(&[panel], &args.output)?;
        return Ok(());
    }
    if rig.n_joints() != 1 {
        return Err(format!(
            "{}: the examples need a 1DOF rig, {} has {} joints",
            rig_path.display(),
            rig.name,
            rig.n_joints()
        )
        .into());
    }
    let mut ex = ServoExample {
        kp: args.kp,
        duration: args.duration,
        seed: args.seed,
        ..ServoExample::default()
    };
    let (runs, labels) = match args.which {
        Which::Servo => {
            ex.step = args.step.unwrap_or(0.2);
            (
                vec![
                    servo_example(&rig, &ex, args.stiffness, false)?,
                    servo_example(&rig, &ex, args.stiffness, true)?,
                ],
                vec!["friction off".to_string(), "friction on".to_string()],
            )
        }
        Which::Flex | Which::Payload => {
            ex.step = args.step.unwrap_or(0.5);
            (
                vec![flex_example(&rig, &ex, 1)?, flex_example(&rig, &ex, 2)?],
                vec!["1 mode".to_string(), "2 modes".to_string()],
            )
        }
    };
    let refs: Vec<&crate::run::Run> = runs.iter().collect();
    let panels = time_panels(&refs, &labels, &[])?;
    draw_time(&panels, &args.output)?;
    Ok(())
}
