//! The controller as a rig sees it each sample: the reference sampled at the controller's time
//! (with its derivatives for the model feedforward, or convolved with an input shaper: see
//! [`Feedforward`]), shaped by the joint range (less the guards' margin) and rate limits, then
//! the controller step, then the guards of [`crate::guard`] (following error, divergence), on by default with
//! [`GuardLimits::defaults_for`]. `design simulate` and `rtd` both run exactly this
//! (allocation-free after [`Runner::new`]), which is what makes a simulation and an experiment
//! comparable.

use crate::feedforward::{Feedforward, check_planned_input, closed_loop_modes, shaper_impulses};
use crate::guard::{GuardLimits, Guards};
use crate::runtime::SliceKind;
use crate::{Artifact, Controller, CtlError, Fault, Reference, ReferenceShaper};

/// Reference, shaper and controller of one run. Allocates in [`Runner::new`] only.
#[derive(Debug, Clone)]
pub struct Runner {
    ctl: Controller,
    reference: Reference,
    shaper: ReferenceShaper,
    guards: Guards,
    joint_meas: Vec<usize>,
    /// A fixed target set by an operator command; replaces `reference` once `has_target`.
    target: Vec<f64>,
    has_target: bool,
    r_raw: Vec<f64>,
    r: Vec<f64>,
    feedforward: Feedforward,
    /// The planned reference's derivatives (joints × the artifact's feedforward order).
    derivs: Vec<f64>,
    /// Input-shaper impulses (delay s, amplitude) for ZV/ZVD; one sample of the shaped
    /// reference at a time in `r_tap`.
    impulses: Vec<(f64, f64)>,
    r_tap: Vec<f64>,
}

/// A shaped reference further than this from the plan (rad) is a clamp, not rounding.
const SHAPED_TOLERANCE: f64 = 1e-12;

impl Runner {
    pub fn new(a: &Artifact, reference: Reference) -> Result<Runner, CtlError> {
        let nj = a.joint_angle_measurement.len();
        if reference.joints() != nj {
            return Err(CtlError::Invalid(format!(
                "the reference has {} joints, the controller {nj}",
                reference.joints()
            )));
        }
        let ctl = Controller::new(a)?;
        let guards = GuardLimits::defaults_for(a);
        guards.check(a)?;
        let k = ctl.dims().k;
        let runner = Runner {
            ctl,
            reference,
            shaper: ReferenceShaper::from_artifact(a),
            guards: Guards::new(guards, a.ts, a.inputs.len()),
            joint_meas: a.joint_angle_measurement.clone(),
            target: vec![0.0; nj],
            has_target: false,
            r_raw: vec![0.0; nj],
            r: vec![0.0; nj],
            feedforward: if k > 0 {
                Feedforward::Model
            } else {
                Feedforward::Static
            },
            derivs: vec![0.0; nj * k],
            impulses: vec![(0.0, 1.0)],
            r_tap: vec![0.0; nj],
        };
        runner.check_plan()?;
        check_planned_input(a, &runner.reference, k)?;
        Ok(runner)
    }

    /// Chooses the feedforward (default: the model's when the artifact has one, else the static
    /// map); an input shaper is designed here on the closed loop's lightly damped modes at the
    /// controller's current scheduling point. Call it before [`Runner::start`]. Allocates.
    pub fn set_feedforward(&mut self, f: Feedforward) -> Result<(), CtlError> {
        if f == Feedforward::Model && self.ctl.dims().k == 0 {
            return Err(CtlError::Invalid(
                "this controller has no model feedforward (made before format version 5, or \
                 by hand): use static, zv or zvd"
                    .into(),
            ));
        }
        self.impulses = match f {
            Feedforward::Zv | Feedforward::Zvd => {
                shaper_impulses(&closed_loop_modes(&self.ctl), f == Feedforward::Zvd)
            }
            _ => vec![(0.0, 1.0)],
        };
        self.feedforward = f;
        Ok(())
    }

    /// The feedforward in use.
    pub fn feedforward(&self) -> Feedforward {
        self.feedforward
    }

    /// The input shaper's impulses (delay s, amplitude); one impulse at 0 without shaping.
    pub fn shaper_impulses(&self) -> &[(f64, f64)] {
        &self.impulses
    }

    /// A planned move (`move:`, `r2r:`) must end inside the shaped range, and an excitation's
    /// swing (`chirp:` …) stay inside it: refused before it runs, never clamped mid-flight
    /// (which would leave the feedforward planning another motion, or distort the excitation).
    fn check_plan(&self) -> Result<(), CtlError> {
        let Some(joints) = self.reference.joint_refs() else {
            return Ok(());
        };
        let (lo, hi) = self.shaper.range();
        let (flo, fhi) = self.shaper.fault_range();
        for (j, jr) in joints.iter().enumerate() {
            for s in &jr.segments {
                if let Some(amp) = s.shape.excursion()
                    && (s.start - amp < lo[j] || s.start + amp > hi[j])
                {
                    return Err(CtlError::Invalid(format!(
                        "the excitation of joint {} from {} rad swings ±{amp} rad, outside its \
                         reference range [{}, {}] rad (joint range [{}, {}] rad less the guards' \
                         reference_margin)",
                        j + 1,
                        s.start,
                        lo[j],
                        hi[j],
                        flo[j],
                        fhi[j]
                    )));
                }
                let target = match s.shape {
                    crate::reference::Shape::Move { target, .. }
                    | crate::reference::Shape::R2r { target, .. } => target,
                    _ => continue,
                };
                if target < lo[j] || target > hi[j] {
                    return Err(CtlError::Invalid(format!(
                        "the planned move of joint {} to {target} rad ends outside its reference \
                         range [{}, {}] rad (joint range [{}, {}] rad less the guards' \
                         reference_margin)",
                        j + 1,
                        lo[j],
                        hi[j],
                        flo[j],
                        fhi[j]
                    )));
                }
            }
        }
        Ok(())
    }

    /// Replaces the guards' parameters (the reference margin included) after checking them
    /// against the artifact's joint ranges ([`GuardLimits::check`]); the guards' history
    /// restarts. Call it before [`Runner::start`]. Allocates.
    pub fn set_guards(&mut self, g: &GuardLimits) -> Result<(), CtlError> {
        let (lo, hi) = self.shaper.fault_range();
        g.check_range(lo, hi)?;
        let old = self.shaper.clone();
        self.shaper.set_margin(&g.reference_margin);
        if let Err(e) = self.check_plan() {
            self.shaper = old;
            return Err(e);
        }
        self.guards = Guards::new(g.clone(), self.ctl.ts(), self.ctl.dims().m);
        Ok(())
    }

    /// The guards' parameters in force.
    pub fn guards(&self) -> &GuardLimits {
        self.guards.limits()
    }

    /// The range each joint's reference is clamped to: the joint range less the margin.
    pub fn reference_range(&self) -> (&[f64], &[f64]) {
        self.shaper.range()
    }

    /// Arms the run at the first measurement: the shaped reference starts where the joints are,
    /// so that the start is bumpless, and the guards forget any earlier run.
    pub fn start(&mut self, y: &[f64]) {
        for (r, &k) in self.r.iter_mut().zip(&self.joint_meas) {
            *r = y.get(k).copied().unwrap_or(0.0);
        }
        self.shaper.reset(&self.r);
        self.guards.reset();
    }

    /// One sample at controller time `t` (s since start): measurements `y` → voltages `u`.
    /// A controller fault or a guard's trip writes 0 V to `u` and returns the fault.
    pub fn step(&mut self, t: f64, y: &[f64], u: &mut [f64]) -> Result<(), Fault> {
        let model = self.feedforward == Feedforward::Model && !self.has_target;
        if self.has_target {
            self.r_raw.copy_from_slice(&self.target);
        } else if model {
            self.reference
                .sample_plan(t, &mut self.r_raw, &mut self.derivs);
        } else {
            self.r_raw.fill(0.0);
            for &(delay, amp) in &self.impulses {
                self.reference.sample(t - delay, &mut self.r_tap);
                for (r, tap) in self.r_raw.iter_mut().zip(&self.r_tap) {
                    *r += amp * tap;
                }
            }
        }
        let nj = self.r.len();
        self.shaper.shape(&self.r_raw, &mut self.r);
        if model {
            // Where the shaper changed the plan (a step's rate-limited ramp, a clamp, a start off
            // the plan) there is no smooth motion to feed forward: the static map alone, as a
            // ramp's jumps in velocity would only ring the arm.
            for j in 0..nj {
                if (self.r[j] - self.r_raw[j]).abs() > SHAPED_TOLERANCE {
                    for k in 0..self.derivs.len() / nj.max(1) {
                        self.derivs[k * nj + j] = 0.0;
                    }
                }
            }
            self.ctl.step_planned(y, &self.r, &self.derivs, u)?;
        } else {
            self.ctl.step(y, &self.r, u)?;
        }
        let sat = self.ctl.saturation();
        match self.guards.check(&self.r, y, &self.joint_meas, sat) {
            Ok(()) => Ok(()),
            Err(f) => self.ctl.trip(f, u),
        }
    }

    /// Holds the joints' reference at `target` (one position per joint) from now on; the shaper
    /// still enforces range (less the margin: a target beyond it is clamped) and rate. Wrong
    /// lengths or non-finite values are refused.
    pub fn set_target(&mut self, target: &[f64]) -> Result<(), Fault> {
        let nj = self.r.len();
        if target.len() < nj {
            return Err(Fault::WrongLength {
                slice: SliceKind::Reference,
                got: target.len(),
                expected: nj,
            });
        }
        match target[..nj].iter().position(|v| !v.is_finite()) {
            Some(j) => Err(Fault::NonFiniteReference {
                joint: j,
                value: target[j],
            }),
            None => {
                self.target.copy_from_slice(&target[..nj]);
                self.has_target = true;
                Ok(())
            }
        }
    }

    /// The shaped reference of the latest step, one position per joint.
    pub fn reference(&self) -> &[f64] {
        &self.r
    }

    /// The reference of the latest step before the shaper (range and rate limits), one position
    /// per joint: what was asked for, against which a step's response is judged.
    pub fn reference_unshaped(&self) -> &[f64] {
        &self.r_raw
    }

    pub fn controller(&self) -> &Controller {
        &self.ctl
    }

    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.ctl
    }
}

/// The sampling period in whole nanoseconds, as the daemon's clock counts it.
pub fn period_ns(ts: f64) -> u64 {
    (ts * 1e9).round() as u64
}

/// The controller time of a sample `elapsed_ns` after the start, s. The daemon passes the
/// distance of the deadline from the first one; the simulator passes k·[`period_ns`], so both
/// hand the reference the very same `t`. Divided, not multiplied by 1e-9 (which is not a
/// double): the quotient is the double nearest to the decimal time, so 9 ms is `0.009` in a run
/// file, as `rtd-log` writes the sample's `t_ns / 1e9`, and not `0.009000000000000001`.
pub fn controller_time(elapsed_ns: u64) -> f64 {
    elapsed_ns as f64 / 1e9
}
