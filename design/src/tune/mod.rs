//! `design tune`: searching a design file's weights against its own `[goals]`, robustly.
//!
//! The weights of §19.5 (`q_p`, `q_v`, `q_i`, `r`, per joint where the file gives lists) and the
//! process noise `q_w` are searched in log₁₀ ([`space`]) by an adaptive coordinate search
//! ([`mod@search`]). Each candidate is synthesised as `design synth` would and judged on the
//! nonlinear plant with one more mode per link than the design model, sensor noise on, over the
//! payload range with the online estimator on ([`mod@judge`]): its score is the worst normalised
//! goal violation (value / bound) over the scenarios plus a small effort term; a worst violation
//! ≤ 1 means every goal is met in every scenario. The result is the input design file with the weights replaced ([`edit`]), which
//! `design synth` reads as it is.
//!
//! ```no_run
//! use design::tune::{TuneSpec, tune};
//! let spec = TuneSpec::new("configs/rig1dof-horizontal.toml", "configs/design-1dof.toml");
//! let t = tune(&spec).unwrap();
//! println!("score {} -> {}", t.start().judgement.score, t.best().judgement.score);
//! std::fs::write("tuned.toml", &t.text).unwrap();
//! ```

pub mod edit;
pub mod judge;
pub mod report;
pub mod search;
pub mod space;

pub use judge::{Judgement, Problem, Scenario, Verdict, judge, scenarios};
pub use search::{Candidate, SearchResult, SearchSpec, search};
pub use space::{Param, Space};

use crate::synth::Design;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Why tuning could not run.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The design file could not be read or is not valid.
    #[error(transparent)]
    Design(#[from] crate::synth::SynthError),
    /// The rig file could not be read or is not valid.
    #[error(transparent)]
    Rig(#[from] model::ModelError),
    /// The goals could not be read (or there are none), or a run could not be evaluated.
    #[error(transparent)]
    Eval(#[from] crate::eval::EvalError),
    /// `[goals]` is there but states nothing.
    #[error("{path}: [goals] states no goal: the tuner has nothing to aim at")]
    NoGoals { path: String },
    /// The reference spec is not valid for the rig.
    #[error("--reference: {0}")]
    Reference(#[from] ctl::CtlError),
    #[error(transparent)]
    Sim(#[from] crate::simulate::SimError),
    #[error(transparent)]
    Run(#[from] crate::run::RunError),
    /// The rig's links already have the most modes the model has: no plant with one more.
    #[error(
        "{path}: modes_per_link = {modes}: the tuner judges on a plant with one mode more, and \
         the model has at most 5; design with at most 4"
    )]
    Modes { path: String, modes: usize },
    /// No weight can be tuned.
    #[error("{path}: no weight to tune (every weight is 0 or fixed)")]
    NothingToTune { path: String },
    /// The edited design file did not hold what was written.
    #[error("{path}: cannot write the tuned weights: {what}")]
    Edit { path: String, what: String },
    #[error("--budget 0: expected at least 1 candidate")]
    Budget,
    /// A worker thread panicked (a bug).
    #[error("a tuning thread stopped without a result")]
    Worker,
}

/// What to tune.
#[derive(Debug, Clone)]
pub struct TuneSpec {
    pub rig: PathBuf,
    pub design: PathBuf,
    /// The reference the goals are stated for; `None`: [`goal_move`] of the rig's rate limits.
    pub reference: Option<String>,
    /// Simulated time of each run, s.
    pub duration: f64,
    pub seed: u64,
    pub search: SearchSpec,
    /// The feedforward the candidates run with (None: the runner's default, the model's).
    pub feedforward: Option<ctl::Feedforward>,
}

/// Default simulated time of a run, s (the goals' runs: a move at 0.5 s, 3.5 s to settle).
pub const DEFAULT_DURATION: f64 = 4.0;
/// The goals' move: every joint 0.5 rad rest-to-rest from 0.5 s, in 0.5 s or the shortest
/// duration the slowest joint's rate limit allows (rounded up to 10 ms), all joints at once.
pub fn goal_move(rate_max: &[f64]) -> String {
    let travel = 0.5;
    let shortest = rate_max
        .iter()
        .map(|v| ctl::reference::shape::R2R_PEAK_VEL * travel / v)
        .fold(0.5, f64::max);
    let duration = (shortest * 100.0 - 1e-9).ceil() / 100.0;
    vec![format!("r2r:{travel},{duration}@0.5"); rate_max.len()].join("|")
}

impl TuneSpec {
    pub fn new(rig: impl Into<PathBuf>, design: impl Into<PathBuf>) -> TuneSpec {
        TuneSpec {
            rig: rig.into(),
            design: design.into(),
            reference: None,
            duration: DEFAULT_DURATION,
            seed: 1,
            search: SearchSpec::default(),
            feedforward: None,
        }
    }
}

/// A finished tuning.
#[derive(Debug, Clone)]
pub struct Tuned {
    pub space: Space,
    pub problem: Problem,
    pub result: SearchResult,
    /// The tuned design file (the best candidate's).
    pub text: String,
    /// The start and the best judged again in full on fresh sensor noise
    /// ([`VALIDATION_SEED_OFFSET`]): that the improvement is not a fit to one noise realisation.
    pub validation: Validation,
    pub elapsed: Duration,
}

/// The seed of the validation runs is the search's plus this.
pub const VALIDATION_SEED_OFFSET: u64 = 1000;

/// The start and the best on fresh noise.
#[derive(Debug, Clone)]
pub struct Validation {
    pub seed: u64,
    pub start: Judgement,
    pub best: Judgement,
}

impl Tuned {
    pub fn start(&self) -> &Candidate {
        &self.result.candidates[0]
    }
    pub fn best(&self) -> &Candidate {
        &self.result.candidates[self.result.best]
    }
}

/// Tunes `spec.design` for `spec.rig`.
pub fn tune(spec: &TuneSpec) -> Result<Tuned, TuneError> {
    let t0 = Instant::now();
    let design = Design::load(&spec.design)?;
    let space = Space::of(&design)?;
    let rig = model::load_rig(&spec.rig)?;
    let reference = spec
        .reference
        .clone()
        .unwrap_or_else(|| goal_move(&rig.envelope().rate_max));
    let mut problem = Problem::new(&spec.rig, &design, &reference, spec.duration, spec.seed)?;
    problem.feedforward = spec.feedforward;
    // A bad reference, or a design file the rig refuses (limits outside its envelope, a schedule
    // axis it has not), is an error of the input, said once up front, not the worst score of
    // every candidate. A start that merely fails to stabilise is the search's to improve.
    use crate::synth::SynthError;
    match crate::synth::synth_rig(&spec.rig, &design) {
        Ok(first) => {
            ctl::Reference::parse(
                &reference,
                &ctl::ReferenceContext::for_rig(&first.artifact, &problem.plant.envelope()),
            )?;
        }
        Err(SynthError::Numerics { .. } | SynthError::Certificate { .. } | SynthError::Ctl(_)) => {}
        Err(e) => return Err(e.into()),
    }
    let result = search(&problem, &space, &spec.search)?;
    let best = &result.candidates[result.best];
    let (text, best_design) = space.text(&best.x)?;
    let mut fresh = problem.clone();
    fresh.seed = problem.seed.wrapping_add(VALIDATION_SEED_OFFSET);
    let all: Vec<usize> = (0..fresh.scenarios.len()).collect();
    let (_, start_design) = space.text(&result.candidates[0].x)?;
    let validation = Validation {
        seed: fresh.seed,
        start: judge(&fresh, &start_design, f64::INFINITY, &all)?,
        best: judge(&fresh, &best_design, f64::INFINITY, &all)?,
    };
    Ok(Tuned {
        space,
        problem,
        result,
        text,
        validation,
        elapsed: t0.elapsed(),
    })
}
