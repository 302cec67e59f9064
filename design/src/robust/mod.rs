//! Monte Carlo robustness of a controller (`design robustness`): each trial draws a plant and an
//! initial condition, simulates the closed loop ([`crate::simulate::simulate_to_run`]) and
//! evaluates it ([`crate::eval::evaluate`]); the statistics over trials are
//! [`crate::eval::summarize`]'s (worst, mean, percentiles of each metric).
//!
//! Trial i draws, from its own generator seeded by (seed, i) so that results do not depend on
//! the number of threads:
//!
//! * payload ~ U[lo, hi] of the artifact's payload axis, unknown to the controller: its online
//!   estimator starts from the rig's nominal payload and drives the schedule (with
//!   `fixed_payload`, or without an estimator in the artifact, the schedule stays at the nominal);
//! * beam EI and beam mass (density) each × U[1 − p, 1 + p], per link;
//! * motor torque constant (and back-EMF, the same physical constant) and tacho-loop amplifier
//!   gain each × U[1 − p, 1 + p], per joint;
//! * Coulomb friction and stiction on or off with probability ½;
//! * initial modal deflections q_i ~ U[−q, q] and rates q̇_i ~ U[−q̇, q̇] around the equilibrium;
//! * the estimator started at the operating point x0 with z = 0 (it believes the arm undeflected
//!   and at rest), instead of the bumpless fit.

use crate::eval::{MetricStats, Metrics, evaluate_with, gauge_noise, summarize};
use crate::simulate::{SimError, SimSpec, simulate_to_run};
use ctl::{Artifact, Reference, ReferenceContext};
use model::Rig;
use model::sim::Rng;
use rayon::prelude::*;

/// The spread of the Monte Carlo draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbation {
    /// Relative half-width of the beam EI and mass draws.
    pub beam: f64,
    /// Relative half-width of the motor gain draws.
    pub motor: f64,
    /// Draw friction on/off (else keep the rig's setting).
    pub friction: bool,
    /// Half-width of the initial modal coordinates (the model's modal units).
    pub q0: f64,
    /// Half-width of the initial modal rates, 1/s.
    pub dq0: f64,
    /// Start the estimator off (at x0) instead of bumpless.
    pub estimator_off: bool,
    /// Keep the schedule at the nominal payload (the online payload estimator overridden).
    pub fixed_payload: bool,
}

impl Default for Perturbation {
    fn default() -> Self {
        Perturbation {
            beam: 0.1,
            motor: 0.1,
            friction: true,
            q0: 2e-3,
            dq0: 2e-2,
            estimator_off: true,
            fixed_payload: false,
        }
    }
}

/// What one trial drew and how it went.
#[derive(Debug, Clone)]
pub struct Trial {
    pub index: usize,
    pub payload: f64,
    /// Per link: EI and mass factors.
    pub ei_scale: Vec<f64>,
    pub mass_scale: Vec<f64>,
    /// Per joint: torque constant and amplifier gain factors.
    pub kt_scale: Vec<f64>,
    pub amp_scale: Vec<f64>,
    pub friction: bool,
    /// The initial offset of the plant state.
    pub initial_offset: Vec<f64>,
    /// OR of the fault words (0: none).
    pub faults: u32,
    /// The payload estimate at the end of the trial, kg.
    pub payload_est: f64,
    pub metrics: Metrics,
}

/// A Monte Carlo study.
#[derive(Debug, Clone)]
pub struct Study {
    pub trials: Vec<Trial>,
    pub stats: Vec<MetricStats>,
}

/// How to run the study.
#[derive(Debug, Clone)]
pub struct RobustSpec {
    pub trials: usize,
    pub seed: u64,
    pub reference: String,
    pub duration: f64,
    pub perturbation: Perturbation,
}

/// The payload range of the artifact's payload axis (the rig's nominal if it has none).
pub fn payload_range(art: &Artifact, rig: &Rig) -> (f64, f64) {
    art.payload_range().unwrap_or((rig.payload, rig.payload))
}

fn around(rng: &mut Rng, half: f64) -> f64 {
    1.0 + half * (2.0 * rng.uniform() - 1.0)
}

/// Draws trial `index`'s plant and initial condition (a pure function of seed and index).
pub fn draw(rig: &Rig, art: &Artifact, p: &Perturbation, seed: u64, index: usize) -> (Rig, Trial) {
    let mut rng = Rng::new(seed ^ (index as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let (lo, hi) = payload_range(art, rig);
    let payload = lo + (hi - lo) * rng.uniform();
    let mut r = rig.clone();
    let (mut ei_scale, mut mass_scale, mut kt_scale, mut amp_scale) =
        (vec![], vec![], vec![], vec![]);
    for l in &mut r.links {
        let (e, m) = (around(&mut rng, p.beam), around(&mut rng, p.beam));
        l.beam.youngs_modulus *= e;
        l.beam.density *= m;
        ei_scale.push(e);
        mass_scale.push(m);
    }
    for j in &mut r.joints {
        let (k, a) = (around(&mut rng, p.motor), around(&mut rng, p.motor));
        j.motor.torque_constant *= k;
        j.motor.back_emf *= k;
        j.motor.amplifier_gain *= a;
        kt_scale.push(k);
        amp_scale.push(a);
    }
    let friction = if p.friction {
        rng.uniform() < 0.5
    } else {
        rig.fidelity.friction
    };
    r = r.with_friction(friction);
    let nj = r.n_joints();
    let ndof = nj + nj * r.fidelity.modes_per_link;
    let mut initial_offset = vec![0.0; 2 * ndof];
    let (pos, vel) = initial_offset.split_at_mut(ndof);
    for (q, dq) in pos[nj..].iter_mut().zip(&mut vel[nj..]) {
        *q = p.q0 * (2.0 * rng.uniform() - 1.0);
        *dq = p.dq0 * (2.0 * rng.uniform() - 1.0);
    }
    let trial = Trial {
        index,
        payload,
        ei_scale,
        mass_scale,
        kt_scale,
        amp_scale,
        friction,
        initial_offset,
        faults: 0,
        payload_est: f64::NAN,
        metrics: Metrics {
            duration_s: 0.0,
            joints: vec![],
            strains: vec![],
            inputs: vec![],
        },
    };
    (r, trial)
}

/// Most trials of a study.
pub const MAX_TRIALS: usize = 10_000;

/// Runs the study, trials in parallel (rayon); the result is independent of the thread count.
pub fn robustness(rig: &Rig, art: &Artifact, spec: &RobustSpec) -> Result<Study, SimError> {
    // Each trial keeps its metrics; 10⁴ of them is already hours of simulation.
    if !(1..=MAX_TRIALS).contains(&spec.trials) {
        return Err(SimError::Option {
            what: "trials",
            value: spec.trials as f64,
            expected: "1 to 10000 trials",
        });
    }
    crate::simulate::sample_count_in_memory(spec.duration, art.ts)?;
    // Parse once up front, so a bad spec is one error, not one per trial.
    let ctx = ReferenceContext::from_artifact(art);
    Reference::parse(&spec.reference, &ctx)?;
    let x0 = art.points[0].x0.clone();
    let trials: Result<Vec<Trial>, SimError> = (0..spec.trials)
        .into_par_iter()
        .map(|i| {
            let (plant, mut trial) = draw(rig, art, &spec.perturbation, spec.seed, i);
            let mut s = SimSpec::new(spec.duration, spec.seed.wrapping_add(i as u64));
            s.plant_payload = Some(trial.payload);
            if spec.perturbation.fixed_payload || art.payload_estimator.is_none() {
                s.controller_payload = Some(rig.payload);
            }
            s.initial_offset = Some(trial.initial_offset.clone());
            if spec.perturbation.estimator_off {
                s.estimator_start = Some(x0.clone());
            }
            let reference = Reference::parse(&spec.reference, &ctx)?;
            let (run, summary) = simulate_to_run(&plant, art, reference, &s)?;
            trial.faults = summary.faults;
            trial.payload_est = run
                .column("payload_est")
                .and_then(|c| c.last().copied())
                .unwrap_or(f64::NAN);
            trial.metrics =
                evaluate_with(&run, &gauge_noise(&plant)).map_err(|e| SimError::Mismatch {
                    rig: rig.name.clone(),
                    what: format!("trial {i}: {e}"),
                })?;
            Ok(trial)
        })
        .collect();
    let trials = trials?;
    let metrics: Vec<Metrics> = trials.iter().map(|t| t.metrics.clone()).collect();
    Ok(Study {
        stats: summarize(&metrics),
        trials,
    })
}
