//! The daemon: start-up in the order of [`steps::Step`], each step checked and reported, then
//! the loop, the supervisor and telemetry, and the exit report.
//!
//! 1. load and validate `ctl.bin` (refused before any backend is opened); then take the rig's
//!    and the device's locks (a second daemon is refused here) and refuse a latched rig
//!    ([`guard`]: [`owner`], [`latch`]),
//! 2. open the I/O backend and check it matches the controller,
//! 3. preallocate (loop buffers, controller, statistics),
//! 4. `mlockall(MCL_CURRENT | MCL_FUTURE)`,
//! 5. prefault the heap (here) and the loop thread's stack (there),
//! 6. hold `/dev/cpu_dma_latency` at 0,
//! 7. pin the loop thread (`--cpu`, else the first isolated CPU) and move the threads started
//!    after it (publisher, supervisor, iceoryx2's) to the other CPUs,
//! 8. `SCHED_FIFO` on the loop thread only,
//! 9. clean up dead iceoryx2 nodes and create the services,
//! 10. arm.
//!
//! Steps 4 and 6–8 need privileges; without them the daemon stops with what to grant, or with
//! `--allow-non-rt` warns and continues. `--fast` skips them (normal priority, no waiting).

mod guard;
pub mod latch;
mod loop_thread;
pub mod owner;
pub mod port;
mod runner;
pub mod steps;
mod trust;

pub use port::Port;
pub use runner::{run_with, run_with_port, write_stats};
pub use steps::{Status, Step, StepReport, degrade};

use crate::looping::{CtlLaw, Outcome, SafeOutput, StatsJson};
use crate::rt::SetupError;
use crate::supervisor::SupervisorReport;
use crate::telemetry::{self, MAX_U, MAX_X, MAX_Y};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Which plant the loop runs against.
#[derive(Debug, Clone, PartialEq)]
pub enum Plant {
    /// `--sim RIG.toml`.
    Sim(PathBuf),
    /// `--comedi DEV` with the I/O map of `--rig RIG.toml`.
    Comedi { dev: PathBuf, rig: PathBuf },
}

impl Plant {
    /// The device this plant drives (None: simulated).
    pub fn device(&self) -> Option<&Path> {
        match self {
            Plant::Sim(_) => None,
            Plant::Comedi { dev, .. } => Some(dev),
        }
    }
}

/// Everything `rtd` is told on its command line.
#[derive(Debug, Clone, PartialEq)]
pub struct DaemonOptions {
    pub controller: PathBuf,
    pub plant: Plant,
    pub reference: String,
    pub seed: u64,
    /// The true payload on the simulated rig, kg, unknown to the controller (`--plant-payload`;
    /// None: the rig's nominal). Ignored for a real rig.
    pub plant_payload: Option<f64>,
    /// The operator's `--foreign-controller` override ([`ctl::verify::Override`]).
    pub foreign_controller: bool,
    /// How the reference is fed forward (`--feedforward`; None: the model's when the controller
    /// has it, [`ctl::Runner::set_feedforward`]).
    pub feedforward: Option<ctl::Feedforward>,
    pub rt: RtOptions,
    /// Where the latch is kept (`--state-dir`; [`latch::default_state_dir`]).
    pub state_dir: PathBuf,
    /// Where the owner locks are (`--lock-dir`; [`owner::DEFAULT_LOCK_DIR`]).
    pub lock_dir: PathBuf,
}

/// The options that apply whatever the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct RtOptions {
    pub duration: Option<f64>,
    pub fast: bool,
    pub cpu: Option<usize>,
    pub priority: i32,
    pub allow_non_rt: bool,
    pub stats_json: Option<PathBuf>,
    /// Publish on iceoryx2 under `flexarm/<rig>/` (None: no telemetry; an empty name: the
    /// artifact's rig name).
    pub telemetry_rig: Option<String>,
    /// Stay armed until a start command (default: start at once).
    pub wait_for_start: bool,
    /// Before running, wait for this many telemetry subscribers (a logger started beside the
    /// daemon then records the run from its first sample), at most `subscriber_timeout`.
    pub wait_for_subscribers: usize,
    pub subscriber_timeout: std::time::Duration,
    /// When overruns fault the controller.
    pub overrun: crate::looping::OverrunPolicy,
    /// Fault on a measurement frozen bit-identical for this many samples (0: off).
    pub stuck_samples: u32,
    /// The runtime guards the law runs with, which also bound the reference commands (None:
    /// `ctl::GuardLimits::defaults_for` the artifact; `rtd` sets the rig's).
    pub guards: Option<ctl::GuardLimits>,
}

impl Default for RtOptions {
    fn default() -> Self {
        RtOptions {
            duration: None,
            fast: false,
            cpu: None,
            priority: 80,
            allow_non_rt: false,
            stats_json: None,
            telemetry_rig: None,
            wait_for_start: false,
            wait_for_subscribers: 0,
            subscriber_timeout: std::time::Duration::from_secs(10),
            overrun: crate::looping::OverrunPolicy::default(),
            stuck_samples: 0,
            guards: None,
        }
    }
}

/// Why the daemon did not run or did not end cleanly.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    #[error("controller {path}: {source}")]
    Controller {
        path: PathBuf,
        source: Box<ctl::CtlError>,
    },
    #[error("reference {spec:?}: {source}")]
    Reference {
        spec: String,
        source: Box<ctl::CtlError>,
    },
    #[error("rig {path}: {source}")]
    Rig {
        path: PathBuf,
        source: Box<model::ModelError>,
    },
    /// The rig's `[safety]` guard bounds do not fit the controller's joints.
    #[error("rig {path}: [safety] does not fit the controller: {source}")]
    Guards {
        path: PathBuf,
        source: Box<ctl::CtlError>,
    },
    #[error("comedi {dev}: {what}")]
    Comedi { dev: PathBuf, what: String },
    /// The controller and the backend disagree.
    #[error("the controller has {expected} {what} but the backend {got}")]
    Mismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("the controller has {got} {what}, telemetry carries at most {max}")]
    TooLarge {
        what: &'static str,
        got: usize,
        max: usize,
    },
    #[error("sampling period {ts} s of the controller is not usable (expected 10 µs ..= 1 s)")]
    Period { ts: f64 },
    #[error("real-time set-up refused: {0}. Or pass --allow-non-rt to continue without it")]
    Setup(SetupError),
    #[error("telemetry: {0}")]
    Telemetry(#[from] telemetry::TelemetryError),
    #[error("{0}")]
    Thread(String),
    #[error("--stats-json {path}: {what}")]
    StatsJson { path: PathBuf, what: String },
    #[error("the loop stalled and did not come back; the safe output was forced ({0})")]
    Stalled(String),
    #[error("the loop thread died (supervisor: {0})")]
    LoopDied(String),
    /// Another daemon owns the rig or the device (or the lock cannot be taken).
    #[error(transparent)]
    Owner(#[from] owner::OwnerError),
    #[error(transparent)]
    State(#[from] latch::LatchError),
    /// The rig is latched: nothing was run.
    #[error(
        "rig {rig:?} is held: {record} (kept in {}). The loop was not started ({safe}). Find and fix the cause, then clear the latch: {reset}",
        kept.display()
    )]
    Held {
        rig: String,
        record: Box<latch::Record>,
        kept: PathBuf,
        safe: String,
        reset: String,
    },
}

/// What a run produced.
#[derive(Debug)]
pub struct RunSummary {
    pub steps: Vec<StepReport>,
    pub outcome: Outcome,
    pub stats: StatsJson,
    pub supervisor: SupervisorReport,
}

/// Parses, validates and runs: the whole of `rtd --controller … (--sim | --comedi)`.
pub fn run(opts: &DaemonOptions) -> Result<RunSummary, DaemonError> {
    let mut steps = Vec::new();
    // 1. The controller, before anything touches an actuator.
    let (art, verified, rig) = trust::load_verified(opts)?;
    let ctx = ctl::ReferenceContext::for_rig(&art, &rig.envelope());
    let reference =
        ctl::Reference::parse(&opts.reference, &ctx).map_err(|source| DaemonError::Reference {
            spec: model::files::cut(&opts.reference, model::files::QUOTE_CHARS).into_owned(),
            source: Box::new(source),
        })?;
    let mut law = CtlLaw::new(&art, reference).map_err(|source| DaemonError::Controller {
        path: opts.controller.clone(),
        source: Box::new(source),
    })?;
    // The guards from the rig's envelope, not from the controller being right.
    let guards = ctl::GuardLimits::for_rig(&art, &rig.envelope());
    law.set_guards(&guards)
        .map_err(|source| DaemonError::Guards {
            path: rig.file.clone(),
            source: Box::new(source),
        })?;
    if let Some(f) = opts.feedforward {
        law.set_feedforward(f)
            .map_err(|source| DaemonError::Controller {
                path: opts.controller.clone(),
                source: Box::new(source),
            })?;
    }
    check_artifact(&art)?;
    steps.push(StepReport::ok(
        Step::LoadController,
        format!(
            "{} (rig {}, ts {} s, {} states, {} inputs, {} measurements, worst ρ {:.4}; \
             recomputed: grid ρ {:.4}, midpoints ρ {:.4}, {} points; within the rig's envelope)",
            opts.controller.display(),
            art.provenance.rig,
            art.ts,
            art.states.len(),
            art.inputs.len(),
            art.measurements.len(),
            art.worst_rho,
            verified.certificate.grid_rho,
            verified.certificate.midpoint_rho,
            verified.certificate.checked,
        ),
    ));
    log_step(steps.last().unwrap());
    let mut rt_opts = opts.rt.clone();
    rt_opts.guards = Some(guards);
    if rt_opts.telemetry_rig.as_deref() == Some("") {
        rt_opts.telemetry_rig = Some(art.provenance.rig.clone());
    }
    // Between 1 and 2: one owner per rig and device; a latched rig stays held.
    // Keyed by the rig file's name: with --foreign-controller the artifact names another rig.
    let guard = guard::begin(opts, &rig.name)?;
    let result = open_and_run(opts, &art, law, steps, &rt_opts);
    guard.end(&result);
    result
}

/// Steps 2 to 10 and the run, on the plant of `opts`.
fn open_and_run(
    opts: &DaemonOptions,
    art: &ctl::Artifact,
    law: CtlLaw,
    steps: Vec<StepReport>,
    rt_opts: &RtOptions,
) -> Result<RunSummary, DaemonError> {
    // 2. The backend.
    match &opts.plant {
        Plant::Sim(path) => {
            let mut b =
                crate::io::sim::SimBackend::open(path, opts.seed, art.ts).map_err(|source| {
                    DaemonError::Rig {
                        path: path.clone(),
                        source,
                    }
                })?;
            let mut detail = format!("simulated rig {} (seed {})", path.display(), opts.seed);
            if let Some(kg) = opts.plant_payload {
                b.rig_mut().set_payload(kg);
                detail.push_str(&format!(", true payload {kg} kg"));
            }
            let safe: Arc<dyn SafeOutput> = b.safe_handle();
            run_with(art, law, b, Some(safe), detail, steps, rt_opts, ())
        }
        Plant::Comedi { dev, rig } => open_comedi(art, law, dev, rig, steps, rt_opts),
    }
}

#[cfg(feature = "comedi")]
fn open_comedi(
    art: &ctl::Artifact,
    law: CtlLaw,
    dev: &Path,
    rig: &Path,
    steps: Vec<StepReport>,
    rt: &RtOptions,
) -> Result<RunSummary, DaemonError> {
    let err = |what: String| DaemonError::Comedi {
        dev: dev.to_path_buf(),
        what,
    };
    let text = model::files::read_bounded_string(rig, model::files::MAX_CONFIG_BYTES, "rig file")
        .map_err(|e| err(e.to_string()))?;
    let io =
        crate::io::comedi::IoConfig::from_rig_toml(&text, rig).map_err(|e| err(e.to_string()))?;
    let b = crate::io::comedi::open(dev, &io).map_err(|e| err(e.to_string()))?;
    use crate::io::Backend as _;
    let detail = format!(
        "comedi {} ({} inputs, {} outputs)",
        dev.display(),
        b.n_measurements(),
        b.n_outputs()
    );
    let safe: Arc<dyn SafeOutput> = Arc::new(ComediSafe);
    run_with(art, law, b, Some(safe), detail, steps, rt, ())
}

/// The supervisor's path to the card's safe output: reopens each card and writes the 0 V codes
/// computed at start-up (the comedi backend's safety registry), independent of the loop's
/// handles, so it works while the loop thread is stuck in a device call.
#[cfg(feature = "comedi")]
struct ComediSafe;

#[cfg(feature = "comedi")]
impl SafeOutput for ComediSafe {
    fn force_safe(&self) -> Result<(), crate::io::IoFault> {
        match crate::io::comedi::safety::write_all_safe() {
            0 => Ok(()),
            _ => Err(crate::io::IoFault::Write),
        }
    }
}

#[cfg(not(feature = "comedi"))]
fn open_comedi(
    _: &ctl::Artifact,
    _: CtlLaw,
    dev: &Path,
    _: &Path,
    _: Vec<StepReport>,
    _: &RtOptions,
) -> Result<RunSummary, DaemonError> {
    Err(DaemonError::Comedi {
        dev: dev.to_path_buf(),
        what: "rtd was built without the `comedi` feature".into(),
    })
}

/// Checks what the loop and telemetry need of a (validated) artifact.
fn check_artifact(a: &ctl::Artifact) -> Result<(), DaemonError> {
    if !(a.ts.is_finite() && (ctl::validate::TS_MIN..=ctl::validate::TS_MAX).contains(&a.ts)) {
        return Err(DaemonError::Period { ts: a.ts });
    }
    for (what, got, max) in [
        ("measurements", a.measurements.len(), MAX_Y),
        ("inputs", a.inputs.len(), MAX_U),
        ("states", a.states.len(), MAX_X),
    ] {
        if got > max {
            return Err(DaemonError::TooLarge { what, got, max });
        }
    }
    Ok(())
}

pub(crate) fn log_step(s: &StepReport) {
    match s.status {
        Status::Degraded => tracing::warn!("{s}"),
        _ => tracing::info!("{s}"),
    }
}
