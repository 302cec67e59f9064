//! Judging one candidate design robustly: synthesise it ([`crate::synth::synth_rig`]), then run
//! it on the nonlinear plant with one mode per link more than the design model, sensor noise on
//! (seeded), the online payload estimator on, in every [`Scenario`] (the true payload nominal and
//! 20 % off the controller's starting value both ways), and check each run against the design
//! file's `[goals]` ([`crate::eval::evaluate`], [`crate::eval::check`]).
//!
//! The score is the worst case over the scenarios of the goals' normalised violations
//! (value / bound: ≤ 1 meets the goal), plus [`EFFORT_WEIGHT`] × the worst RMS input as a
//! fraction of the input limit. A metric that is undefined (never settled, …) counts
//! [`UNDEFINED`] plus the mean of the scenario's defined violations, so that among such runs the
//! one nearer the goals elsewhere still scores better; a design that does not synthesise, or a
//! run that faults, scores [`WORST`].
//!
//! Cut short: the scenarios run in turn and stop as soon as the score so far reaches `cut` (the
//! score is a maximum over scenarios, so it can only grow); inside a run, a fault or a peak input
//! whose violation alone reaches `cut` stops the simulation. A cut candidate's score is then a
//! lower bound (≥ `cut`), marked [`Verdict::Cut`].

use super::TuneError;
use crate::eval::{GoalRow, Goals, check, evaluate_with};
use crate::run::{RunRow, RunSchema};
use crate::simulate::{
    RowSink, RunCollector, SimError, SimSpec, run_schema, sample_count_in_memory, simulate,
};
use crate::synth::{Design, synth_rig};
use ctl::{Reference, ReferenceContext};
use model::Rig;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The score of a design that does not synthesise or a run that faults.
pub const WORST: f64 = 1e6;
/// The violation of a goal whose metric is undefined in a run (plus the run's mean defined one).
pub const UNDEFINED: f64 = 10.0;
/// Weight of the effort term: the worst RMS input over the scenarios, fraction of its limit.
pub const EFFORT_WEIGHT: f64 = 0.02;
/// The goal on the peak input, watched during a run to cut it short.
const PEAK_GOAL: &str = "peak_u_v";
/// The metrics of the Pareto view (names of [`crate::eval::Metrics::scalars`], worst channel).
pub const TRACKING_METRIC: &str = "rms_tip_error_rad";
pub const EFFORT_METRIC: &str = "effort_v2s";

/// One plant the candidate must work on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    pub name: String,
    /// The true payload on the simulated rig, kg (the controller starts from the nominal).
    pub plant_payload: f64,
}

/// The scenarios: the nominal payload, and 20 % below and above it (duplicates dropped).
pub fn scenarios(nominal: f64) -> Vec<Scenario> {
    let mut out: Vec<Scenario> = Vec::new();
    for (name, f) in [("nominal", 1.0), ("payload-20%", 0.8), ("payload+20%", 1.2)] {
        let kg = nominal * f;
        if out.iter().all(|s| s.plant_payload != kg) {
            out.push(Scenario {
                name: name.into(),
                plant_payload: kg,
            });
        }
    }
    out
}

/// What every candidate is judged against.
#[derive(Debug, Clone)]
pub struct Problem {
    pub rig_path: PathBuf,
    /// The design file the goals come from (for messages).
    pub design_path: String,
    /// The simulated plant: the rig with one more mode per link than the design model.
    pub plant: Rig,
    pub goals: Goals,
    pub reference: String,
    pub duration: f64,
    /// Seed of the sensor noise; scenario i uses seed + i.
    pub seed: u64,
    pub scenarios: Vec<Scenario>,
    /// The rig's nominal payload, kg: where the controller starts.
    pub nominal_payload: f64,
    /// Each strain gauge's noise σ, for the residual strain in σ ([`crate::eval::gauge_noise`]).
    pub gauge_noise: Vec<(String, f64)>,
    /// The feedforward of every run (None: the runner's default).
    pub feedforward: Option<ctl::Feedforward>,
}

impl Problem {
    /// The problem of `rig_path` under `design`'s goals.
    pub fn new(
        rig_path: &Path,
        design: &Design,
        reference: &str,
        duration: f64,
        seed: u64,
    ) -> Result<Problem, TuneError> {
        let rig = model::load_rig(rig_path)?;
        let goals = Goals::parse(&design.text, &design.path)?;
        if goals.entries().is_empty() {
            return Err(TuneError::NoGoals {
                path: design.path.clone(),
            });
        }
        sample_count_in_memory(duration, design.ts)?;
        let modes = rig.fidelity.modes_per_link;
        if modes >= 5 {
            return Err(TuneError::Modes {
                path: rig_path.display().to_string(),
                modes,
            });
        }
        Ok(Problem {
            rig_path: rig_path.to_path_buf(),
            design_path: design.path.clone(),
            plant: rig.with_modes(modes + 1),
            goals,
            reference: reference.to_string(),
            duration,
            seed,
            scenarios: scenarios(rig.payload),
            nominal_payload: rig.payload,
            gauge_noise: crate::eval::gauge_noise(&rig),
            feedforward: None,
        })
    }
}

/// How a judgement ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Verdict {
    /// Every scenario ran to the end.
    Complete,
    /// Stopped once the score reached the cut: the score is a lower bound.
    Cut,
    /// The design did not synthesise (not stabilisable, certificate, …).
    Unsynthesisable { why: String },
    /// A run faulted.
    Faulted {
        scenario: String,
        t: f64,
        fault_word: u32,
    },
}

/// One goal's worst value in one scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalValue {
    pub goal: String,
    /// The worst channel's value; `None`: undefined on some channel.
    pub value: Option<f64>,
    pub bound: f64,
}

/// One scenario's run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioResult {
    /// Index into [`Problem::scenarios`].
    pub index: usize,
    pub scenario: String,
    pub goals: Vec<GoalValue>,
    /// The worst normalised violation of the run.
    pub violation: f64,
    /// Worst RMS input as a fraction of its limit.
    pub effort: f64,
    /// The worst channel of [`TRACKING_METRIC`] and the sum over inputs of [`EFFORT_METRIC`].
    pub tracking: Option<f64>,
    pub effort_v2s: Option<f64>,
}

/// The judgement of one candidate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Judgement {
    pub score: f64,
    pub verdict: Verdict,
    /// The scenarios that ran to the end, in the order they ran.
    pub scenarios: Vec<ScenarioResult>,
}

impl Judgement {
    pub fn complete(&self) -> bool {
        self.verdict == Verdict::Complete
    }
    /// Every goal met in every scenario (the score without its effort term ≤ 1).
    pub fn goals_met(&self) -> bool {
        self.complete() && self.scenarios.iter().all(|s| s.violation <= 1.0)
    }
    /// The worst over scenarios of each goal (`None` where undefined in some scenario).
    pub fn worst_goals(&self) -> Vec<GoalValue> {
        let mut out: Vec<GoalValue> = Vec::new();
        for s in &self.scenarios {
            for g in &s.goals {
                match out.iter_mut().find(|o| o.goal == g.goal) {
                    None => out.push(g.clone()),
                    Some(o) => {
                        o.value = match (o.value, g.value) {
                            (Some(a), Some(b)) => Some(a.max(b)),
                            _ => None,
                        }
                    }
                }
            }
        }
        out
    }
    /// Worst tracking error and effort over the scenarios (the Pareto view's axes).
    pub fn tracking_effort(&self) -> Option<(f64, f64)> {
        let mut te: Option<(f64, f64)> = None;
        for s in &self.scenarios {
            let (t, e) = (s.tracking?, s.effort_v2s?);
            te = Some(te.map_or((t, e), |(a, b)| (a.max(t), b.max(e))));
        }
        te
    }
}

/// The normalised violation of one goal row.
fn violation(r: &GoalRow) -> Option<f64> {
    let v = r.value?;
    Some(if r.bound > 0.0 {
        v / r.bound
    } else if v <= 0.0 {
        0.0
    } else {
        UNDEFINED
    })
}

/// The worst normalised violation of a run's goal rows, and its worst value per goal.
fn score_rows(rows: &[GoalRow]) -> (f64, Vec<GoalValue>) {
    let defined: Vec<f64> = rows.iter().filter_map(violation).collect();
    let mean = if defined.is_empty() {
        0.0
    } else {
        defined.iter().sum::<f64>() / defined.len() as f64
    };
    let worst = rows
        .iter()
        .map(|r| violation(r).unwrap_or(UNDEFINED + mean))
        .fold(0.0, f64::max);
    let mut goals: Vec<GoalValue> = Vec::new();
    for r in rows {
        match goals.iter_mut().find(|g| g.goal == r.goal) {
            None => goals.push(GoalValue {
                goal: r.goal.to_string(),
                value: r.value,
                bound: r.bound,
            }),
            Some(g) => {
                g.value = match (g.value, r.value) {
                    (Some(a), Some(b)) => Some(a.max(b)),
                    _ => None,
                }
            }
        }
    }
    (worst, goals)
}

/// The rows of a simulation into an in-memory run, watched: a fault, or a peak input whose
/// violation reaches the cut, stops the simulation (the sink refuses the row and says why).
struct Watch {
    run: RunCollector,
    /// Peak-input bound (V) and the cut, if the goals bound the peak input.
    peak_cut: Option<f64>,
    stopped: Option<Stop>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Stop {
    Fault { t: f64, word: u32 },
    PeakInput,
}

impl RowSink for Watch {
    fn push(&mut self, row: &RunRow) -> Result<(), SimError> {
        if row.fault != 0 {
            self.stopped = Some(Stop::Fault {
                t: row.t,
                word: row.fault,
            });
            return Err(SimError::WriterStopped);
        }
        if let Some(limit) = self.peak_cut
            && row.u.iter().any(|u| u.abs() >= limit)
        {
            self.stopped = Some(Stop::PeakInput);
            return Err(SimError::WriterStopped);
        }
        self.run.push(row)
    }
    fn schema(&self) -> &RunSchema {
        self.run.schema()
    }
}

/// Judges the candidate `design`, cutting short at `cut` (infinity: never), running the
/// scenarios in `order` (indices into `problem.scenarios`; the search puts the incumbent's worst
/// first, where a worse candidate is most likely to show it). Scenario i's noise seed is
/// `seed + i` whatever the order.
pub fn judge(
    problem: &Problem,
    design: &Design,
    cut: f64,
    order: &[usize],
) -> Result<Judgement, TuneError> {
    let unsynthesisable = |why: String| Judgement {
        score: WORST,
        verdict: Verdict::Unsynthesisable { why },
        scenarios: Vec::new(),
    };
    let art = match synth_rig(&problem.rig_path, design) {
        Ok(s) => s.artifact,
        Err(e) => return Ok(unsynthesisable(e.to_string())),
    };
    let ctx = ReferenceContext::for_rig(&art, &problem.plant.envelope());
    let reference = Reference::parse(&problem.reference, &ctx)?;
    let u_max: Vec<f64> = art
        .limits
        .u_max
        .iter()
        .zip(&art.limits.u_min)
        .map(|(hi, lo)| hi.max(-lo))
        .collect();
    let peak_bound = problem
        .goals
        .entries()
        .into_iter()
        .find(|(k, _)| *k == PEAK_GOAL)
        .map(|(_, b)| b);
    let mut judged = Judgement {
        score: 0.0,
        verdict: Verdict::Complete,
        scenarios: Vec::new(),
    };
    for (pos, &i) in order.iter().enumerate() {
        let sc = &problem.scenarios[i];
        let mut spec = SimSpec::new(problem.duration, problem.seed.wrapping_add(i as u64));
        spec.plant_payload = Some(sc.plant_payload);
        spec.feedforward = problem.feedforward;
        if art.payload_estimator.is_none() && art.payload_range().is_some() {
            // Without an estimator the schedule would sit at its first grid value: hold it at
            // the nominal payload, where an operator would set it.
            spec.controller_payload = Some(problem.nominal_payload);
        }
        let mut watch = Watch {
            // The full schema: the plant's true tips are judged, not the estimate.
            run: RunCollector::new(
                run_schema(&problem.plant, &art)?,
                (problem.duration / art.ts) as usize + 1,
            ),
            peak_cut: peak_bound.filter(|b| *b > 0.0).map(|b| b * cut),
            stopped: None,
        };
        let result = simulate(&problem.plant, &art, reference.clone(), &spec, &mut watch);
        match (result, watch.stopped) {
            (Err(SimError::WriterStopped), Some(Stop::Fault { t, word }))
            | (Ok(_), Some(Stop::Fault { t, word })) => {
                judged.score = WORST;
                judged.verdict = Verdict::Faulted {
                    scenario: sc.name.clone(),
                    t,
                    fault_word: word,
                };
                return Ok(judged);
            }
            (Err(SimError::WriterStopped), Some(Stop::PeakInput)) => {
                judged.score = judged.score.max(cut);
                judged.verdict = Verdict::Cut;
                return Ok(judged);
            }
            (Err(e), _) => return Err(e.into()),
            (Ok(_), _) => {}
        }
        let run = watch.run.into_run("simulation").map_err(SimError::from)?;
        let metrics = evaluate_with(&run, &problem.gauge_noise)?;
        let (worst, goals) = score_rows(&check(&metrics, &problem.goals));
        let scalars = metrics.scalars();
        let of = |name: &str| {
            scalars
                .iter()
                .filter(|(k, _)| k.split('[').next() == Some(name))
                .map(|(_, v)| *v)
                .collect::<Option<Vec<f64>>>()
                .filter(|v| !v.is_empty())
        };
        let effort = metrics
            .inputs
            .iter()
            .zip(&u_max)
            .map(|(m, lim)| (m.effort_v2s / metrics.duration_s.max(f64::MIN_POSITIVE)).sqrt() / lim)
            .fold(0.0, f64::max);
        let result = ScenarioResult {
            index: i,
            scenario: sc.name.clone(),
            goals,
            violation: worst,
            effort,
            tracking: of(TRACKING_METRIC).map(|v| v.into_iter().fold(0.0, f64::max)),
            effort_v2s: of(EFFORT_METRIC).map(|v| v.into_iter().sum()),
        };
        let worst_violation = judged
            .scenarios
            .iter()
            .map(|s| s.violation)
            .fold(worst, f64::max);
        let worst_effort = judged
            .scenarios
            .iter()
            .map(|s| s.effort)
            .fold(effort, f64::max);
        judged.scenarios.push(result);
        judged.score = worst_violation + EFFORT_WEIGHT * worst_effort;
        if judged.score >= cut && pos + 1 < order.len() {
            judged.verdict = Verdict::Cut;
            return Ok(judged);
        }
    }
    Ok(judged)
}
