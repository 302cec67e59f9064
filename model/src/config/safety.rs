//! The lab-owned safety envelope of a rig: the `[safety]` section of the rig file, with the joint
//! ranges, DAC ranges, sensor ranges and payload range of the rest of the file.
//!
//! The rig file is owned by the lab; `rtd` computes its guards from [`Envelope`], and a `ctl.bin`
//! may only narrow it (`ctl::verify`). Every value has a conservative default, so a rig file
//! without `[safety]` still has a complete envelope:
//!
//! ```toml
//! [safety]
//! u_max = 10.0             # V: |u| ≤ u_max, inside the DAC range (default: the DAC range)
//! rate_max = 2.0           # rad/s: largest reference rate, one number or one per joint
//! accel_max = 20.0         # rad/s²: largest reference acceleration
//! reference_margin = 0.5   # rad: references stay this far inside the joint range
//! following_error = 1.0    # rad: |reference − joint angle| bound, one number or per joint
//! following_time = 0.02    # s the following error may stay above its bound
//! divergence_time = 0.05   # s of saturated output with a growing error that trip the guard
//! ```
//!
//! The four guard keys are optional: without them the daemon's guards use `ctl::GuardLimits`'s
//! rule (10 % of the joint span, min(0.5 s · rate_max, 20 % of the span), 20 ms, 50 ms).

use super::raw::{PerJoint, RawSafety};
use super::{Joint, Rig};
use crate::ModelError;
use std::path::Path;

/// Defaults of the `[safety]` limit keys; the guard keys default to `ctl::GuardLimits`'s rule,
/// which derives them from the controller's joint range, rate limit and period.
pub const DEFAULT_RATE_MAX: f64 = 2.0;
pub const DEFAULT_ACCEL_MAX: f64 = 20.0;

/// The validated `[safety]` section; vectors have one entry per joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Safety {
    /// |u| ≤ u_max, V (never wider than the DAC range).
    pub u_max: Vec<f64>,
    pub rate_max: Vec<f64>,
    pub accel_max: Vec<f64>,
    /// The guards' rig-owned bounds (None: `ctl::GuardLimits`'s default rule).
    pub reference_margin: Option<Vec<f64>>,
    pub following_error: Option<Vec<f64>>,
    pub following_time: Option<f64>,
    pub divergence_time: Option<f64>,
}

/// Everything the daemon enforces, whatever the controller says. Vectors run over inputs
/// (= joints), joints, or measurements (pots, tachos, strain gauges: `sensors` order).
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Output range per input, V: the DAC range narrowed by `safety.u_max`.
    pub u_min: Vec<f64>,
    pub u_max: Vec<f64>,
    /// Fault limits of the joint angles, rad (`joints[].range`).
    pub joint_min: Vec<f64>,
    pub joint_max: Vec<f64>,
    /// References are kept this far inside the fault limits, rad (None: the guards' default).
    pub reference_margin: Option<Vec<f64>>,
    pub rate_max: Vec<f64>,
    pub accel_max: Vec<f64>,
    /// What each sensor can measure: its ADC range over its gain, in the measurement's unit.
    pub y_min: Vec<f64>,
    pub y_max: Vec<f64>,
    /// Payloads the rig is built for, kg: [0, payload_max].
    pub payload_max: f64,
    pub following_error: Option<Vec<f64>>,
    pub following_time: Option<f64>,
    pub divergence_time: Option<f64>,
}

impl Rig {
    /// The rig's safety envelope.
    pub fn envelope(&self) -> Envelope {
        let (y_min, y_max) = crate::sensors::measurement_sensors(self)
            .iter()
            .map(|s| measurable(s.adc_range, s.gain))
            .unzip();
        Envelope {
            u_min: (self.joints.iter().zip(&self.safety.u_max))
                .map(|(j, &u)| j.dac.range[0].max(-u))
                .collect(),
            u_max: (self.joints.iter().zip(&self.safety.u_max))
                .map(|(j, &u)| j.dac.range[1].min(u))
                .collect(),
            joint_min: self.joints.iter().map(|j| j.range[0]).collect(),
            joint_max: self.joints.iter().map(|j| j.range[1]).collect(),
            reference_margin: self.safety.reference_margin.clone(),
            rate_max: self.safety.rate_max.clone(),
            accel_max: self.safety.accel_max.clone(),
            y_min,
            y_max,
            payload_max: self.payload_max,
            following_error: self.safety.following_error.clone(),
            following_time: self.safety.following_time,
            divergence_time: self.safety.divergence_time,
        }
    }
}

/// The quantity range a sensor with this ADC range and gain (V per unit) can report.
pub fn measurable(adc_range: [f64; 2], gain: f64) -> (f64, f64) {
    let (a, b) = (adc_range[0] / gain, adc_range[1] / gain);
    (a.min(b), a.max(b))
}

fn per_joint(
    v: &Option<PerJoint>,
    default: f64,
    n: usize,
    file: &Path,
    field: &str,
) -> Result<Vec<f64>, ModelError> {
    let values = match v {
        None => vec![default; n],
        Some(PerJoint::One(x)) => vec![*x; n],
        Some(PerJoint::Each(xs)) if xs.len() == n => xs.clone(),
        Some(PerJoint::Each(xs)) => {
            return Err(ModelError::field(
                file,
                field,
                format!("{} values", xs.len()),
                format!("one number, or one per joint ({n})"),
            ));
        }
    };
    for (k, x) in values.iter().enumerate() {
        positive(file, &format!("{field}[{k}]"), *x)?;
    }
    Ok(values)
}

fn optional_per_joint(
    v: &Option<PerJoint>,
    n: usize,
    file: &Path,
    field: &str,
) -> Result<Option<Vec<f64>>, ModelError> {
    v.as_ref()
        .map(|_| per_joint(v, 0.0, n, file, field))
        .transpose()
}

fn optional_positive(file: &Path, field: &str, x: Option<f64>) -> Result<Option<f64>, ModelError> {
    if let Some(x) = x {
        positive(file, field, x)?;
    }
    Ok(x)
}

fn positive(file: &Path, field: &str, x: f64) -> Result<(), ModelError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(ModelError::field(file, field, x, "a finite number > 0"))
    }
}

/// Stage two of `[safety]`, against the rig's joints (already validated).
pub(super) fn build(
    raw: Option<&RawSafety>,
    joints: &[Joint],
    file: &Path,
) -> Result<Safety, ModelError> {
    let empty = RawSafety {
        u_max: None,
        rate_max: None,
        accel_max: None,
        reference_margin: None,
        following_error: None,
        following_time: None,
        divergence_time: None,
    };
    let r = raw.unwrap_or(&empty);
    let n = joints.len();
    let dac_max = joints
        .iter()
        .map(|j| j.dac.range[0].abs().max(j.dac.range[1].abs()))
        .fold(0.0, f64::max);
    let u_max = per_joint(&r.u_max, dac_max, n, file, "safety.u_max")?;
    let margin = optional_per_joint(&r.reference_margin, n, file, "safety.reference_margin")?;
    for (k, j) in joints.iter().enumerate() {
        // The reference range [lo + margin, hi − margin] must still hold the start position 0.
        let Some(m) = margin.as_ref().map(|m| m[k]) else {
            break;
        };
        if m >= -j.range[0] || m >= j.range[1] {
            return Err(ModelError::field(
                file,
                format!("safety.reference_margin[{k}]"),
                m,
                format!(
                    "a margin that leaves 0 rad inside joint {} range [{}, {}]",
                    k + 1,
                    j.range[0],
                    j.range[1]
                ),
            ));
        }
    }
    Ok(Safety {
        u_max,
        rate_max: per_joint(&r.rate_max, DEFAULT_RATE_MAX, n, file, "safety.rate_max")?,
        accel_max: per_joint(&r.accel_max, DEFAULT_ACCEL_MAX, n, file, "safety.accel_max")?,
        reference_margin: margin,
        following_error: optional_per_joint(&r.following_error, n, file, "safety.following_error")?,
        following_time: optional_positive(file, "safety.following_time", r.following_time)?,
        divergence_time: optional_positive(file, "safety.divergence_time", r.divergence_time)?,
    })
}
