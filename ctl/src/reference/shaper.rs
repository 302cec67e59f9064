//! Enforcing the artifact's joint range (less a margin) and rate limit on a reference, sample by
//! sample.

use crate::artifact::Artifact;
use crate::guard::GuardLimits;

/// Clamps each joint's reference to its *shaped range* `[joint_min + margin, joint_max − margin]`
/// and limits its change per sample to `rate_max · ts`. Allocation-free per sample; a non-finite
/// input holds the last output.
///
/// The margin keeps the closed loop's overshoot of the joint over its reference inside the
/// fault limits (see [`crate::guard`] for the default, 10 % of the span): a reference at the
/// joint limit is clamped inside it and never trips `JOINT_OUT_OF_RANGE`. A run that starts
/// with the joint between the shaped range and the fault limit starts its reference there (a
/// bumpless start) and the rate limit brings it inside.
#[derive(Debug, Clone)]
pub struct ReferenceShaper {
    fault_lo: Vec<f64>,
    fault_hi: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    max_step: Vec<f64>,
    last: Vec<f64>,
    started: bool,
}

impl ReferenceShaper {
    /// From explicit limits (one entry per joint) and the sampling period, without a margin:
    /// the reference is clamped to `[joint_min, joint_max]` itself.
    pub fn new(joint_min: &[f64], joint_max: &[f64], rate_max: &[f64], ts: f64) -> Self {
        ReferenceShaper {
            fault_lo: joint_min.to_vec(),
            fault_hi: joint_max.to_vec(),
            lo: joint_min.to_vec(),
            hi: joint_max.to_vec(),
            max_step: rate_max.iter().map(|r| r * ts).collect(),
            last: vec![0.0; joint_min.len()],
            started: false,
        }
    }

    /// From the fault limits and a margin per joint (missing entries: 0); a margin of half the
    /// range or more leaves the midpoint.
    pub fn with_margin(
        joint_min: &[f64],
        joint_max: &[f64],
        margin: &[f64],
        rate_max: &[f64],
        ts: f64,
    ) -> Self {
        let mut s = Self::new(joint_min, joint_max, rate_max, ts);
        s.set_margin(margin);
        s
    }

    /// With the limits and period of a (validated) artifact and the default margin of
    /// [`GuardLimits::defaults_for`].
    pub fn from_artifact(a: &Artifact) -> Self {
        let l = &a.limits;
        let margin = GuardLimits::defaults_for(a).reference_margin;
        Self::with_margin(&l.joint_min, &l.joint_max, &margin, &l.rate_max, a.ts)
    }

    /// Keep `margin[j]` rad inside each end of joint j's fault range from now on.
    pub fn set_margin(&mut self, margin: &[f64]) {
        for j in 0..self.lo.len() {
            let m = margin.get(j).copied().unwrap_or(0.0);
            let (a, b) = (self.fault_lo[j], self.fault_hi[j]);
            let mid = 0.5 * (a + b);
            self.lo[j] = (a + m).min(mid);
            self.hi[j] = (b - m).max(mid);
        }
    }

    /// The fault range per joint, the margin not taken off.
    pub fn fault_range(&self) -> (&[f64], &[f64]) {
        (&self.fault_lo, &self.fault_hi)
    }

    /// The shaped range per joint: the reference's targets are clamped to `[lo[j], hi[j]]`.
    pub fn range(&self) -> (&[f64], &[f64]) {
        (&self.lo, &self.hi)
    }

    /// Start rate limiting from `position` (e.g. the measured joint angles), clamped to the fault
    /// range (not the shaped one, so that the start is bumpless).
    pub fn reset(&mut self, position: &[f64]) {
        for (j, last) in self.last.iter_mut().enumerate() {
            let p = position.get(j).copied().unwrap_or(0.0);
            let p = if p.is_finite() { p } else { 0.0 };
            *last = p.max(self.fault_lo[j]).min(self.fault_hi[j]);
        }
        self.started = true;
    }

    /// Shape one sample. Without a prior `reset`, the first sample is only clamped.
    pub fn shape(&mut self, r: &[f64], out: &mut [f64]) {
        for j in 0..self.last.len().min(r.len()).min(out.len()) {
            let last = self.last[j];
            let target = if r[j].is_finite() {
                r[j].max(self.lo[j]).min(self.hi[j])
            } else if self.started {
                last
            } else {
                0.0f64.max(self.lo[j]).min(self.hi[j])
            };
            let v = if self.started {
                let d = self.max_step[j];
                last + (target - last).max(-d).min(d)
            } else {
                target
            };
            self.last[j] = v;
            out[j] = v;
        }
        self.started = true;
    }

    /// The last shaped value per joint.
    pub fn last(&self) -> &[f64] {
        &self.last
    }
}
