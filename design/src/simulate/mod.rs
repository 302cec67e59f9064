//! Closed-loop simulation: `model`'s nonlinear plant ([`model::SimRig`], with the rig's sensor
//! noise, ADC and DAC quantisation) under `ctl`'s [`ctl::Runner`] at the artifact's period —
//! the same controller code `rtd` runs on the rig.
//!
//! Each sample k, at t = k·T_s: read the sensors, run the controller, write the voltages and
//! advance the plant by T_s (zero-order hold). A fault latches: from then on the output is the
//! safe 0 V and the fault word keeps its bits, as the daemon does.
//!
//! Every sample's row goes to a [`RowSink`]: a [`RunWriter`] formats it on the spot; a
//! [`RunCollector`] keeps it as columns (in memory, for evaluation, robustness and tests: the run
//! the file reads back as, without the text); `design simulate` hands it to a [`WriterThread`],
//! which formats and writes the file beside the simulation, the same bytes.
//!
//! [`RunWriter`]: crate::run::RunWriter

use crate::run::{RunRow, RunSchema};
use ctl::{Artifact, Reference, Runner};
use model::{Rig, SimRig};

mod columns;
mod examples;
mod linear;
mod payload_example;
mod sink;
mod writer_thread;

pub use columns::run_schema;
pub use examples::{ServoExample, flex_example, servo_example};
pub use linear::{LinearSim, simulate_linear};
pub use payload_example::payload_panel;
pub use sink::{RowSink, RunCollector};
pub use writer_thread::{BATCH_ROWS, WriterThread};

/// What can go wrong before or while simulating.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Model(#[from] model::ModelError),
    #[error(transparent)]
    Ctl(#[from] ctl::CtlError),
    #[error(transparent)]
    Run(#[from] crate::run::RunError),
    /// The controller was designed for another rig layout.
    #[error("the controller does not fit the rig {rig}: {what}")]
    Mismatch { rig: String, what: String },
    #[error("{what} = {value} is not valid: {expected}")]
    Option {
        what: &'static str,
        value: f64,
        expected: &'static str,
    },
    /// More samples than [`MAX_SAMPLES`].
    #[error(
        "duration = {duration} s at a period of {ts} s is more than {max} samples: \
         expected a shorter duration"
    )]
    TooLong { duration: f64, ts: f64, max: usize },
    /// The thread writing the run file panicked.
    #[error("the run writer thread panicked: {0}")]
    WriterPanicked(String),
    /// A row was handed to a run writer thread that had already failed (and whose error was
    /// returned then).
    #[error("the run writer thread stopped at an earlier error")]
    WriterStopped,
}

/// Most samples one simulation may run: 10⁴ s at 1 kHz. Each sample keeps the true tip angles
/// in memory (8 B a joint) and writes a run row (≈ 1 KB of CSV for the 2DOF rig), so 10⁷ is
/// ≈ 0.16 GB of memory, ≈ 10 GB of run file and hours of simulation: more is a typo.
pub const MAX_SAMPLES: usize = 10_000_000;

/// The number of samples of `duration` s at period `ts`, if it is at most [`MAX_SAMPLES`]:
/// checked before anything is allocated for them (`--duration 1e9` or a tiny `ts` aborted on
/// the allocation: RELIABILITY.md, "Bounded inputs").
pub fn sample_count(duration: f64, ts: f64) -> Result<usize, SimError> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(SimError::Option {
            what: "duration",
            value: duration,
            expected: "a positive number of seconds",
        });
    }
    let n = (duration / ts).round();
    if !(n.is_finite() && n <= MAX_SAMPLES as f64) {
        return Err(SimError::TooLong {
            duration,
            ts,
            max: MAX_SAMPLES,
        });
    }
    Ok(n as usize)
}

/// Most samples of a simulation held in memory as a whole run ([`simulate_to_run`]: its columns,
/// 8 B a value, ≈ 0.4 KB a sample for the 2DOF rig on 3 modes): 200 s at 1 kHz, ≈ 0.1 GB.
pub const MAX_IN_MEMORY_SAMPLES: usize = 200_000;

/// [`sample_count`] for a run kept in memory: at most [`MAX_IN_MEMORY_SAMPLES`].
pub fn sample_count_in_memory(duration: f64, ts: f64) -> Result<usize, SimError> {
    let n = sample_count(duration, ts)?;
    if n > MAX_IN_MEMORY_SAMPLES {
        return Err(SimError::TooLong {
            duration,
            ts,
            max: MAX_IN_MEMORY_SAMPLES,
        });
    }
    Ok(n)
}

/// How to run one simulation (the plant's fidelity is in the [`Rig`] itself).
#[derive(Debug, Clone)]
pub struct SimSpec {
    /// Simulated time, s.
    pub duration: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// The true payload on the simulated rig, unknown to the controller (None: the rig's nominal).
    pub plant_payload: Option<f64>,
    /// Constant joint torque disturbance, N·m, applied from `disturbance_at` on.
    pub disturbance: Vec<f64>,
    pub disturbance_at: f64,
    /// When the disturbance ends, s (infinity: never).
    pub disturbance_until: f64,
    /// Initial plant state x = [z; ż] (None: at rest at the equilibrium of θ = 0).
    pub initial: Option<Vec<f64>>,
    /// Added to the initial plant state (after `initial`): imperfect initial conditions, e.g.
    /// an initial deflection and velocity of the modes.
    pub initial_offset: Option<Vec<f64>>,
    /// Fix the payload the controller schedules on, kg (an operator override from the start;
    /// None: the online estimator drives it, from the rig's nominal payload — or, without an
    /// estimator in the artifact, the first grid value).
    pub controller_payload: Option<f64>,
    /// Change the true payload on the simulated rig at a time: (t in s, kg).
    pub plant_payload_change: Option<(f64, f64)>,
    /// Start the estimator at this prediction x̂(0|−1), integrator at 0, instead of the bumpless
    /// fit to the first measurement (an estimator started off).
    pub estimator_start: Option<Vec<f64>>,
    /// Conditional-integration anti-windup in the controller (on in every real use).
    pub anti_windup: bool,
    /// Run the plant with RK4 substeps of at most this many seconds instead of its own rule
    /// ([`SimRig::set_max_substep`]: a fine-step reference for accuracy studies; None: the rule).
    pub max_substep: Option<f64>,
    /// The feedforward of the reference (None: the runner's default, the model's when the
    /// controller has one).
    pub feedforward: Option<ctl::Feedforward>,
}

impl SimSpec {
    pub fn new(duration: f64, seed: u64) -> Self {
        SimSpec {
            duration,
            seed,
            plant_payload: None,
            disturbance: Vec::new(),
            disturbance_at: 0.0,
            disturbance_until: f64::INFINITY,
            initial: None,
            initial_offset: None,
            controller_payload: None,
            plant_payload_change: None,
            estimator_start: None,
            anti_windup: true,
            max_substep: None,
            feedforward: None,
        }
    }
}

/// A summary of a finished simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSummary {
    pub samples: usize,
    /// OR of every fault word seen (0: no fault).
    pub faults: u32,
    /// Time of the first fault, s.
    pub first_fault_t: Option<f64>,
    /// Joints of the plant (tip angles per sample).
    pub joints: usize,
    /// The feedforward the run used, in words (an input shaper with its impulses).
    pub feedforward: String,
    /// Per joint, how often and how hard the plant's drive ran into its supply and current limits.
    pub drive: Vec<model::DriveStats>,
    /// The plant's true tip angle of each joint at every sample (the run logs the estimate),
    /// sample after sample: read it with [`SimSummary::true_tip`].
    true_tip: Vec<f64>,
}

impl SimSummary {
    /// The true tip angle of `joint` at every sample, rad.
    pub fn true_tip(&self, joint: usize) -> impl Iterator<Item = f64> + '_ {
        assert!(
            joint < self.joints,
            "joint {joint} of a {}-joint plant",
            self.joints
        );
        self.true_tip
            .iter()
            .skip(joint)
            .step_by(self.joints)
            .copied()
    }
}

/// Checks that the artifact's channels are the rig's.
fn check_fit(rig: &Rig, sim: &SimRig, art: &Artifact) -> Result<(), SimError> {
    let mismatch = |what: String| SimError::Mismatch {
        rig: rig.name.clone(),
        what,
    };
    let names: Vec<&str> = sim.measurements().iter().map(|s| s.name.as_str()).collect();
    let art_names: Vec<&str> = art.measurements.iter().map(|s| s.name.as_str()).collect();
    if names != art_names {
        return Err(mismatch(format!(
            "measurements {art_names:?}, the rig has {names:?}"
        )));
    }
    if art.inputs.len() != sim.n_inputs() {
        return Err(mismatch(format!(
            "{} inputs, the rig has {}",
            art.inputs.len(),
            sim.n_inputs()
        )));
    }
    Ok(())
}

/// Simulates `rig` under the controller `art` following `reference`, handing every sample to
/// `out` (a [`crate::run::RunWriter`], a [`RunCollector`], or a [`WriterThread`] around one, of [`run_schema`]'s columns, or of
/// [`RunSchema::from_artifact`]'s without the truth and the unshaped reference). An error of
/// `out` stops the simulation.
pub fn simulate<S: RowSink>(
    rig: &Rig,
    art: &Artifact,
    reference: Reference,
    spec: &SimSpec,
    out: &mut S,
) -> Result<SimSummary, SimError> {
    let samples = sample_count(spec.duration, art.ts)?;
    let mut sim = SimRig::new(rig, spec.seed)?;
    check_fit(rig, &sim, art)?;
    if let Some(h) = spec.max_substep {
        if !(h.is_finite() && h > 0.0) {
            return Err(SimError::Option {
                what: "max substep",
                value: h,
                expected: "a positive number of seconds",
            });
        }
        sim.set_max_substep(h);
    }
    if let Some(m) = spec.plant_payload {
        if !(m.is_finite() && m >= 0.0) {
            return Err(SimError::Option {
                what: "plant payload",
                value: m,
                expected: "a mass ≥ 0 kg",
            });
        }
        sim.set_payload(m);
    }
    if let Some((at, m)) = spec.plant_payload_change
        && !(m.is_finite() && m >= 0.0 && at.is_finite())
    {
        return Err(SimError::Option {
            what: "plant payload change",
            value: m,
            expected: "a mass ≥ 0 kg at a finite time",
        });
    }
    if let Some(x) = &spec.initial {
        sim.set_initial(x);
    }
    if let Some(dx) = &spec.initial_offset {
        let x: Vec<f64> = sim
            .state()
            .iter()
            .zip(dx.iter().chain(std::iter::repeat(&0.0)))
            .map(|(a, b)| a + b)
            .collect();
        sim.set_initial(&x);
    }
    let mut runner = Runner::new(art, reference)?;
    // The rig's guards, as rtd runs them (its [safety] bounds, the default rule for the rest).
    runner.set_guards(&ctl::GuardLimits::for_rig(art, &rig.envelope()))?;
    runner.controller_mut().set_anti_windup(spec.anti_windup);
    if let Some(f) = spec.feedforward {
        runner.set_feedforward(f)?;
    }
    if let Some(m) = spec.controller_payload {
        runner
            .controller_mut()
            .set_payload(m)
            .map_err(|_| SimError::Option {
                what: "controller payload",
                value: m,
                expected: "a finite mass in kg",
            })?;
    }

    let (p, m) = (art.measurements.len(), art.inputs.len());
    let mut y = vec![0.0; p];
    let mut u = vec![0.0; m];
    let ts = art.ts;
    let joints = art.joint_angle_measurement.len();
    let mut summary = SimSummary {
        samples,
        faults: 0,
        first_fault_t: None,
        joints,
        feedforward: describe_feedforward(&runner),
        drive: Vec::new(),
        true_tip: Vec::with_capacity(samples.saturating_mul(joints)),
    };
    let mut tip = vec![0.0; joints];
    let (with_unshaped, mut truth) = sink_extras(rig, &sim, out.schema())?;
    let period_ns = ctl::runner::period_ns(ts);
    for k in 0..samples {
        // The daemon's clock arithmetic, so that the reference sees the same t as on the rig.
        let t = ctl::runner::controller_time(k as u64 * period_ns);
        if !spec.disturbance.is_empty() && t >= spec.disturbance_at {
            if t < spec.disturbance_until {
                sim.set_disturbance(&spec.disturbance);
            } else {
                sim.set_disturbance(&[]);
            }
        }
        if let Some((at, kg)) = spec.plant_payload_change
            && t >= at
            && (t - ts) < at
        {
            sim.set_payload(kg);
        }
        sim.read(&mut y);
        sim.tip_angles(&mut tip);
        summary.true_tip.extend_from_slice(&tip);
        if !truth.is_empty() {
            truth[..joints].copy_from_slice(&tip);
            truth[joints..].copy_from_slice(&sim.state()[joints..sim.arm().ndof]);
        }
        if k == 0 {
            runner.start(&y);
            if let Some(x) = &spec.estimator_start {
                let cz = runner.controller().dims().cz;
                runner
                    .controller_mut()
                    .init_state(x, &vec![0.0; cz])
                    .map_err(|f| SimError::Mismatch {
                        rig: rig.name.clone(),
                        what: format!("estimator start: {f:?}"),
                    })?;
            }
        }
        if summary.faults == 0
            && let Err(f) = runner.step(t, &y, &mut u)
        {
            summary.faults |= f.bit();
            summary.first_fault_t = Some(t);
        }
        if summary.faults != 0 {
            u.fill(0.0);
        }
        let c = runner.controller();
        out.push(&RunRow {
            t,
            refs: runner.reference(),
            unshaped: if with_unshaped {
                runner.reference_unshaped()
            } else {
                &[]
            },
            y: &y,
            u: &u,
            xhat: c.estimate(),
            yc: c.controlled(),
            truth: &truth,
            sched: c.scheduling_point(),
            fault: summary.faults,
            payload_est: c.payload_estimate(),
            payload_conf: c.payload_confidence(),
        })?;
        sim.write(&u, ts);
    }
    summary.drive = sim.drive_stats().to_vec();
    Ok(summary)
}

/// Whether the sink's schema has the unshaped reference, and a buffer for its truth columns
/// (empty when it has none): they must be the plant's, [`run_schema`]'s.
fn sink_extras(rig: &Rig, sim: &SimRig, schema: &RunSchema) -> Result<(bool, Vec<f64>), SimError> {
    let ndof = sim.arm().ndof;
    let truth = schema.truth.len();
    if truth != 0 && truth != ndof {
        return Err(SimError::Mismatch {
            rig: rig.name.clone(),
            what: format!("{truth} true-value columns, the plant has {ndof} coordinates"),
        });
    }
    Ok((!schema.unshaped.is_empty(), vec![0.0; truth]))
}

/// [`simulate`] into memory as a [`crate::run::Run`] of [`run_schema`]'s columns (for
/// evaluation and robustness): the run the file would read back as, without its text.
pub fn simulate_to_run(
    rig: &Rig,
    art: &Artifact,
    reference: Reference,
    spec: &SimSpec,
) -> Result<(crate::run::Run, SimSummary), SimError> {
    let samples = sample_count_in_memory(spec.duration, art.ts)?;
    let mut run = RunCollector::new(run_schema(rig, art)?, samples);
    let summary = simulate(rig, art, reference, spec, &mut run)?;
    Ok((run.into_run("simulation")?, summary))
}

/// "model", "static", or "zv: 0 s × 0.512, 0.0521 s × 0.488" (delays and amplitudes).
pub fn describe_feedforward(runner: &Runner) -> String {
    let f = runner.feedforward();
    match f {
        ctl::Feedforward::Zv | ctl::Feedforward::Zvd => {
            let imp: Vec<String> = runner
                .shaper_impulses()
                .iter()
                .map(|(t, a)| format!("{t:.4} s × {a:.3}"))
                .collect();
            format!("{f}: {}", imp.join(", "))
        }
        _ => f.to_string(),
    }
}
