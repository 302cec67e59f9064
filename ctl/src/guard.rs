//! Guards that do not depend on the controller being right: they look only at the shaped
//! reference, the raw joint-angle measurements and whether the output is saturated, never at
//! the estimate, so that a wrong controller (a wrong sign, a forged gain, a model of another
//! rig) still ends in a fault with the safe output long before an end stop.
//!
//! - **Reference margin**: the [`crate::ReferenceShaper`] clamps each joint's reference to
//!   `[joint_min + margin, joint_max − margin]`, so that the closed loop's overshoot of the joint
//!   over its reference stays inside the fault limits (`JOINT_OUT_OF_RANGE`): a reference at the
//!   limit is clamped inside it and never faults.
//! - **Following error** (as LinuxCNC's `FERROR`): e_j = r_j − θ_j, the shaped reference less the
//!   measured joint angle; `FOLLOWING_ERROR` when |e_j| stays above `following_error_max[j]` for
//!   longer than `following_error_time`.
//! - **Divergence**: `DIVERGENCE` when an input stays saturated on the same side for
//!   `divergence_time` and meanwhile max_j |e_j| grew by more than `divergence_growth`. While
//!   the output is saturated the reference moves by at most `rate_max·divergence_time`; an error
//!   that grows by more means the joint moved *away* from its reference at full output, which a
//!   controller that is right for the plant does not do.
//!
//! The joint error, not the tip error: the tip angle is known only through the estimator, i.e.
//! through the very controller the guard must not trust.
//!
//! # Defaults ([`GuardLimits::defaults_for`])
//!
//! Measured with `design simulate` on the shipped 1DOF designs (horizontal, fast, vertical) and
//! the 2DOF horizontal design, payload 0–0.3 kg, 2–4 plant modes, steps, moves, sines and full
//! reversals (`square:2.25,0.2`) at the designs' rate limit: the joint overshoots its reference by
//! up to 0.25 rad (5 % of a 5 rad span), the following error reaches 0.47 rad (a 4 rad reversal
//! at 2 rad/s with 0.3 kg: a lag of ~0.24 s), and no rate-limited reference saturates the output.
//! On the 1DOF rig 10 V drives the joint at 5.5 rad/s (b_u/c of `model::actuator`: 3.6 N·m/V over
//! 6.48 N·m·s/rad); the 2DOF elbow (gm30) at 14 rad/s.
//!
//! - `reference_margin` = 10 % of the joint's span (0.5 rad on ±2.5 rad): twice the overshoot
//!   measured.
//! - `following_error_max` = min(0.5 s · rate_max, 20 % of the span) (1.0 rad for 2 rad/s on
//!   ±2.5 rad): twice the largest error measured; a joint that lags its reference by more than
//!   half a second of its fastest motion is not following it.
//! - `following_error_time` = 20 ms: filters a single glitch, no more (LinuxCNC trips at once).
//!   A runaway at full speed from rest trips by 1.0 rad + 5.5 rad/s · 20 ms ≈ 1.1 rad on the
//!   1DOF rig, 0.8 rad + 14 rad/s · 20 ms ≈ 1.1 rad on the elbow: well inside 90 % of the range.
//! - `divergence_time` = 50 ms and `divergence_growth` = max rate_max · 50 ms + 0.05 rad (0.15 rad
//!   at 2 rad/s): the reference's own motion plus 100 times the pot's noise. A runaway at 5.5 rad/s
//!   grows its error by 0.28 rad in that time.
//!
//! The lab will own these numbers (a `[safety]` section of the rig file); until then the
//! defaults are derived from the artifact's joint range, rate limit and period.

use crate::artifact::Artifact;
use crate::error::CtlError;
use crate::runtime::Fault;

/// The guards' parameters, one entry per joint where a vector. `f64::INFINITY` turns the
/// following-error bound of a joint or the divergence guard off.
#[derive(Debug, Clone, PartialEq)]
pub struct GuardLimits {
    /// Distance the shaped reference keeps from each end of the joint's fault range, rad.
    pub reference_margin: Vec<f64>,
    /// Largest |shaped reference − measured joint angle| per joint, rad.
    pub following_error_max: Vec<f64>,
    /// How long the following error may stay above its bound, s (0: trip at once).
    pub following_error_time: f64,
    /// How long an input must stay saturated on one side before the divergence check, s.
    pub divergence_time: f64,
    /// Growth of the largest joint error over that saturation that counts as diverging, rad.
    pub divergence_growth: f64,
}

/// Fraction of a joint's span kept as reference margin at each end.
pub const MARGIN_FRACTION: f64 = 0.10;
/// The lag behind the reference's fastest motion that bounds the following error, s.
pub const LAG_TIME: f64 = 0.5;
/// Largest following-error bound as a fraction of the joint's span.
pub const FOLLOWING_ERROR_FRACTION: f64 = 0.20;
/// Default `following_error_time`, s.
pub const FOLLOWING_ERROR_TIME: f64 = 0.02;
/// Default `divergence_time`, s.
pub const DIVERGENCE_TIME: f64 = 0.05;
/// Error growth beyond the reference's own motion that counts as diverging, rad.
pub const DIVERGENCE_SLACK: f64 = 0.05;

impl GuardLimits {
    /// The conservative defaults of the module doc, from the artifact's joint range, rate limit
    /// and period.
    pub fn defaults_for(a: &Artifact) -> GuardLimits {
        let l = &a.limits;
        let span = |j: usize| l.joint_max[j] - l.joint_min[j];
        let nj = l.joint_min.len();
        let rate = l.rate_max.iter().copied().fold(0.0, f64::max);
        GuardLimits {
            reference_margin: (0..nj).map(|j| MARGIN_FRACTION * span(j)).collect(),
            following_error_max: (0..nj)
                .map(|j| (LAG_TIME * l.rate_max[j]).min(FOLLOWING_ERROR_FRACTION * span(j)))
                .collect(),
            following_error_time: FOLLOWING_ERROR_TIME,
            divergence_time: DIVERGENCE_TIME,
            divergence_growth: rate * DIVERGENCE_TIME + DIVERGENCE_SLACK,
        }
    }

    /// The guards for `a` on a rig: the rig's `[safety]` bounds where the lab set them, the
    /// default rule ([`GuardLimits::defaults_for`]) for the rest.
    pub fn for_rig(a: &Artifact, env: &model::config::Envelope) -> GuardLimits {
        let mut g = GuardLimits::defaults_for(a);
        if let Some(m) = &env.reference_margin {
            g.reference_margin = m.clone();
        }
        if let Some(f) = &env.following_error {
            g.following_error_max = f.clone();
        }
        if let Some(t) = env.following_time {
            g.following_error_time = t;
        }
        if let Some(t) = env.divergence_time {
            g.divergence_time = t;
        }
        g
    }

    /// No margin, no following-error bound, no divergence guard: for comparisons and for test
    /// controllers that do not follow a reference, never for a rig.
    pub fn disabled(joints: usize) -> GuardLimits {
        GuardLimits {
            reference_margin: vec![0.0; joints],
            following_error_max: vec![f64::INFINITY; joints],
            following_error_time: 0.0,
            divergence_time: f64::INFINITY,
            divergence_growth: 0.0,
        }
    }

    /// Every value usable with `a`'s joints and range; the error names the field, the joint
    /// and the value.
    pub fn check(&self, a: &Artifact) -> Result<(), CtlError> {
        self.check_range(&a.limits.joint_min, &a.limits.joint_max)
    }

    /// [`GuardLimits::check`] against explicit joint ranges.
    pub fn check_range(&self, joint_min: &[f64], joint_max: &[f64]) -> Result<(), CtlError> {
        let nj = joint_min.len();
        let bad = |field: &str, what: String| {
            Err(CtlError::Invalid(format!("guard limits: {field} {what}")))
        };
        for (field, v) in [
            ("reference_margin", &self.reference_margin),
            ("following_error_max", &self.following_error_max),
        ] {
            if v.len() != nj {
                return bad(
                    field,
                    format!("has {} entries, the controller {nj} joints", v.len()),
                );
            }
        }
        for j in 0..nj {
            let (m, span) = (self.reference_margin[j], joint_max[j] - joint_min[j]);
            if !(m.is_finite() && m >= 0.0 && 2.0 * m < span) {
                return bad(
                    "reference_margin",
                    format!(
                        "of joint {} = {m} rad: expected ≥ 0 and less than half the joint range \
                         ({span} rad)",
                        j + 1
                    ),
                );
            }
            let e = self.following_error_max[j];
            if e.is_nan() || e <= 0.0 {
                return bad(
                    "following_error_max",
                    format!("of joint {} = {e} rad: expected > 0 (inf: off)", j + 1),
                );
            }
        }
        let time = |field: &str, v: f64, inf_ok: bool| {
            if v >= 0.0 && (v.is_finite() || (inf_ok && v == f64::INFINITY)) {
                Ok(())
            } else {
                bad(field, format!("= {v} s: expected a time ≥ 0 s"))
            }
        };
        time("following_error_time", self.following_error_time, false)?;
        time("divergence_time", self.divergence_time, true)?;
        if self.divergence_time <= 0.0 {
            return bad(
                "divergence_time",
                format!("= {} s: expected > 0 (inf: off)", self.divergence_time),
            );
        }
        let g = self.divergence_growth;
        if !(g.is_finite() && g >= 0.0) {
            return bad("divergence_growth", format!("= {g} rad: expected ≥ 0"));
        }
        Ok(())
    }
}

/// Samples in `t` seconds at period `ts` (`u64::MAX`, never reached, for ∞).
fn samples(t: f64, ts: f64) -> u64 {
    let n = (t / ts).round();
    if n >= u64::MAX as f64 {
        u64::MAX
    } else {
        n as u64
    }
}

/// The guards' state over a run. Allocates in [`Guards::new`] only; `check` is bounded by the
/// numbers of joints and inputs.
#[derive(Debug, Clone)]
pub(crate) struct Guards {
    limits: GuardLimits,
    ts: f64,
    /// Trip when the error has been above its bound for more than this many samples.
    fe_samples: u64,
    /// Check the growth once an input has been saturated for this many samples.
    div_samples: u64,
    /// Per joint: consecutive samples above the bound.
    fe_count: Vec<u64>,
    /// Per input: the side it is saturated on (0: not), for how many samples, and the largest
    /// joint error when it started.
    sat_side: Vec<i8>,
    sat_count: Vec<u64>,
    sat_anchor: Vec<f64>,
}

impl Guards {
    pub(crate) fn new(limits: GuardLimits, ts: f64, inputs: usize) -> Guards {
        let nj = limits.following_error_max.len();
        let mut g = Guards {
            fe_samples: samples(limits.following_error_time, ts),
            div_samples: samples(limits.divergence_time, ts).max(1),
            limits,
            ts,
            fe_count: vec![0; nj],
            sat_side: vec![0; inputs],
            sat_count: vec![0; inputs],
            sat_anchor: vec![0.0; inputs],
        };
        g.reset();
        g
    }

    pub(crate) fn limits(&self) -> &GuardLimits {
        &self.limits
    }

    /// Forget the history (a new run).
    pub(crate) fn reset(&mut self) {
        self.fe_count.fill(0);
        self.sat_side.fill(0);
        self.sat_count.fill(0);
        self.sat_anchor.fill(0.0);
    }

    /// One sample after a good controller step: shaped reference `r`, measurements `y` (joint
    /// j's angle is `y[joint_meas[j]]`), the saturation of each input (+1, −1, 0).
    pub(crate) fn check(
        &mut self,
        r: &[f64],
        y: &[f64],
        joint_meas: &[usize],
        sat: &[i8],
    ) -> Result<(), Fault> {
        let mut worst = (0usize, 0.0f64);
        let mut tripped: Option<Fault> = None;
        for (j, (&rj, &k)) in r.iter().zip(joint_meas).enumerate() {
            let e = rj - y[k];
            if e.abs() > worst.1.abs() || j == 0 {
                worst = (j, e);
            }
            let bound = self.limits.following_error_max[j];
            if e.abs() > bound {
                self.fe_count[j] = self.fe_count[j].saturating_add(1);
                if self.fe_count[j] > self.fe_samples && tripped.is_none() {
                    tripped = Some(Fault::FollowingError {
                        joint: j,
                        error: e,
                        bound,
                        time: self.fe_count[j] as f64 * self.ts,
                    });
                }
            } else {
                self.fe_count[j] = 0;
            }
        }
        if let Some(f) = tripped {
            return Err(f);
        }
        let size = worst.1.abs();
        for (i, &s) in sat.iter().enumerate() {
            if s == 0 || s != self.sat_side[i] {
                self.sat_side[i] = s;
                self.sat_count[i] = u64::from(s != 0);
                self.sat_anchor[i] = size;
                continue;
            }
            self.sat_count[i] = self.sat_count[i].saturating_add(1);
            let growth = size - self.sat_anchor[i];
            if self.sat_count[i] >= self.div_samples && growth > self.limits.divergence_growth {
                return Err(Fault::Divergence {
                    joint: worst.0,
                    error: worst.1,
                    growth,
                    time: self.sat_count[i] as f64 * self.ts,
                });
            }
        }
        Ok(())
    }
}
