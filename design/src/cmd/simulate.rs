//! `design simulate <rig.toml> --controller ctl.bin --reference SPEC --duration S -o run.csv`:
//! the nonlinear plant under the controller, written as a run file (and optionally a plot).

use crate::run::RunWriter;
use crate::simulate::{SimSpec, WriterThread, run_schema, simulate};
use clap::{Args, ValueEnum};
use ctl::{Reference, ReferenceContext};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  \
    design simulate configs/rig1dof-horizontal.toml --controller ctl.bin --reference step:0.5@0.5 \\\n      \
    --duration 5 -o run.csv --plot run.svg\n  \
    design simulate configs/rig1dof-horizontal.toml --controller ctl.bin --reference 'move:0.5' \\\n      \
    --duration 5 --plant-modes 3 --plant-payload 0.2 -o run.csv\n\n\
    References: step:A[@T], ramp:RATE[@T], sine:A,HZ, square:A,HZ, move:TARGET[@T],\n\
    r2r:TARGET,DURATION[@T], seq:SPEC;SPEC…,\n\
    table:FILE.csv; joints separated by '|' (see `ctl::reference`).")]
pub struct SimulateArgs {
    /// The rig description (the simulated plant).
    pub rig: PathBuf,
    /// The controller artifact from `design synth`.
    #[arg(long)]
    pub controller: PathBuf,
    /// Reference spec (one per joint, separated by '|').
    #[arg(long, default_value = "step:0.5@0.5")]
    pub reference: String,
    /// Simulated time, s.
    #[arg(long, default_value_t = 5.0)]
    pub duration: f64,
    /// Seed of the sensor noise (same seed, same file bit for bit).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Modes per link of the plant (independent of the design model).
    #[arg(long)]
    pub plant_modes: Option<usize>,
    /// Friction in the plant.
    #[arg(long, value_enum)]
    pub friction: Option<OnOff>,
    /// True payload on the simulated rig, kg, unknown to the controller.
    #[arg(long)]
    pub plant_payload: Option<f64>,
    /// Fix the payload the controller schedules on, kg, from the start (the operator's
    /// override; default: the online estimator drives it from the nominal payload).
    #[arg(long)]
    pub controller_payload: Option<f64>,
    /// Constant joint torque disturbance, N·m, comma-separated per joint.
    #[arg(long, value_delimiter = ',')]
    pub disturbance: Vec<f64>,
    /// When the disturbance starts, s.
    #[arg(long, default_value_t = 0.0)]
    pub disturbance_at: f64,
    /// When the disturbance ends, s (default: never).
    #[arg(long)]
    pub disturbance_until: Option<f64>,
    /// How the reference is fed forward: model (the planned motion through the model's inverse;
    /// the default when the controller has it), static (the equilibrium map alone), zv or zvd
    /// (input shaping of the reference on the closed loop's modes).
    #[arg(long)]
    pub feedforward: Option<ctl::Feedforward>,
    /// Output run file (CSV).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also plot the run (.svg or .png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

pub fn run(args: SimulateArgs) -> ExitCode {
    match simulate_cmd(&args) {
        Ok(done) if done.faults == 0 => {
            print!("{}", done.text);
            ExitCode::SUCCESS
        }
        Ok(Simulated { text, faults, .. }) => {
            print!("{text}");
            eprintln!(
                "the controller faulted during the run (fault word {faults:#x}); outputs were held at 0 V"
            );
            ExitCode::from(1)
        }
        Err(e) => super::bad_input(e),
    }
}

/// What a simulation wrote: the summary the command prints, its sample count and fault word.
#[derive(Debug, Clone)]
pub struct Simulated {
    pub text: String,
    pub samples: usize,
    /// OR of every fault word seen (0: no fault).
    pub faults: u32,
}

/// Simulate and write the run (and the plot): the command's whole work, for the CLI and the panel.
pub fn simulate_cmd(args: &SimulateArgs) -> Result<Simulated, Box<dyn std::error::Error>> {
    let mut rig = model::load_rig(&args.rig)?;
    if let Some(n) = args.plant_modes {
        if !(1..=5).contains(&n) {
            return Err(format!("--plant-modes {n}: expected 1 to 5 modes per link").into());
        }
        rig = rig.with_modes(n);
    }
    if let Some(f) = args.friction {
        rig = rig.with_friction(matches!(f, OnOff::On));
    }
    let art = ctl::load(&args.controller)?;
    let reference = Reference::parse(
        &args.reference,
        &ReferenceContext::for_rig(&art, &rig.envelope()),
    )?;
    let mut spec = SimSpec::new(args.duration, args.seed);
    spec.plant_payload = args.plant_payload;
    spec.controller_payload = args
        .controller_payload
        .map(|kg| checked_controller_payload(&art, kg))
        .transpose()?;
    spec.disturbance = args.disturbance.clone();
    spec.disturbance_at = args.disturbance_at;
    spec.disturbance_until = args.disturbance_until.unwrap_or(f64::INFINITY);
    spec.feedforward = args.feedforward;

    let file = std::fs::File::create(&args.output)
        .map_err(|e| format!("cannot create {}: {e}", args.output.display()))?;
    // The CSV is formatted and written on a thread of its own, beside the simulation.
    let mut w = WriterThread::spawn(RunWriter::new(
        std::io::BufWriter::new(file),
        run_schema(&rig, &art)?,
    )?)?;
    let summary = simulate(&rig, &art, reference, &spec, &mut w)?;
    w.finish()?;
    let mut text = format!(
        "{}: {} samples at {} s, {:.1} s simulated, feedforward {}\n",
        args.output.display(),
        summary.samples,
        art.ts,
        summary.samples as f64 * art.ts,
        summary.feedforward
    );
    text += &drive_report(&summary.drive, summary.samples);
    if let Some(plot_path) = &args.plot {
        let run = crate::run::Run::read(&args.output)?;
        let label = args
            .output
            .file_stem()
            .map_or("run".into(), |s| s.to_string_lossy().into_owned());
        let panels = crate::plot::time_panels(&[&run], &[label], &[])?;
        crate::plot::draw_time(&panels, plot_path)?;
        text += &format!("{}\n", plot_path.display());
    }
    Ok(Simulated {
        text,
        samples: summary.samples,
        faults: summary.faults,
    })
}

/// The override must lie on the schedule's payload axis, as `rtd`'s payload command must.
pub(crate) fn checked_controller_payload(art: &ctl::Artifact, kg: f64) -> Result<f64, String> {
    let Some((lo, hi)) = art.payload_range() else {
        return Err(format!(
            "--controller-payload {kg}: the controller has no payload axis to fix"
        ));
    };
    if !(lo..=hi).contains(&kg) {
        return Err(format!(
            "--controller-payload {kg}: expected a payload in kg within the schedule's axis [{lo}, {hi}]"
        ));
    }
    Ok(kg)
}

/// Per joint, the samples in the drive's voltage and current limits and the peaks; a warning on
/// stderr when a limit was hit (the linear design model knows no limits).
pub fn drive_report(drive: &[model::DriveStats], samples: usize) -> String {
    let mut s = String::new();
    for (j, d) in drive.iter().enumerate() {
        s += &format!(
            "joint {}: {} sample(s) in the voltage limit, {} in the current limit; peak |V_a| {:.2} V, \
             |i| {:.3} A, i²R {:.2} W\n",
            j + 1,
            d.voltage_limited,
            d.current_limited,
            d.peak_voltage,
            d.peak_current,
            d.peak_power
        );
    }
    let hit: Vec<String> = drive
        .iter()
        .enumerate()
        .filter(|(_, d)| d.limited())
        .map(|(j, d)| {
            format!(
                "joint {} ({:.1} % of the samples)",
                j + 1,
                100.0 * d.voltage_limited.max(d.current_limited) as f64 / samples.max(1) as f64
            )
        })
        .collect();
    if !hit.is_empty() {
        eprintln!(
            "warning: the drive ran into its supply or current limit at {}: the plant did not \
             follow the linear model there",
            hit.join(", ")
        );
    }
    s
}
