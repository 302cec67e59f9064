//! Online payload estimation: the frequency of the arm's lowest bending mode, fitted by recursive
//! least squares, mapped to a mass (method and choice: `docs/payload.md`).
//!
//! The joints' motion, measured by the tachos, drives the links' bending. Given that motion the
//! bending obeys the *held-joint* modes of the arm (its mass and stiffness without the joint
//! rows): M_qq·q̈ + K_qq·q = −M_qθ·θ̈ (+ small convective terms), whatever the controller does.
//! With the lowest of these modes dominant in the fitted gauge's strain s,
//!
//! ```text
//! s̈ + a1·ṡ + (a0 − Ω²)·s = Σ_j b_j·θ̈_j + Σ_k d_k·s̈_k + e1·sin θ_b2·Ω² + e2·sin θ_b2·θ̇_1² + c
//! a0 = ω₁²(θ_b2, m_p)
//! ```
//!
//! where c absorbs a static strain and s_k are optional further gauges (none in the designs).
//! The rotation adds two effects the held-joint model leaves out, both large in fast elbow moves:
//! the centrifugal softening of the rotating arm, −Ω²·s with Ω = Σ θ̇_j the outer link's absolute
//! rate (exact for a rigidly rotating arm; known, so moved to the left-hand side), and, with an
//! elbow, the centripetal forces link 2 (rate Ω) and the elbow's orbit (rate θ̇_1) exert on
//! link 1's tip across the elbow angle (sin θ_b2 terms, fitted: e1, e2).
//! Every signal passes through the same state-variable filter F = λ⁴/(s+λ)⁴, which yields F·s,
//! F·ṡ, F·s̈, F·θ̈_j and F·s̈_k without differentiating noise; the equation holds for the filtered
//! signals, so φ = [−F·s, −F·ṡ, 1, F·θ̈_j…, F·s̈_k…], z = F·s̈ is a linear regression for
//! θ = [a0, a1, c, b_j…, d_k…], solved by [`rls::Rls`] with forgetting. The mass follows from a0
//! through the table ω₁²(θ_b2, m_p) that `design synth` computes from the rig's linearisation
//! (1DOF: one row; 2DOF: the row at the measured elbow angle, interpolated). With a θ_b2 axis the
//! regressor of a0 is scaled by the table's shape g(θ_b2) = ω₁²(θ_b2, m₀)/ω₁²(0, m₀) at the start
//! payload m₀, so that the fitted parameter stays constant while the elbow moves.
//!
//! The memory (forgetting) counts excited samples only: a payload change is forgotten within
//! that much motion, and a long rest forgets nothing. With an elbow it also counts elbow motion
//! ([`ANGLE_MEMORY`]): the joint couplings b_j change with θ_b2 (cos θ_b2 terms), so data from
//! far-away elbow angles, which constant b_j cannot fit together with the present ones, is
//! forgotten.
//!
//! The fit advances only while the filtered strain oscillates above `excitation_min`: at rest, or
//! while nothing excites the mode, θ and P are frozen, so the estimate cannot drift. Its confidence
//! is 1/(1 + (σ/σ_ok)²), σ the standard deviation of the mass from P and the fit's error variance.
//! The payload handed to the schedule moves towards the estimate at most `rate_max` kg/s, only
//! while the confidence is at least `conf_min`, and only once the two differ by more than
//! [`SCHEDULE_RESOLUTION`] of the table's payload span; an operator override fixes it instead.
//!
//! **Vertical mounting** ([`PayloadEstimator::for_artifact`] finds it from the operating points'
//! static strain, [`bends_under_gravity`]): gravity's bending moment at the gauge,
//! Σ_k α_k·cos(θ_1 + … + θ_k) from the links' (and the payload's) weight, changes with the
//! absolute link angles during a move; the fit carries F·cos of each angle (pots) as regressors
//! with unknown α_k (scaled by g(θ_b2) like the stiffness term), starts in balance with the
//! static strain (c = a0·s), starts afresh after a rest (the arm settling, a payload change at
//! rest), and has no confidence while the joints move fast, for a memory after a fresh start,
//! while (and shortly after) the gauge reads at the end of its range, and before the mode has
//! been seen ringing for [`RING_MIN`] half-cycles since the fresh start. See docs/payload.md.
//!
//! Per sample: 1 + (drive count, + 2 with an elbow, + 1 per link under gravity) filter steps
//! (4×4), one RLS update of ≤ 12 parameters (2DOF: 7, vertical 9) and one table row
//! (≤ 64 payloads): a few hundred flops, no allocation, no data-dependent loop beyond the
//! table's fixed size.

mod check;
mod regressors;
pub mod rls;
pub mod svf;
mod table;

pub use check::check;
pub use table::{omega2_at, payload_at, table_row};

use crate::artifact::{Artifact, PayloadEstimation};
use rls::{MAX_PARAMS, Rls};
use svf::{ORDER, Svf};

/// Most drive regressors (joint rates and base strains together) an artifact may name.
pub const MAX_DRIVES: usize = 5;
/// The centripetal regressors of a two-joint arm (sin θ_b2·Ω², sin θ_b2·θ̇_1²).
const CONVECTIVE: usize = 2;
/// Most gravity regressors: cos of link 1's and link 2's absolute angle.
pub const MAX_GRAVITY: usize = 2;
const _: () = assert!(3 + MAX_DRIVES + CONVECTIVE + MAX_GRAVITY <= MAX_PARAMS);
/// Elbow motion (rad) over which the fit forgets by the factor e: the joint couplings of the
/// mode change with cos θ_b2 (sign across ±π/2). 0.5 rad: the 2DOF rig's −1.8 rad elbow move
/// within 9 % (0.3 rad: the 2 rad move 12.5 % off at 0.15 kg instead of 10.8 %; 0.7 and 1 rad:
/// the −1.8 rad move 12 and 14 %; `tests/payload.rs`).
pub const ANGLE_MEMORY: f64 = 0.5;
/// Rest (s) after which, under gravity, the next excitation starts a fresh fit
/// ([`PayloadEstimator::with_gravity`]); a fifth of it when the fit has no confidence.
pub const GRAVITY_REST_S: f64 = 0.1;
/// Joint rate, fraction of rate_ref, from which a joint moves fast: under gravity the fit has
/// no confidence then ([`PayloadEstimator::with_gravity`]).
pub const MOVE_RATE: f64 = 0.25;
/// Memories of excitation a fresh fit under gravity runs before it claims any confidence: its
/// error variance, from a few samples in balance with the strain, is not yet a measure of the
/// fit (a 2DOF step at 0.075 kg read −22 % with confidence 0.57 one sample after the restart).
pub const GRAVITY_SETTLE: f64 = 1.0;
/// Half-cycles of the lowest mode's ringing a fit under gravity must have seen since its fresh
/// start (every move after a rest) before it claims any confidence
/// ([`PayloadEstimator::with_gravity`]): sign changes of F·ṡ, the filtered strain rate, that end a
/// swing above `excitation_min` no longer than [`HALF_CYCLE_MAX`] half-periods of the fitted
/// mode. The covariance measures noise, not whether the mode was seen: the 2DOF rig's
/// elbow-alone 0.5 rad move at 0.075 kg, whose link-1 gauge swings quasi-statically (one swing of
/// 0.37 s against a half-period of 0.19 s) with two half-cycles of ringing after, ended −10.7 %
/// with confidence 0.83. 3: 2 let the shoulder-alone move at 0.075 kg be confident at +12 %;
/// 4 left the 1DOF vertical step at 0.15 / 0.225 kg without confidence (the closed loop damps
/// the mode within 3–5 half-cycles).
pub const RING_MIN: u32 = 3;
/// Longest half-cycle that counts as ringing, in half-periods π/ω of the fitted mode: longer
/// swings are quasi-static (driven by the joints' motion). The counted ones last 1.0–1.6.
pub const HALF_CYCLE_MAX: f64 = 1.6;
/// Fraction of the gauge's range at either end within which its reading counts as clipped.
pub const CLIP_MARGIN: f64 = 0.005;
/// Filter time constants (1/bandwidth) the fit stays held after a clipped reading.
pub const CLIP_HOLD: f64 = 8.0;
/// Fraction of the table's payload span by which the estimate must differ from the scheduled
/// payload before the schedule follows it. At rest the fit is frozen, but its mass still moves
/// with the elbow angle's pot noise through the table (≈ 3e-8 kg a sample on the 2DOF rig):
/// followed, that re-interpolated the schedule's inner axis every sample for nothing. 1e-4
/// (25 mg on the shipped 0–0.25 kg axis) is far below what changes a gain.
pub const SCHEDULE_RESOLUTION: f64 = 1e-4;
/// Measurement index of θ_b1 (the shoulder's pot, first by the signal order), read when the table
/// depends on it (`PayloadEstimation::table_tilt_sin`).
pub const TILT_MEASUREMENT: usize = 0;
/// Most payloads, and most θ_b2 rows, of the ω² table.
pub const MAX_TABLE: usize = 64;

/// Assumed structural damping ratio of the first guess of a1.
const ZETA0: f64 = 0.01;

/// The running estimator and the payload governor of one controller.
#[derive(Debug, Clone)]
pub struct PayloadEstimator {
    strain: usize,
    /// Drive channels: joint rates (first derivative used), then base strains (second).
    drives: [usize; MAX_DRIVES],
    nd: usize,
    nr: usize,
    /// Whether the centripetal drives of an elbow are fitted (a θ_b2 axis and two joint rates).
    convective: bool,
    svf: Svf,
    strain_ref: f64,
    rate_ref: f64,
    omega2_ref: f64,
    table_omega2: Vec<f64>,
    table_payload: Vec<f64>,
    table_theta: Vec<f64>,
    theta_measurement: usize,
    table_tilt_sin: Vec<f64>,
    table_tilt_cos: Vec<f64>,
    /// The table's row at the latest θ_b2 (first `table_payload.len()` entries).
    row: [f64; MAX_TABLE],
    /// ω²(θ_b2, m) of the start payload m at θ_b2 = 0: the elbow-angle shape g(θ_b2) of the
    /// stiffness term is ω²(θ_b2, m)/this (1 without a θ_b2 axis).
    shape_payload: f64,
    shape_norm: f64,
    forgetting: f64,
    excitation_min: f64,
    sigma_ok: f64,
    conf_min: f64,
    step_max: f64,
    /// [`SCHEDULE_RESOLUTION`] of the table's payload span, kg.
    resolution: f64,
    xs: [f64; ORDER],
    xr: [[f64; ORDER]; MAX_DRIVES],
    /// Filter states of the centripetal drives.
    xc: [[f64; ORDER]; CONVECTIVE],
    /// Vertical mounting: the pots whose summed angles are the links' absolute angles, and the
    /// filter states of cos of those angles (gravity's static strain, fitted).
    pots: [usize; MAX_GRAVITY],
    ng: usize,
    xg: [[f64; ORDER]; MAX_GRAVITY],
    /// Samples since the fit was last excited, and how many make a rest (gravity only).
    rest: u32,
    rest_min: u32,
    /// Every joint slower than [`MOVE_RATE`] × rate_ref in the latest sample.
    slow: bool,
    /// The fitted gauge's usable range (its ADC's, less a margin): a clipped strain, and the
    /// filter's memory of it, is no data. Samples left to hold the fit after a clip.
    strain_lo: f64,
    strain_hi: f64,
    clip_hold: u32,
    clip_left: u32,
    /// The ringing seen (gravity only): half-cycles of F·ṡ since the fresh start, the sign of
    /// F·ṡ in the current half-cycle, its largest |F·ṡ| and its length so far (samples).
    rings: u32,
    ring_up: bool,
    ring_peak: f64,
    ring_len: u32,
    /// Excited samples a fresh fit still has to see before it has a confidence, and how many.
    fresh: u32,
    settle: u32,
    /// The elbow's travel since the start, integrated from its tacho (not the pot, whose noise
    /// would forget data at rest), and its value at the latest excited sample.
    travel: f64,
    travel_fit: f64,
    ts: f64,
    started: bool,
    rls: Rls,
    theta0: [f64; MAX_PARAMS],
    estimate: f64,
    confidence: f64,
    excited: bool,
    /// The payload handed to the schedule.
    scheduled: f64,
}

impl PayloadEstimator {
    /// Build from validated parameters at sampling period `ts` (allocates; not on the RT path).
    pub fn new(p: &PayloadEstimation, ts: f64) -> PayloadEstimator {
        let nr = p.rates.len().min(MAX_DRIVES);
        let nd = (nr + p.base_strains.len()).min(MAX_DRIVES);
        let mut drives = [0; MAX_DRIVES];
        drives[..nr].copy_from_slice(&p.rates[..nr]);
        drives[nr..nd].copy_from_slice(&p.base_strains[..nd - nr]);
        let omega2_ref = p.omega_ref * p.omega_ref;
        let np = p.table_payload.len();
        let mut row = [0.0; MAX_TABLE];
        table_row(&p.table_omega2, np, &p.table_theta, 0.0, &mut row[..np]);
        let shape_norm = omega2_at(&row[..np], &p.table_payload, p.start);
        let a0 = shape_norm / omega2_ref;
        let convective = !p.table_theta.is_empty() && nr == 2;
        let mut theta0 = [0.0; MAX_PARAMS];
        theta0[0] = a0;
        theta0[1] = 2.0 * ZETA0 * a0.max(0.0).sqrt();
        PayloadEstimator {
            strain: p.strain,
            drives,
            nd,
            nr,
            convective,
            svf: Svf::new(p.filter_bandwidth / p.omega_ref, p.omega_ref * ts),
            strain_ref: p.strain_ref,
            rate_ref: p.rate_ref,
            omega2_ref,
            table_omega2: p.table_omega2.clone(),
            table_payload: p.table_payload.clone(),
            table_theta: p.table_theta.clone(),
            theta_measurement: p.theta_measurement,
            table_tilt_sin: p.table_tilt_sin.clone(),
            table_tilt_cos: p.table_tilt_cos.clone(),
            row,
            shape_payload: p.start,
            shape_norm,
            forgetting: p.forgetting,
            excitation_min: p.excitation_min,
            sigma_ok: p.sigma_ok,
            conf_min: p.conf_min,
            step_max: p.rate_max * ts,
            resolution: SCHEDULE_RESOLUTION * (p.table_payload[np - 1] - p.table_payload[0]),
            xs: [0.0; ORDER],
            xr: [[0.0; ORDER]; MAX_DRIVES],
            xc: [[0.0; ORDER]; CONVECTIVE],
            pots: [0; MAX_GRAVITY],
            ng: 0,
            xg: [[0.0; ORDER]; MAX_GRAVITY],
            rest: 0,
            rest_min: (GRAVITY_REST_S / ts).ceil() as u32,
            strain_lo: f64::NEG_INFINITY,
            strain_hi: f64::INFINITY,
            clip_hold: (CLIP_HOLD / (p.filter_bandwidth * ts)).ceil() as u32,
            clip_left: 0,
            fresh: 0,
            rings: 0,
            ring_up: false,
            ring_peak: 0.0,
            ring_len: 0,
            slow: true,
            settle: (GRAVITY_SETTLE / (1.0 - p.forgetting).max(1e-6)).ceil() as u32,
            travel: 0.0,
            travel_fit: 0.0,
            ts,
            started: false,
            rls: Rls::new(
                3 + nd + if convective { CONVECTIVE } else { 0 },
                &theta0,
                p.p0,
            ),
            theta0,
            estimate: p.start,
            confidence: 0.0,
            excited: false,
            scheduled: p.start,
        }
    }

    /// The estimator of a (validated) artifact, with gravity regressors when its arm bends under
    /// gravity ([`bends_under_gravity`]); None without an estimator (allocates).
    pub fn for_artifact(a: &Artifact) -> Option<PayloadEstimator> {
        let p = a.payload_estimator.as_ref()?;
        let k = p.strain;
        let e = PayloadEstimator::new(p, a.ts).with_range(a.limits.y_min[k], a.limits.y_max[k]);
        Some(if bends_under_gravity(a) {
            e.with_gravity(&a.joint_angle_measurement)
        } else {
            e
        })
    }

    /// The same estimator holding its fit while the gauge reads within [`CLIP_MARGIN`] of the
    /// ends of its range `lo..hi` (clipped: under gravity the static strain takes the 2DOF
    /// rig's link-1 gauge to its −1000 µstrain limit during a step at 0.225 kg) and for
    /// [`CLIP_HOLD`] filter time constants after.
    pub fn with_range(mut self, lo: f64, hi: f64) -> PayloadEstimator {
        let margin = CLIP_MARGIN * (hi - lo);
        self.strain_lo = lo + margin;
        self.strain_hi = hi - margin;
        self
    }

    /// The same estimator fitting gravity's static strain as well: the bending moment of the
    /// links' and the payload's weight at the gauge is Σ_k α_k·cos(θ_1 + … + θ_k), the absolute
    /// link angles summed from the joint angle measurements `pots` (the first [`MAX_GRAVITY`]),
    /// α_k unknown (the payload's weight is in them). A fresh fit (call before the first step).
    pub fn with_gravity(mut self, pots: &[usize]) -> PayloadEstimator {
        self.ng = pots.len().min(MAX_GRAVITY);
        self.pots[..self.ng].copy_from_slice(&pots[..self.ng]);
        let n = self.rls.theta().len() + self.ng;
        self.rls = Rls::new(n, &self.theta0, self.rls.p0());
        self
    }

    /// One sample of (checked, finite) measurements `y`; returns the payload for the schedule.
    /// `fixed`: an operator override, which the schedule gets instead (the fit runs on, so that
    /// a release hands back a current estimate).
    pub fn step(&mut self, y: &[f64], fixed: Option<f64>) -> f64 {
        self.filter(y);
        self.fit(y);
        match fixed {
            Some(kg) => self.scheduled = kg,
            None => {
                let off = self.estimate - self.scheduled;
                if self.confidence >= self.conf_min && off.abs() > self.resolution {
                    self.scheduled += off.clamp(-self.step_max, self.step_max);
                }
            }
        }
        self.scheduled
    }

    fn filter(&mut self, y: &[f64]) {
        let s = y[self.strain] / self.strain_ref;
        if !self.started {
            // Start at rest under the first sample: no filter transient at power-up.
            self.xs = Svf::rest(s);
            for j in 0..self.nd {
                self.xr[j] = Svf::rest(self.drive(y, j));
            }
            let c = self.centripetal(y);
            for (x, v) in self.xc.iter_mut().zip(c) {
                *x = Svf::rest(v);
            }
            let g = self.gravity(y);
            for (x, v) in self.xg.iter_mut().zip(g).take(self.ng) {
                *x = Svf::rest(v);
            }
            if self.ng > 0 {
                // Under gravity the gauge starts far from zero strain: start the fit in balance
                // with it (c = a0·s at rest) rather than at c = 0, whose error of hundreds of
                // µstrain would dominate the first updates and the error variance.
                self.theta0[2] = self.theta0[0] * self.shape(y) * s;
                self.rls.reset(&self.theta0);
                self.fresh = self.settle;
            }
            self.started = true;
        }
        self.svf.step(&mut self.xs, s);
        for j in 0..self.nd {
            let v = self.drive(y, j);
            self.svf.step(&mut self.xr[j], v);
        }
        if self.convective {
            self.travel += y[self.drives[1]] * self.ts;
            let c = self.centripetal(y);
            for (x, v) in self.xc.iter_mut().zip(c) {
                self.svf.step(x, v);
            }
        }
        let g = self.gravity(y);
        for (x, v) in self.xg.iter_mut().zip(g).take(self.ng) {
            self.svf.step(x, v);
        }
    }

    /// Under gravity, a fresh fit for a new move after a rest: the static strain the fit must
    /// balance (c + Σ α_k·cos) is large and changes with the payload and the angles, and what
    /// the previous excitation left in θ (a payload change at rest, the arm settling into its
    /// sag) biased the next move's fit by up to 35 % (1DOF vertical, 0.15 kg). Starts from the
    /// scheduled payload's ω², in balance with the present strain (c = a0·s, α = 0).
    fn restart(&mut self, g: f64) {
        let np = self.table_payload.len();
        let w2 = omega2_at(&self.row[..np], &self.table_payload, self.scheduled);
        let a0 = w2 / (g * self.omega2_ref);
        let mut theta0 = self.theta0;
        theta0[0] = a0;
        theta0[1] = 2.0 * ZETA0 * a0.max(0.0).sqrt();
        theta0[2] = a0 * g * self.xs[0];
        self.rls.reset(&theta0);
        self.fresh = self.settle;
        self.rings = 0;
        self.ring_peak = 0.0;
    }

    /// Counts the half-cycles of the mode's ringing on an excited sample (gravity only): a sign
    /// change of F·ṡ ends one, which counts if its swing reached `excitation_min` (the
    /// excitation's units) within [`HALF_CYCLE_MAX`] half-periods of the mode at the fitted
    /// ω² (a0·g(θ_b2), `g`).
    fn count_rings(&mut self, g: f64) {
        let v = self.strain_ref * self.xs[1];
        self.ring_len = self.ring_len.saturating_add(1);
        if (v > 0.0) != self.ring_up {
            let w = (self.rls.theta()[0] * g * self.omega2_ref)
                .max(1e-12)
                .sqrt();
            let len = f64::from(self.ring_len) * self.ts;
            self.ring_len = 0;
            if self.ring_peak >= self.excitation_min
                && len <= HALF_CYCLE_MAX * std::f64::consts::PI / w
            {
                self.rings = self.rings.saturating_add(1);
            }
            self.ring_up = v > 0.0;
            self.ring_peak = 0.0;
        }
        self.ring_peak = self.ring_peak.max(v.abs());
    }

    /// g(θ_b2) of the row in `self.row`.
    fn shape_of_row(&self) -> f64 {
        let np = self.table_payload.len();
        omega2_at(&self.row[..np], &self.table_payload, self.shape_payload) / self.shape_norm
    }

    /// g(θ_b2, θ_b1) at the joint angles of `y` (1 without a θ_b2 axis or a θ_b1 dependence).
    fn shape(&mut self, y: &[f64]) -> f64 {
        if self.table_theta.is_empty() && self.table_tilt_sin.is_empty() {
            return 1.0;
        }
        self.load_row(y);
        self.shape_of_row()
    }

    /// The table's row at the joint angles of `y` into `row`: at the elbow angle (the only row
    /// without a θ_b2 axis), then moved to link 1's angle θ_b1 under gravity.
    fn load_row(&mut self, y: &[f64]) {
        let np = self.table_payload.len();
        let theta = if self.table_theta.is_empty() {
            0.0
        } else {
            y[self.theta_measurement]
        };
        table_row(
            &self.table_omega2,
            np,
            &self.table_theta,
            theta,
            &mut self.row[..np],
        );
        if !self.table_tilt_sin.is_empty() {
            let (s, c) = (y[TILT_MEASUREMENT].sin(), y[TILT_MEASUREMENT].cos() - 1.0);
            let (mut ts, mut tc) = ([0.0; MAX_TABLE], [0.0; MAX_TABLE]);
            table_row(
                &self.table_tilt_sin,
                np,
                &self.table_theta,
                theta,
                &mut ts[..np],
            );
            table_row(
                &self.table_tilt_cos,
                np,
                &self.table_theta,
                theta,
                &mut tc[..np],
            );
            for ((w, a), b) in self.row[..np].iter_mut().zip(&ts[..np]).zip(&tc[..np]) {
                *w += a * s + b * c;
            }
        }
    }

    fn fit(&mut self, y: &[f64]) {
        let np = self.table_payload.len();
        self.load_row(y);
        // The fitted a0 = κ·g(θ_b2): κ stays constant while the elbow moves within the memory
        // (the table's shape over θ_b2 at the start payload; the same for every payload within
        // ~8 % on the 2DOF rig), and the mass is read at the current angle.
        let g = self.shape_of_row();
        let amp = self.strain_ref * (self.xs[1] * self.xs[1] + self.xs[2] * self.xs[2]).sqrt();
        let raw = y[self.strain];
        if raw <= self.strain_lo || raw >= self.strain_hi {
            self.clip_left = self.clip_hold;
        } else {
            self.clip_left = self.clip_left.saturating_sub(1);
        }
        self.excited = amp >= self.excitation_min && self.clip_left == 0;
        // A fit without confidence has nothing worth keeping after even a short rest.
        let rested = self.rest >= self.rest_min
            || (self.rest >= self.rest_min / 5 && self.confidence < self.conf_min);
        if self.ng > 0 && self.excited && rested {
            self.restart(g);
        }
        self.slow = self.joints_slow(y);
        self.rest = if self.excited {
            0
        } else {
            self.rest.saturating_add(1)
        };
        if self.excited {
            let mut phi = [0.0; MAX_PARAMS];
            phi[0] = -g * self.xs[0];
            phi[1] = -self.xs[1];
            phi[2] = 1.0;
            for j in 0..self.nd {
                // A rate's first derivative is an acceleration; a strain's second is.
                phi[3 + j] = if j < self.nr {
                    self.xr[j][1]
                } else {
                    self.xr[j][2]
                };
            }
            let mut forgetting = self.forgetting;
            let ng0 = 3 + self.nd + if self.convective { CONVECTIVE } else { 0 };
            for k in 0..self.ng {
                // Gravity's moment over the mode's mass: scaled with a0 = κ·g(θ_b2) like the
                // strain it holds.
                phi[ng0 + k] = g * self.xg[k][0];
            }
            if self.convective {
                for (k, x) in self.xc.iter().enumerate() {
                    phi[3 + self.nd + k] = x[0];
                }
                forgetting *= (-(self.travel - self.travel_fit).abs() / ANGLE_MEMORY).exp();
                self.travel_fit = self.travel;
            }
            let z = self.xs[2] - self.softening(y) * self.xs[0];
            self.rls.update(&phi, z, forgetting);
            if self.ng > 0 {
                self.count_rings(g);
            }
            self.fresh = self.fresh.saturating_sub(1);
            if !self.rls.is_finite() {
                // Overflow on absurd data: start the fit again rather than carry NaN.
                self.rls.reset(&self.theta0);
            }
        }
        let row = &self.row[..np];
        let omega2 = self.rls.theta()[0] * g * self.omega2_ref;
        let (kg, slope) = payload_at(row, &self.table_payload, omega2);
        let (lo, hi) = (row[np - 1], row[0]);
        // A frequency well outside what any payload in the schedule gives is no estimate.
        let plausible = omega2 > 0.8 * lo && omega2 < 1.25 * hi;
        if self.rls.updates() > 0 && plausible {
            let sigma = slope.abs() * self.rls.variance(0).max(0.0).sqrt() * g * self.omega2_ref;
            self.estimate = kg;
            // Under gravity only the ringing at the end of a move (every joint slow) is
            // trusted: while the joints move fast, the static strain's terms (their angles
            // changing) trade off against the stiffness within the memory, and the 2DOF fit
            // read up to −40 % with confidence 0.7 during a 0.5 rad step.
            // And only once the mode has been seen ringing ([`RING_MIN`]).
            let trusted =
                self.fresh == 0 && (self.ng == 0 || (self.slow && self.rings >= RING_MIN));
            self.confidence = if trusted {
                1.0 / (1.0 + (sigma / self.sigma_ok).powi(2))
            } else {
                0.0
            };
        } else {
            self.confidence = 0.0;
        }
    }

    /// The latest estimate, kg (the start value until the fit has data).
    pub fn estimate(&self) -> f64 {
        self.estimate
    }

    /// Its confidence in [0, 1].
    pub fn confidence(&self) -> f64 {
        self.confidence
    }

    /// Whether the latest sample advanced the fit.
    pub fn excited(&self) -> bool {
        self.excited
    }

    /// The payload handed to the schedule in the latest step, kg.
    pub fn scheduled(&self) -> f64 {
        self.scheduled
    }

    /// The fit's weighted variance of its prediction errors (normalised units): how well the
    /// model explains the strain.
    pub fn fit_error_variance(&self) -> f64 {
        self.rls.error_variance()
    }

    /// The half-cycles of the mode's ringing seen since the fit's fresh start (gravity only,
    /// else 0; [`RING_MIN`]).
    pub fn ring_half_cycles(&self) -> u32 {
        self.rings
    }

    /// Whether gravity's static strain is fitted ([`PayloadEstimator::with_gravity`]).
    pub fn fits_gravity(&self) -> bool {
        self.ng > 0
    }

    /// The fitted ω₁² of the latest step at θ_b2 = 0, rad²/s².
    pub fn omega2(&self) -> f64 {
        self.rls.theta()[0] * self.omega2_ref
    }
}

/// Whether the arm of `a` bends under gravity (vertical mounting): the schedule's operating
/// points carry a static strain at the estimator's gauge above its excitation threshold (with
/// horizontal mounting it is zero at every point). Derived from the operating points' y0, so
/// that ctl.bin needs no mounting field.
pub fn bends_under_gravity(a: &Artifact) -> bool {
    let Some(p) = a.payload_estimator.as_ref() else {
        return false;
    };
    a.points.iter().any(|pt| {
        pt.y0
            .get(p.strain)
            .is_some_and(|s| s.abs() > p.excitation_min)
    })
}

#[cfg(test)]
mod tests;
