//! The allocation-free controller step, the same code in `design simulate` and in `rtd`.
//!
//! At each sample t, with all matrices interpolated at the scheduling point s (see
//! [`schedule`]), measurements y, reference r (one controlled position per joint):
//!
//! ```text
//! data update   x̂(t|t)   = x̂(t|t−1) + k_est·(y − y0 − c_m·(x̂(t|t−1) − x0))
//! feed-forward  r0 = c_p·x0,  x_ref = x0 + n_x·(r − r0) + ff_x·ṙ,  u_ref = u0 + n_u·(r − r0) + ff_u·ṙ
//! control       v = u_ref − k_c·(x̂(t|t) − x_ref) − k_z·z,   u = clamp(v, u_min, u_max)
//! integral      z ← z + (r − c_p·x̂(t|t))            (design model z_{i+1} = z_i − C_p x̃_i)
//! time update   x̂(t+1|t) = x0 + a_d·(x̂(t|t) − x0) + b_d·(u − u0)   (u as applied)
//! ```
//!
//! c_p is the first half of c_c's rows (positions). ṙ = [r′; r″; … r⁽ᴷ⁾] are the planned
//! reference's derivatives ([`Controller::step_planned`]; zero in [`Controller::step`]), the
//! model feedforward of [`crate::verify::feedforward`]: on the design model, x_ref and u_ref are
//! then the trajectory that puts the tips on the plan, not only its equilibrium. The scheduling point is (θ_b1, θ_b2) from the
//! joint-angle measurements named by `joint_angle_measurement` and the payload, each clamped to
//! its grid. The payload comes from the online estimator ([`crate::payload`]) when the artifact
//! has one — rate-limited, held while its confidence is low — or from an operator override,
//! [`Controller::set_payload`], until [`Controller::release_payload`] hands it back.
//!
//! **Anti-windup** (conditional integration, on by default): integrator component j is frozen
//! in a sample if advancing it would push any saturated input further into saturation, i.e. if
//! σ_i·(−k_z[i,j]·Δz_j) > 0 for an input i with σ_i = +1 above u_max or −1 below u_min. It is
//! exact for one input per joint and conservative for coupled inputs. `set_anti_windup(false)`
//! turns it off (for comparisons).
//!
//! **Bumpless start**: the first step (and the first after [`Controller::reset`] or a
//! non-finite-state fault) sets x̂(t|t−1) = x0 + c_m⁺·(y − y0), the least-squares state fit to
//! the first measurement with the pseudo-inverse c_m⁺ precomputed at every grid point and
//! interpolated like the rest, and z = 0.
//!
//! **Faults**: a non-finite measurement, a measurement outside `limits.y_min..y_max`, a joint
//! angle outside `limits.joint_min..joint_max`, a non-finite reference or a wrong slice length
//! makes `step` write 0 V to every output and return `Err(Fault)`; the estimator is not advanced.
//! The fault word holds one bit per cause found in the latest step (0 after a good step).
//! The guards of [`crate::guard`] run after the step, in [`crate::Runner`]; a trip is recorded
//! here too (safe output, fault word) so that the controller's telemetry shows it.

pub mod fault;
mod law;
pub mod linalg;
pub mod schedule;
mod telemetry;

use crate::artifact::Artifact;
use crate::error::CtlError;
use crate::payload::PayloadEstimator;
use crate::validate::{Dims, validate};
pub use fault::{Fault, SliceKind, bits as fault_bits};
use schedule::{AxisSource, FaceCache, Schedule, Sel, interpolate_cached};

/// The runtime controller built from a validated artifact. All buffers are allocated in
/// [`Controller::new`]; [`Controller::step`] allocates nothing.
#[derive(Debug, Clone)]
pub struct Controller {
    d: Dims,
    ts: f64,
    sched: Schedule,
    /// Pseudo-inverses c_m⁺ (n×p) of all points, back to back, for the bumpless start.
    pinvs: Vec<f64>,
    /// The controller interpolated at the current scheduling point (layout `sched.layout`).
    cur: Vec<f64>,
    /// The inner-axis reduction behind `cur`, reused while only the outer weight moves.
    faces: FaceCache,
    pinv_cur: Vec<f64>,
    sel: [Sel; 3],
    sel_valid: bool,
    s_point: [f64; 3],
    // Limits.
    u_min: Vec<f64>,
    u_max: Vec<f64>,
    y_min: Vec<f64>,
    y_max: Vec<f64>,
    j_min: Vec<f64>,
    j_max: Vec<f64>,
    joint_meas: Vec<usize>,
    // State and telemetry.
    xp: Vec<f64>,
    xf: Vec<f64>,
    z: Vec<f64>,
    z_used: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    yc: Vec<f64>,
    sat: Vec<i8>,
    // Work buffers.
    e_y: Vec<f64>,
    dx: Vec<f64>,
    du: Vec<f64>,
    dr: Vec<f64>,
    xref: Vec<f64>,
    dz: Vec<f64>,
    // Scheduling inputs and options: the payload from the estimator, or fixed by an override.
    payload: f64,
    payload_est: Option<PayloadEstimator>,
    payload_fixed: Option<f64>,
    anti_windup: bool,
    initialised: bool,
    fault_word: u32,
    steps: u64,
}

const NO_SEL: Sel = Sel {
    lo: 0,
    hi: 0,
    w: 0.0,
};

impl Controller {
    /// Validate the artifact and preallocate everything the step needs.
    pub fn new(a: &Artifact) -> Result<Controller, CtlError> {
        validate(a)?;
        let d = Dims::of(a);
        let sched = Schedule::new(a, d);
        let mut pinvs = Vec::with_capacity(d.n * d.p * a.points.len());
        for pt in &a.points {
            pinvs.extend(linalg::pinv(&pt.c_m.data, d.p, d.n));
        }
        let len = sched.layout.len;
        let payload_est = PayloadEstimator::for_artifact(a);
        let payload = match &payload_est {
            Some(e) => e.scheduled(),
            None => a
                .axes
                .iter()
                .find(|ax| ax.var == crate::AxisVar::Payload)
                .map_or(0.0, |ax| {
                    ax.grid[0].max(0.0).min(ax.grid[ax.grid.len() - 1])
                }),
        };
        let mut c = Controller {
            d,
            ts: a.ts,
            pinvs,
            cur: vec![0.0; len],
            faces: FaceCache::new(len),
            pinv_cur: vec![0.0; d.n * d.p],
            sel: [NO_SEL; 3],
            sel_valid: false,
            s_point: [0.0; 3],
            sched,
            u_min: a.limits.u_min.clone(),
            u_max: a.limits.u_max.clone(),
            y_min: a.limits.y_min.clone(),
            y_max: a.limits.y_max.clone(),
            j_min: a.limits.joint_min.clone(),
            j_max: a.limits.joint_max.clone(),
            joint_meas: a.joint_angle_measurement.clone(),
            xp: vec![0.0; d.n],
            xf: vec![0.0; d.n],
            z: vec![0.0; d.cz],
            z_used: vec![0.0; d.cz],
            u: vec![0.0; d.m],
            v: vec![0.0; d.m],
            yc: vec![0.0; 2 * d.c],
            sat: vec![0; d.m],
            e_y: vec![0.0; d.p],
            dx: vec![0.0; d.n],
            du: vec![0.0; d.m],
            dr: vec![0.0; d.c],
            xref: vec![0.0; d.n],
            dz: vec![0.0; d.cz],
            payload,
            payload_est,
            payload_fixed: None,
            anti_windup: true,
            initialised: false,
            fault_word: 0,
            steps: 0,
        };
        // Interpolate once at the nominal point so accessors are meaningful before the first step.
        let y_nom: Vec<f64> = a.points[0].y0.clone();
        c.schedule_at(&y_nom);
        Ok(c)
    }

    /// Dimensions: states n, inputs m, measurements p, joints c, integral states.
    pub fn dims(&self) -> Dims {
        self.d
    }

    /// Sampling period, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// Fix the payload used as scheduling variable (kg) until [`Controller::release_payload`]
    /// (the operator override); non-finite values are refused. The estimator keeps fitting.
    pub fn set_payload(&mut self, kg: f64) -> Result<(), Fault> {
        if !kg.is_finite() {
            return Err(Fault::NonFinitePayload { value: kg });
        }
        self.payload = kg;
        self.payload_fixed = Some(kg);
        Ok(())
    }

    /// End an override: the estimator drives the payload again, rate-limited from the fixed
    /// value (without an estimator the payload stays where it is).
    pub fn release_payload(&mut self) {
        self.payload_fixed = None;
    }

    /// Whether an override fixes the payload.
    pub fn payload_overridden(&self) -> bool {
        self.payload_fixed.is_some()
    }

    /// The payload currently used for scheduling (before clamping to the grid), kg.
    pub fn payload(&self) -> f64 {
        self.payload
    }

    /// Turn conditional-integration anti-windup on (default) or off.
    pub fn set_anti_windup(&mut self, on: bool) {
        self.anti_windup = on;
    }

    /// Forget the estimate: the next step starts bumpless again, with z = 0.
    pub fn reset(&mut self) {
        self.initialised = false;
        self.z.fill(0.0);
    }

    /// Start from a given prediction x̂(t|t−1) and integral state z instead of the bumpless fit
    /// (for simulations with imperfect initial conditions). Wrong lengths are refused.
    pub fn init_state(&mut self, x_pred: &[f64], z: &[f64]) -> Result<(), Fault> {
        if x_pred.len() != self.d.n {
            return Err(Fault::WrongLength {
                slice: SliceKind::State,
                got: x_pred.len(),
                expected: self.d.n,
            });
        }
        if z.len() != self.d.cz {
            return Err(Fault::WrongLength {
                slice: SliceKind::Integral,
                got: z.len(),
                expected: self.d.cz,
            });
        }
        self.xp.copy_from_slice(x_pred);
        self.z.copy_from_slice(z);
        self.initialised = true;
        Ok(())
    }

    /// One sample: measurements `y` (p), reference `r` (one position per joint) → voltages `u` (m).
    ///
    /// On a fault, `u` is all zeros and the estimator is not advanced.
    pub fn step(&mut self, y: &[f64], r: &[f64], u: &mut [f64]) -> Result<(), Fault> {
        self.step_planned(y, r, &[], u)
    }

    /// [`Controller::step`] with the planned reference's derivatives `derivs` (c·K entries: all
    /// joints' r′, then all r″, … up to [`Dims::k`]) fed forward through the model; an empty
    /// slice is the static map alone.
    pub fn step_planned(
        &mut self,
        y: &[f64],
        r: &[f64],
        derivs: &[f64],
        u: &mut [f64],
    ) -> Result<(), Fault> {
        self.steps = self.steps.wrapping_add(1);
        match self.check_inputs(y, r, derivs, u.len()) {
            Ok(()) => {}
            Err((fault, word)) => return self.refuse(fault, word, u),
        }
        if let Some(est) = &mut self.payload_est {
            self.payload = est.step(y, self.payload_fixed);
        }
        self.schedule_at(y);
        if !self.initialised {
            self.bumpless_init(y);
        }
        self.compute(y, r, derivs);
        if !self.all_finite() {
            self.initialised = false;
            self.z.fill(0.0);
            return self.refuse(Fault::NonFiniteState, fault_bits::NON_FINITE_STATE, u);
        }
        u.copy_from_slice(&self.u);
        self.fault_word = 0;
        Ok(())
    }

    /// A guard outside the step tripped after it: the latest output becomes the safe one.
    pub(crate) fn trip(&mut self, fault: Fault, u: &mut [f64]) -> Result<(), Fault> {
        self.refuse(fault, fault.bit(), u)
    }

    fn refuse(&mut self, fault: Fault, word: u32, u: &mut [f64]) -> Result<(), Fault> {
        u.fill(0.0);
        self.u.fill(0.0);
        self.fault_word = word;
        Err(fault)
    }

    /// Check every input; return the first fault and the word of all causes.
    fn check_inputs(
        &self,
        y: &[f64],
        r: &[f64],
        derivs: &[f64],
        u_len: usize,
    ) -> Result<(), (Fault, u32)> {
        let d = self.d;
        let derivs_expected = if derivs.is_empty() { 0 } else { d.k * d.c };
        for (slice, got, expected) in [
            (SliceKind::Output, u_len, d.m),
            (SliceKind::Measurements, y.len(), d.p),
            (SliceKind::Reference, r.len(), d.c),
            (SliceKind::Reference, derivs.len(), derivs_expected),
        ] {
            if got != expected {
                let f = Fault::WrongLength {
                    slice,
                    got,
                    expected,
                };
                return Err((f, f.bit()));
            }
        }
        let mut first: Option<Fault> = None;
        let mut word = 0u32;
        let mut note = |f: Fault| {
            word |= f.bit();
            first.get_or_insert(f);
        };
        for (k, &v) in y.iter().enumerate() {
            if !v.is_finite() {
                note(Fault::NonFiniteMeasurement {
                    channel: k,
                    value: v,
                });
            } else if v < self.y_min[k] || v > self.y_max[k] {
                note(Fault::MeasurementOutOfRange {
                    channel: k,
                    value: v,
                });
            }
        }
        for (j, &k) in self.joint_meas.iter().enumerate() {
            let v = y[k];
            if v.is_finite() && (v < self.j_min[j] || v > self.j_max[j]) {
                note(Fault::JointOutOfRange { joint: j, value: v });
            }
        }
        for (i, &v) in r.iter().chain(derivs).enumerate() {
            let j = i % d.c.max(1);
            if !v.is_finite() {
                note(Fault::NonFiniteReference { joint: j, value: v });
            }
        }
        match first {
            None => Ok(()),
            Some(f) => Err((f, word)),
        }
    }

    /// Select the cell at the scheduling point read from `y` and the payload; re-interpolate
    /// if it moved.
    fn schedule_at(&mut self, y: &[f64]) {
        let k = self.sched.grids.len();
        let mut sel = [NO_SEL; 3];
        for (i, slot) in sel.iter_mut().enumerate().take(k) {
            let s = match self.sched.sources[i] {
                AxisSource::Measurement(ch) => y[ch],
                AxisSource::Payload => self.payload,
            };
            let (cell, clamped) = self.sched.select(i, s);
            *slot = cell;
            self.s_point[i] = clamped;
        }
        if self.sel_valid && sel == self.sel {
            return;
        }
        self.sel = sel;
        self.sel_valid = true;
        let len = self.sched.layout.len;
        interpolate_cached(
            &self.sched.packs,
            len,
            &sel[..k],
            &mut self.faces,
            &mut self.cur,
        );
    }
}
