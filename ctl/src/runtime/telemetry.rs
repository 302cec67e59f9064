//! Read-only views of the controller for telemetry and inspection.

use super::{Controller, Fault};
use crate::artifact::Artifact;
use crate::payload::PayloadEstimator;

impl Controller {
    /// x̂(t|t) of the latest step.
    pub fn estimate(&self) -> &[f64] {
        &self.xf
    }

    /// x̂(t+1|t), the prediction the next step starts from.
    pub fn prediction(&self) -> &[f64] {
        &self.xp
    }

    /// The integral state z(t) used in the latest control (empty without integral action).
    pub fn integral(&self) -> &[f64] {
        &self.z_used
    }

    /// The integral state z(t+1) the next step will use.
    pub fn integral_next(&self) -> &[f64] {
        &self.z
    }

    /// The scheduling point (one value per axis, clamped to its grid).
    pub fn scheduling_point(&self) -> &[f64] {
        &self.s_point[..self.sched.grids.len()]
    }

    /// Controlled outputs c_c·x̂(t|t): joint positions then velocities.
    pub fn controlled(&self) -> &[f64] {
        &self.yc
    }

    /// The voltages applied in the latest step (0 after a fault).
    pub fn last_u(&self) -> &[f64] {
        &self.u
    }

    /// The unsaturated control v of the latest good step.
    pub fn last_u_unsaturated(&self) -> &[f64] {
        &self.v
    }

    /// Per input: +1 saturated high, −1 low, 0 not, in the latest good step.
    pub fn saturation(&self) -> &[i8] {
        &self.sat
    }

    /// One bit per fault cause of the latest step ([`crate::fault_bits`]); 0 after a good step.
    pub fn fault_word(&self) -> u32 {
        self.fault_word
    }

    /// The online estimate of the payload, kg (the scheduled payload without an estimator).
    pub fn payload_estimate(&self) -> f64 {
        self.payload_est
            .as_ref()
            .map_or(self.payload, PayloadEstimator::estimate)
    }

    /// The estimate's confidence in [0, 1] (0 without an estimator).
    pub fn payload_confidence(&self) -> f64 {
        self.payload_est
            .as_ref()
            .map_or(0.0, PayloadEstimator::confidence)
    }

    /// The estimator, if the artifact has one.
    pub fn payload_estimator(&self) -> Option<&PayloadEstimator> {
        self.payload_est.as_ref()
    }

    /// Steps called so far (good or faulted).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The interpolated controller's matrices at the current scheduling point, as
    /// `(name, row-major values)`; for inspection and tests.
    pub fn current(&self, name: &str) -> Option<&[f64]> {
        let l = &self.sched.layout;
        let r = match name {
            "a_d" => &l.a_d,
            "b_d" => &l.b_d,
            "c_m" => &l.c_m,
            "c_c" => &l.c_c,
            "k_est" => &l.k_est,
            "k_c" => &l.k_c,
            "k_z" => &l.k_z,
            "n_x" => &l.n_x,
            "n_u" => &l.n_u,
            "ff_x" => &l.ff_x,
            "ff_u" => &l.ff_u,
            "x0" => &l.x0,
            "u0" => &l.u0,
            "y0" => &l.y0,
            _ => return None,
        };
        Some(&self.cur[r.clone()])
    }

    /// A fault in words, with channel names from the artifact (allocates: not for the RT loop).
    pub fn describe_fault(a: &Artifact, f: Fault) -> String {
        let chan = |k: usize| {
            a.measurements
                .get(k)
                .map_or(format!("#{k}"), |s| format!("{} ({})", s.name, s.unit))
        };
        match f {
            Fault::NonFiniteMeasurement { channel, value } => {
                format!("measurement {} is not finite: {value}", chan(channel))
            }
            Fault::MeasurementOutOfRange { channel, value } => format!(
                "measurement {} = {value} is outside [{}, {}]",
                chan(channel),
                a.limits.y_min.get(channel).copied().unwrap_or(f64::NAN),
                a.limits.y_max.get(channel).copied().unwrap_or(f64::NAN)
            ),
            Fault::JointOutOfRange { joint, value } => format!(
                "joint {} angle {value} rad is outside [{}, {}]",
                joint + 1,
                a.limits.joint_min.get(joint).copied().unwrap_or(f64::NAN),
                a.limits.joint_max.get(joint).copied().unwrap_or(f64::NAN)
            ),
            Fault::FollowingError {
                joint,
                error,
                bound,
                time,
            } => format!(
                "joint {} is {error:.3} rad from its reference, beyond the following-error bound \
                 ±{bound} rad for {time:.3} s",
                joint + 1
            ),
            Fault::Divergence {
                joint,
                error,
                growth,
                time,
            } => format!(
                "diverging: the output was saturated for {time:.3} s while the error of joint {} \
                 grew by {growth:.3} rad to {error:.3} rad",
                joint + 1
            ),
            other => other.to_string(),
        }
    }
}
