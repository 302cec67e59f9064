//! The evaluation metrics of one run.
//!
//! Per joint j, with the reference r_j (`ref_<joint>`, the planned trajectory) and the tip angle
//! y_j — the plant's true tip `true_<joint>` where the run has it (a simulated run), else the
//! controller's estimate (the j-th controlled output in rad, `yc_…`); [`JointMetrics::tip_source`]
//! says which:
//! - a joint whose reference does not move ([`super::moves::is_hold`]) is judged on regulation
//!   only: its excursion ([`HoldMetrics`]); it has no steps and no moves;
//! - every other joint: the metrics of every planned move ([`MoveMetrics`]: tracking error during
//!   the move, arrival error, overshoot, time to stay within ±1 % after the planned arrival) and
//!   their worst; and the step metrics of every step ([`step_responses`]: each constant plateau
//!   after a change is one step) with a 2 % band, and their worst ([`worst_step`]), measured
//!   against the unshaped reference `unshaped_<joint>` where the run has it (the step that was
//!   asked for, not the rate-limited ramp the shaper made of it), else against r_j;
//! - RMS tip error √(Σ (r_j − y_j)²·Δt / Σ Δt) over the whole run (Δt_k = t_{k+1} − t_k).
//!
//! Per strain gauge (a measurement whose name contains `sg` or `strain`, or whose unit is `1`),
//! over the settled windows — the samples where every joint that makes a step has settled after
//! its latest step and not yet started the next: RMS and peak of s − s̄, with s̄ the mean of each
//! contiguous piece of the window (so that the static bending of a vertical arm, which changes
//! with the pose, is not counted as vibration).
//!
//! Per strain gauge also, after the planned arrival — the samples where every moving joint is on
//! the plateau of a move it has arrived at (the whole run when no joint moves): the RMS of s − s̄
//! the same way, and that RMS over the gauge's noise σ (`noise_std` of the rig's sensor, given
//! with [`evaluate_with`]; the measured strain carries that noise, so a perfectly still arm
//! scores 1).
//!
//! Per input u_i: control effort Σ u_i²·Δt (V²·s) and peak |u_i| (V).

use super::EvalError;
use super::moves::{
    HoldMetrics, MoveMetrics, Tracking, WorstMove, first_change, hold_metrics, is_hold,
    move_metrics, worst_move,
};
use super::step::{StepMetrics, WorstStep, step_responses, worst_step};
use crate::run::{Role, Run};
use serde::Serialize;

/// Settling band of the settling time: 2 %.
pub const SETTLING_BAND: f64 = 0.02;

/// The metric names of a joint without a move (their values are undefined).
const NO_MOVE: Tracking = Tracking {
    peak_tracking_error_rad: 0.0,
    rms_tracking_error_rad: 0.0,
    arrival_error_rad: 0.0,
    overshoot_pct: 0.0,
    settle_1pct_after_arrival_s: None,
};

/// A shaper that moved the reference by more than this fraction of the largest travel shaped it.
pub const SHAPED_FRACTION: f64 = 1e-3;

/// Where the tip angle of a joint comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TipSource {
    /// The plant's true tip (`true_<joint>`, a simulated run).
    True,
    /// The controller's estimate (`yc_<joint>`: a run of the rig knows no better).
    Estimate,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointMetrics {
    pub joint: String,
    /// The column taken as the tip angle.
    pub tip: String,
    pub tip_source: TipSource,
    /// `Some` when the joint was told to hold: judged on regulation, with no steps or moves.
    pub hold: Option<HoldMetrics>,
    /// Every planned move, in time order.
    pub moves: Vec<MoveMetrics>,
    /// The worst over `moves`; `None` without a move.
    pub worst_move: Option<WorstMove>,
    /// The column the steps are measured against: `unshaped_<joint>` or `ref_<joint>`.
    pub step_reference: String,
    /// max |unshaped − ref| over the run when the run has both: how far the range and rate
    /// limits shaped the reference (a `step:` made a ramp).
    pub shaped_by_rad: Option<f64>,
    /// `shaped_by_rad` is more than [`SHAPED_FRACTION`] of the largest travel.
    pub shaped: bool,
    /// Every step of the reference, in time order; empty when the reference makes no step.
    pub steps: Vec<StepMetrics>,
    /// The worst over `steps`, metric by metric; `None` when there is no step.
    pub worst: Option<WorstStep>,
    pub rms_tip_error_rad: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrainMetrics {
    pub name: String,
    /// Start of the settled window (absolute time, s); `None` when some step never settles.
    pub from_s: Option<f64>,
    pub rms: Option<f64>,
    pub peak: Option<f64>,
    /// Start of the window after the planned arrival (s); `None` when some moving joint never
    /// arrives.
    pub after_arrival_from_s: Option<f64>,
    /// RMS of s − s̄ after the planned arrival.
    pub after_arrival_rms: Option<f64>,
    /// The gauge's noise σ from the rig; `None` when not given.
    pub noise_sigma: Option<f64>,
    /// `after_arrival_rms / noise_sigma`.
    pub residual_sigma: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InputMetrics {
    pub name: String,
    pub effort_v2s: f64,
    pub peak_abs_v: f64,
}

/// All metrics of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    pub duration_s: f64,
    pub joints: Vec<JointMetrics>,
    pub strains: Vec<StrainMetrics>,
    pub inputs: Vec<InputMetrics>,
}

/// Is this measurement a strain gauge? (see the module docs)
pub fn is_strain(name: &str, unit: &str) -> bool {
    let n = name.to_ascii_lowercase();
    n.contains("sg") || n.contains("strain") || unit == "1"
}

/// The tip-angle column of each joint: the controlled outputs in rad, in order.
pub fn tip_columns(run: &Run) -> Vec<(String, &[f64])> {
    run.columns
        .iter()
        .zip(&run.data)
        .filter(|(c, _)| matches!(c.role, Role::Controlled(_)) && c.unit == "rad")
        .map(|(c, d)| (c.name.clone(), d.as_slice()))
        .collect()
}

/// The gauges' noise σ by measurement name: `noise_std` of the rig's sensors, in their unit.
pub fn gauge_noise(rig: &model::Rig) -> Vec<(String, f64)> {
    model::sensors::measurement_signals(rig)
        .into_iter()
        .zip(model::sensors::measurement_sensors(rig))
        .map(|(s, sensor)| (s.name, sensor.noise_std))
        .collect()
}

/// The tip angle of joint `j`: its true tip where the run has it, else the j-th tip estimate.
fn tip_of<'a>(run: &'a Run, j: usize, joint: &str) -> Option<(String, &'a [f64], TipSource)> {
    let truth = format!("{}{joint}", "true_");
    let found = run
        .columns
        .iter()
        .zip(&run.data)
        .find(|(c, _)| matches!(c.role, Role::Truth(_)) && c.name == truth && c.unit == "rad");
    match found {
        Some((c, d)) => Some((c.name.clone(), d.as_slice(), TipSource::True)),
        None => tip_columns(run)
            .into_iter()
            .nth(j)
            .map(|(name, d)| (name, d, TipSource::Estimate)),
    }
}

/// Compute every metric of a run, without the gauges' noise.
pub fn evaluate(run: &Run) -> Result<Metrics, EvalError> {
    evaluate_with(run, &[])
}

/// Compute every metric of a run; `noise` holds the σ of the strain gauges by measurement name
/// ([`gauge_noise`]).
pub fn evaluate_with(run: &Run, noise: &[(String, f64)]) -> Result<Metrics, EvalError> {
    let t = run.time();
    if t.len() < 3 {
        return Err(EvalError::TooShort {
            path: run.path.clone(),
            samples: t.len(),
        });
    }
    let dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let integral =
        |f: &dyn Fn(usize) -> f64| -> f64 { dt.iter().enumerate().map(|(k, d)| f(k) * d).sum() };
    let duration = t[t.len() - 1] - t[0];

    let refs: Vec<&[f64]> = (0..run.schema.joints.len())
        .map(|j| run.by_role(Role::Ref(j)).map(|(_, d)| d).unwrap_or(&[]))
        .collect();
    let mut joints = Vec::new();
    for (j, joint) in run.schema.joints.iter().enumerate() {
        let (tip, y, tip_source) = tip_of(run, j, joint).ok_or_else(|| EvalError::NoTip {
            path: run.path.clone(),
            joint: joint.clone(),
            index: j,
        })?;
        let r = refs[j];
        let ise = integral(&|k| (r[k] - y[k]).powi(2));
        let rms_tip_error_rad = (ise / duration).sqrt();
        let unshaped_name = format!("unshaped_{joint}");
        let unshaped = run.column(&unshaped_name);
        let shaped_by_rad = unshaped.map(|u| {
            u.iter()
                .zip(r)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        });
        let mut m = JointMetrics {
            joint: joint.clone(),
            tip,
            tip_source,
            hold: None,
            moves: Vec::new(),
            worst_move: None,
            step_reference: match unshaped {
                Some(_) => unshaped_name,
                None => format!("ref_{joint}"),
            },
            shaped_by_rad,
            shaped: false,
            steps: Vec::new(),
            worst: None,
            rms_tip_error_rad,
        };
        if is_hold(r, y[0], unshaped.is_some()) {
            // Regulation while another joint moves (from the start when none does).
            let from = refs
                .iter()
                .enumerate()
                .filter(|&(i, _)| i != j)
                .filter_map(|(_, r)| first_change(r))
                .min()
                .unwrap_or(0);
            m.hold = Some(hold_metrics(t, y, from));
        } else {
            m.moves = move_metrics(t, r, y);
            // A simulated run starts its reference at the measured joint: its first plateau is
            // where the arm stood (a vertical tip's sag below it), not a move.
            if unshaped.is_some() {
                m.moves.retain(|mv| mv.t_arrival > t[0]);
            }
            m.worst_move = worst_move(&m.moves);
            let travel = m
                .moves
                .iter()
                .fold(0.0_f64, |a, mv| a.max((mv.target - mv.from).abs()));
            m.shaped = shaped_by_rad.is_some_and(|s| s > SHAPED_FRACTION * travel);
            m.steps = step_responses(t, unshaped.unwrap_or(r), y, SETTLING_BAND);
            m.worst = worst_step(&m.steps);
        }
        joints.push(m);
    }

    let window = settled_window(t, &joints);
    // The first piece starts when the slowest joint has settled after its first step.
    let from_s = window.as_ref().map(|_| {
        joints.iter().fold(t[0], |acc, j| match j.steps.first() {
            Some(s) => acc.max(s.t_step + s.settling_time.unwrap_or(0.0)),
            None => acc,
        })
    });
    let arrived = arrived_window(t, &joints);
    let after_from = arrived
        .as_ref()
        .and_then(|w| w.first())
        .map(|piece| t[piece.start]);
    let strains = run
        .columns
        .iter()
        .zip(&run.data)
        .filter(|(c, _)| matches!(c.role, Role::Measurement(_)) && is_strain(&c.name, &c.unit))
        .map(|(c, s)| {
            let (rms, peak) = match &window {
                Some(w) => residual(s, w),
                None => (None, None),
            };
            let after_arrival_rms = arrived.as_ref().and_then(|w| residual(s, w).0);
            let noise_sigma = noise
                .iter()
                .find(|(name, _)| *name == c.name)
                .map(|(_, sigma)| *sigma);
            StrainMetrics {
                name: c.name.clone(),
                from_s,
                rms,
                peak,
                after_arrival_from_s: after_from,
                after_arrival_rms,
                noise_sigma,
                residual_sigma: match (after_arrival_rms, noise_sigma) {
                    (Some(r), Some(sigma)) if sigma > 0.0 => Some(r / sigma),
                    _ => None,
                },
            }
        })
        .collect();

    let inputs = run
        .columns
        .iter()
        .zip(&run.data)
        .filter_map(|(c, u)| match c.role {
            Role::Input(i) => Some((&run.schema.inputs[i].name, u)),
            _ => None,
        })
        .map(|(name, u)| InputMetrics {
            name: name.clone(),
            effort_v2s: integral(&|k| u[k] * u[k]),
            peak_abs_v: u.iter().map(|v| v.abs()).fold(0.0, f64::max),
        })
        .collect();

    Ok(Metrics {
        duration_s: duration,
        joints,
        strains,
        inputs,
    })
}

/// The sample ranges where every joint is settled: for each joint, from the settling instant of
/// each step to the next step (the end of the run after the last); a joint without steps is
/// settled throughout. `None` when some step never settles.
fn settled_window(t: &[f64], joints: &[JointMetrics]) -> Option<Vec<std::ops::Range<usize>>> {
    let n = t.len();
    let mut settled = vec![true; n];
    for j in joints {
        let mut mine = vec![j.steps.is_empty(); n];
        for (i, s) in j.steps.iter().enumerate() {
            let from = s.t_step + s.settling_time?;
            let until = j.steps.get(i + 1).map_or(f64::INFINITY, |next| next.t_step);
            for (k, &tk) in t.iter().enumerate() {
                if tk >= from && tk < until {
                    mine[k] = true;
                }
            }
        }
        for (a, b) in settled.iter_mut().zip(mine) {
            *a &= b;
        }
    }
    Some(pieces(&settled))
}

/// The sample ranges after the planned arrival: where every moving joint is on the plateau of
/// a move it has arrived at (held joints always are). `None` when a joint moves without ever
/// arriving (a reference that never rests).
fn arrived_window(t: &[f64], joints: &[JointMetrics]) -> Option<Vec<std::ops::Range<usize>>> {
    let mut arrived = vec![true; t.len()];
    for j in joints.iter().filter(|j| j.hold.is_none()) {
        if j.moves.is_empty() {
            return None;
        }
        for (k, &tk) in t.iter().enumerate() {
            // On the plateau of the latest move started by tk.
            let on_plateau = j
                .moves
                .iter()
                .rev()
                .find(|mv| mv.t_move <= tk)
                .is_some_and(|mv| tk >= mv.t_arrival);
            arrived[k] &= on_plateau;
        }
    }
    Some(pieces(&arrived))
}

/// The maximal runs of `true` in `mask`.
fn pieces(mask: &[bool]) -> Vec<std::ops::Range<usize>> {
    let n = mask.len();
    let mut pieces = Vec::new();
    let mut k = 0;
    while k < n {
        if mask[k] {
            let start = k;
            while k < n && mask[k] {
                k += 1;
            }
            pieces.push(start..k);
        } else {
            k += 1;
        }
    }
    pieces
}

/// RMS and peak of s − s̄ over the window, s̄ the mean of each piece; `None` for an empty window.
fn residual(s: &[f64], window: &[std::ops::Range<usize>]) -> (Option<f64>, Option<f64>) {
    let (mut sum2, mut peak, mut count) = (0.0, 0.0_f64, 0usize);
    for piece in window {
        let w = &s[piece.clone()];
        let mean = w.iter().sum::<f64>() / w.len() as f64;
        for v in w {
            sum2 += (v - mean).powi(2);
            peak = peak.max((v - mean).abs());
        }
        count += w.len();
    }
    if count == 0 {
        return (None, None);
    }
    (Some((sum2 / count as f64).sqrt()), Some(peak))
}

impl Metrics {
    /// Every scalar metric as `(name, value)`, `None` where undefined (no step, not settled).
    /// Names are `metric[channel]`, stable across runs of the same rig: the keys of robustness
    /// statistics. For every one of them larger is worse.
    pub fn scalars(&self) -> Vec<(String, Option<f64>)> {
        let mut out = Vec::new();
        for j in &self.joints {
            if let Some(h) = &j.hold {
                out.push((
                    format!("hold_excursion_rad[{}]", j.joint),
                    Some(h.excursion_rad),
                ));
                out.push((
                    format!("rms_tip_error_rad[{}]", j.joint),
                    Some(j.rms_tip_error_rad),
                ));
                continue;
            }
            if let Some(w) = &j.worst_move {
                for (name, v) in w.worst.named() {
                    out.push((format!("{name}[{}]", j.joint), v));
                }
            } else {
                for (name, _) in NO_MOVE.named() {
                    out.push((format!("{name}[{}]", j.joint), None));
                }
            }
            let s = j.worst.as_ref();
            out.push((
                format!("rise_time_s[{}]", j.joint),
                s.and_then(|s| s.rise_time),
            ));
            out.push((
                format!("step_overshoot_pct[{}]", j.joint),
                s.map(|s| s.overshoot_pct),
            ));
            out.push((
                format!("settling_time_s[{}]", j.joint),
                s.and_then(|s| s.settling_time),
            ));
            out.push((
                format!("rms_tip_error_rad[{}]", j.joint),
                Some(j.rms_tip_error_rad),
            ));
        }
        for s in &self.strains {
            out.push((format!("residual_strain_rms[{}]", s.name), s.rms));
            out.push((format!("residual_strain_peak[{}]", s.name), s.peak));
            out.push((
                format!("residual_strain_sigma[{}]", s.name),
                s.residual_sigma,
            ));
        }
        for u in &self.inputs {
            out.push((format!("effort_v2s[{}]", u.name), Some(u.effort_v2s)));
            out.push((format!("peak_u_v[{}]", u.name), Some(u.peak_abs_v)));
        }
        out
    }
}
