//! The evaluation metrics of one run.
//!
//! Per joint j, with the reference r_j (`ref_<joint>`) and the tip angle y_j (the j-th controlled
//! output in rad, `yc_…`):
//! - the step metrics of [`step_metrics`] with a 2 % band;
//! - RMS tip error √(Σ (r_j − y_j)²·Δt / Σ Δt) over the whole run (Δt_k = t_{k+1} − t_k).
//!
//! Per strain gauge (a measurement whose name contains `sg` or `strain`, or whose unit is `1`),
//! over the window after the last joint has settled: RMS and peak of s − s̄ (s̄ the window mean, so
//! that the static bending of a vertical arm is not counted as vibration).
//!
//! Per input u_i: control effort Σ u_i²·Δt (V²·s) and peak |u_i| (V).

use super::EvalError;
use super::step::{StepMetrics, step_metrics};
use crate::run::{Role, Run};
use serde::Serialize;

/// Settling band of the settling time: 2 %.
pub const SETTLING_BAND: f64 = 0.02;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointMetrics {
    pub joint: String,
    /// The column taken as the tip angle.
    pub tip: String,
    /// `None` when the reference makes no step.
    pub step: Option<StepMetrics>,
    pub rms_tip_error_rad: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrainMetrics {
    pub name: String,
    /// Start of the window (absolute time, s); `None` when some joint never settles.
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
        joints.push(JointMetrics {
            joint: joint.clone(),
            tip: tip.clone(),
            step: step_metrics(t, r, y, SETTLING_BAND),
            rms_tip_error_rad: (ise / duration).sqrt(),
        });
    }

    // The window of residual vibration starts when the slowest joint has settled.
    let settled_at = joints.iter().try_fold(t[0], |acc, j| match &j.step {
        None => Some(acc),
        Some(s) => s.settling_time.map(|ts| acc.max(s.t_step + ts)),
    });
    let strains = run
        .columns
        .iter()
        .zip(&run.data)
        .filter(|(c, _)| matches!(c.role, Role::Measurement(_)) && is_strain(&c.name, &c.unit))
        .map(|(c, s)| {
            let window = settled_at.map(|from| {
                let w: Vec<f64> = t
                    .iter()
                    .zip(s)
                    .filter(|(tk, _)| **tk >= from)
                    .map(|(_, v)| *v)
                    .collect();
                let mean = w.iter().sum::<f64>() / w.len().max(1) as f64;
                let rms = (w.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
                    / w.len().max(1) as f64)
                    .sqrt();
                let peak = w.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max);
                (rms, peak)
            });
            StrainMetrics {
                name: c.name.clone(),
                from_s: settled_at,
                rms: window.map(|w| w.0),
                peak: window.map(|w| w.1),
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

impl Metrics {
    /// Every scalar metric as `(name, value)`, `None` where undefined (no step, not settled).
    /// Names are `metric[channel]`, stable across runs of the same rig: the keys of robustness
    /// statistics. For every one of them larger is worse.
    pub fn scalars(&self) -> Vec<(String, Option<f64>)> {
        let mut out = Vec::new();
        for j in &self.joints {
            let s = j.step.as_ref();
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
