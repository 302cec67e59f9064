//! Enforcing the artifact's joint range and rate limit on a reference, sample by sample.

use crate::artifact::Artifact;

/// Clamps each joint's reference to `[joint_min, joint_max]` and limits its change per sample to
/// `rate_max · ts`. Allocation-free per sample; a non-finite input holds the last output.
#[derive(Debug, Clone)]
pub struct ReferenceShaper {
    lo: Vec<f64>,
    hi: Vec<f64>,
    max_step: Vec<f64>,
    last: Vec<f64>,
    started: bool,
}

impl ReferenceShaper {
    /// From explicit limits (one entry per joint) and the sampling period.
    pub fn new(joint_min: &[f64], joint_max: &[f64], rate_max: &[f64], ts: f64) -> Self {
        ReferenceShaper {
            lo: joint_min.to_vec(),
            hi: joint_max.to_vec(),
            max_step: rate_max.iter().map(|r| r * ts).collect(),
            last: vec![0.0; joint_min.len()],
            started: false,
        }
    }

    /// With the limits and period of a (validated) artifact.
    pub fn from_artifact(a: &Artifact) -> Self {
        let l = &a.limits;
        Self::new(&l.joint_min, &l.joint_max, &l.rate_max, a.ts)
    }

    /// Start rate limiting from `position` (e.g. the measured joint angles), clamped to range.
    pub fn reset(&mut self, position: &[f64]) {
        for (j, last) in self.last.iter_mut().enumerate() {
            let p = position.get(j).copied().unwrap_or(0.0);
            let p = if p.is_finite() { p } else { 0.0 };
            *last = p.max(self.lo[j]).min(self.hi[j]);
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
