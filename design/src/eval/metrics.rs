//! The evaluation metrics of one run.
//!
//! Per joint j, with the reference r_j (`ref_<joint>`) and the tip angle y_j (the j-th controlled
//! output in rad, `yc_…`):
//! - the step metrics of every step of the reference ([`step_responses`]: each constant
//!   plateau after a change is one step) with a 2 % band, and their worst ([`worst_step`]);
//! - RMS tip error √(Σ (r_j − y_j)²·Δt / Σ Δt) over the whole run (Δt_k = t_{k+1} − t_k).
//!
//! Per strain gauge (a measurement whose name contains `sg` or `strain`, or whose unit is `1`),
//! over the settled windows — the samples where every joint that makes a step has settled after
//! its latest step and not yet started the next: RMS and peak of s − s̄, with s̄ the mean of each
//! contiguous piece of the window (so that the static bending of a vertical arm, which changes
//! with the pose, is not counted as vibration).
//!
//! Per input u_i: control effort Σ u_i²·Δt (V²·s) and peak |u_i| (V).

use super::EvalError;
use super::step::{StepMetrics, WorstStep, step_responses, worst_step};
use crate::run::{Role, Run};
use serde::Serialize;

/// Settling band of the settling time: 2 %.
pub const SETTLING_BAND: f64 = 0.02;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointMetrics {
    pub joint: String,
    /// The column taken as the tip angle.
    pub tip: String,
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

/// Compute every metric of a run.
pub fn evaluate(run: &Run) -> Result<Metrics, EvalError> {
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

    let tips = tip_columns(run);
    let mut joints = Vec::new();
    for (j, joint) in run.schema.joints.iter().enumerate() {
        let (tip, y) = tips.get(j).ok_or_else(|| EvalError::NoTip {
            path: run.path.clone(),
            joint: joint.clone(),
            index: j,
        })?;
        let r = run.by_role(Role::Ref(j)).map(|(_, d)| d).unwrap_or(&[]);
        let ise = integral(&|k| (r[k] - y[k]).powi(2));
        let steps = step_responses(t, r, y, SETTLING_BAND);
        joints.push(JointMetrics {
            joint: joint.clone(),
            tip: tip.clone(),
            worst: worst_step(&steps),
            steps,
            rms_tip_error_rad: (ise / duration).sqrt(),
        });
    }

    let window = settled_window(t, &joints);
    // The first piece starts when the slowest joint has settled after its first step.
    let from_s = window.as_ref().map(|_| {
        joints.iter().fold(t[0], |acc, j| match j.steps.first() {
            Some(s) => acc.max(s.t_step + s.settling_time.unwrap_or(0.0)),
            None => acc,
        })
    });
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
            StrainMetrics {
                name: c.name.clone(),
                from_s,
                rms,
                peak,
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
    let mut pieces = Vec::new();
    let mut k = 0;
    while k < n {
        if settled[k] {
            let start = k;
            while k < n && settled[k] {
                k += 1;
            }
            pieces.push(start..k);
        } else {
            k += 1;
        }
    }
    Some(pieces)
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
            let s = j.worst.as_ref();
            out.push((
                format!("rise_time_s[{}]", j.joint),
                s.and_then(|s| s.rise_time),
            ));
            out.push((
                format!("overshoot_pct[{}]", j.joint),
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
        }
        for u in &self.inputs {
            out.push((format!("effort_v2s[{}]", u.name), Some(u.effort_v2s)));
            out.push((format!("peak_u_v[{}]", u.name), Some(u.peak_abs_v)));
        }
        out
    }
}
