//! The simulated rig: the nonlinear arm behind simulated converters. Used by both `design simulate` and
//! `rtd --sim`, so it allocates nothing after [`SimRig::new`], is deterministic for a seed and makes no
//! OS call.
//!
//! * Start: at rest in the static equilibrium of θ = 0 at the nominal payload (vertical mounting: links
//!   horizontal, deflected under gravity; holding that pose needs [`SimRig::u_hold`]).
//! * [`SimRig::write`]: DAC saturation to its range and quantisation to its bits, then the plant advances
//!   by dt with u held (zero-order hold) by ⌈dt/h_max⌉ fixed steps of the [`Integrator`]: by default
//!   RK4 with the friction slope integrated exactly ([`ArmModel::exponential_step`]), or classical
//!   RK4 where its own rule admits the same substep ([`Integrator::Auto`]). h_max is the
//!   minimum over the eigenvalues λ of the linearisation (at payload 0, nominal and maximum; the
//!   Coulomb slope only for [`Integrator::Rk4`]) of c/|λ|: c in [0.5, 0.65] for oscillatory modes
//!   by their damping (`modes::rk4_oscillatory`), so the stiffest mode is resolved, and c = 1.0 for
//!   real or heavily damped ones (see `modes::rk4_substep_limit`).
//! * [`SimRig::read`]: the measurements (pots, tachos, strain gauges, see `sensors`) plus Gaussian noise of
//!   each sensor's `noise_std`, converted to volts with its gain, clipped to the ADC range, quantised to its
//!   bits, and converted back to the measurement's unit.
//! * [`SimRig::drive_stats`]: per joint, the samples in which the drive ran into its supply or
//!   current limit and the peak armature voltage, current and winding power (see `actuator`),
//!   checked at every substep.

mod rng;

pub use rng::Rng;

use crate::actuator::Armature;
use crate::arm::{ArmModel, ArmStep, Workspace};
use crate::config::Rig;
use crate::{ModelError, Signal, sensors};
use std::cell::RefCell;

/// How [`SimRig::write`] integrates the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// The substeps of [`Integrator::Exponential`]'s rule, each taken by classical RK4 when RK4's
    /// own rule admits that substep (it costs ≈ 25 % less per step: no weights to form), else by
    /// the exponential step. The 3-mode rigs need the same three substeps per millisecond either
    /// way, the shipped 2-mode 2DOF rig one exponential step where RK4 needs two.
    #[default]
    Auto,
    /// Exponential RK4 with the joints' friction slope integrated exactly
    /// ([`ArmModel::exponential_step`]).
    Exponential,
    /// Classical RK4 ([`ArmModel::rk4_step`]), friction explicit: a reference for accuracy studies.
    Rk4,
}

impl Integrator {
    /// The arm's step function of this integrator ([`Integrator::Auto`]: the exponential step,
    /// the one its substep rule is for; [`SimRig::substeps`] tells which one a write takes).
    pub fn step(self) -> ArmStep {
        match self {
            Integrator::Auto | Integrator::Exponential => ArmModel::exponential_step,
            Integrator::Rk4 => ArmModel::rk4_step,
        }
    }
}

/// How often and how hard one joint's drive ran into its limits, since [`SimRig::new`] or
/// [`SimRig::reset_drive_stats`]. The armature is evaluated at the start of every substep.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveStats {
    /// Samples ([`SimRig::write`] calls) advanced.
    pub samples: u64,
    /// Samples in which the supply clipped the armature voltage at some substep.
    pub voltage_limited: u64,
    /// Samples in which the amplifier's current limit clipped the current at some substep.
    pub current_limited: u64,
    /// Largest |V_a|, V.
    pub peak_voltage: f64,
    /// Largest |i|, A.
    pub peak_current: f64,
    /// Largest winding power i²R_a, W.
    pub peak_power: f64,
}

impl DriveStats {
    /// Whether any limit was hit.
    pub fn limited(&self) -> bool {
        self.voltage_limited > 0 || self.current_limited > 0
    }
}

/// The simulated rig.
#[derive(Debug, Clone)]
pub struct SimRig {
    arm: ArmModel,
    ws: Workspace,
    energy_ws: RefCell<Workspace>,
    x: Vec<f64>,
    t: f64,
    u: Vec<f64>,
    u_hold: Vec<f64>,
    dist: Vec<f64>,
    rng: Rng,
    c_m: Vec<f64>,
    c_tip: Vec<f64>,
    signals: Vec<Signal>,
    gain: Vec<f64>,
    offset: Vec<f64>,
    noise: Vec<f64>,
    adc_lo: Vec<f64>,
    adc_hi: Vec<f64>,
    adc_levels: Vec<f64>,
    range_lo: Vec<f64>,
    range_hi: Vec<f64>,
    dac_lo: Vec<f64>,
    dac_hi: Vec<f64>,
    dac_levels: Vec<f64>,
    drive: Vec<DriveStats>,
    integrator: Integrator,
    /// The substep rule of each integrator, [Exponential, Rk4], s.
    h_rule: [f64; 2],
    h_max: f64,
    rho: f64,
}

/// Clip v to [lo, hi] and round it to the nearest of `levels` equally spaced values spanning the range.
#[inline]
fn quantise(v: f64, lo: f64, hi: f64, levels: f64) -> f64 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(lo, hi) };
    let step = (hi - lo) / (levels - 1.0);
    lo + ((v - lo) / step).round() * step
}

impl SimRig {
    /// The simulated `rig` (its fidelity, its nominal payload as true payload), noise seeded by `seed`.
    pub fn new(rig: &Rig, seed: u64) -> Result<SimRig, ModelError> {
        let arm = ArmModel::new(rig)?;
        let nj = rig.n_joints();
        let ns = arm.n_states();
        let theta0 = vec![0.0; nj];
        let (z0, u_hold) = arm.equilibrium(&theta0)?;
        let mut x = vec![0.0; ns];
        x[..arm.ndof].copy_from_slice(&z0);

        let mut rho: f64 = 0.0;
        let mut h_rule = [f64::INFINITY; 2];
        for p in [0.0, rig.payload, rig.payload_max] {
            let mut a = arm.clone();
            a.payload = p;
            rho = rho.max(crate::modes::stiffest_rate(rig, &a, &theta0)?);
            h_rule[0] = h_rule[0].min(crate::modes::exponential_substep_limit(rig, &a, &theta0)?);
            h_rule[1] = h_rule[1].min(crate::modes::rk4_substep_limit(rig, &a, &theta0)?);
        }
        for h in &mut h_rule {
            if !h.is_finite() {
                *h = 1e-3;
            }
        }

        let cm = sensors::c_m(rig, &arm);
        let cc = sensors::c_c(&arm);
        let c_m: Vec<f64> = (0..cm.nrows())
            .flat_map(|r| (0..ns).map(move |c| (r, c)))
            .map(|(r, c)| cm[(r, c)])
            .collect();
        let c_tip: Vec<f64> = (0..nj)
            .flat_map(|r| (0..ns).map(move |c| (r, c)))
            .map(|(r, c)| cc[(r, c)])
            .collect();
        let sens = sensors::measurement_sensors(rig);
        let gain: Vec<f64> = sens.iter().map(|s| s.gain).collect();
        let adc_lo: Vec<f64> = sens.iter().map(|s| s.adc_range[0]).collect();
        let adc_hi: Vec<f64> = sens.iter().map(|s| s.adc_range[1]).collect();
        let (range_lo, range_hi): (Vec<f64>, Vec<f64>) = sens
            .iter()
            .map(|s| {
                let (a, b) = (s.adc_range[0] / s.gain, s.adc_range[1] / s.gain);
                (a.min(b), a.max(b))
            })
            .unzip();
        let ws = Workspace::new(&arm);
        Ok(SimRig {
            energy_ws: RefCell::new(ws.clone()),
            ws,
            x,
            t: 0.0,
            u: vec![0.0; nj],
            u_hold,
            dist: vec![0.0; nj],
            rng: Rng::new(seed),
            c_m,
            c_tip,
            signals: sensors::measurement_signals(rig),
            gain,
            offset: sensors::measurement_offsets(rig),
            noise: sens.iter().map(|s| s.noise_std).collect(),
            adc_lo,
            adc_hi,
            adc_levels: sens.iter().map(|s| 2f64.powi(s.adc_bits as i32)).collect(),
            range_lo,
            range_hi,
            dac_lo: rig.joints.iter().map(|j| j.dac.range[0]).collect(),
            dac_hi: rig.joints.iter().map(|j| j.dac.range[1]).collect(),
            dac_levels: rig
                .joints
                .iter()
                .map(|j| 2f64.powi(j.dac.bits as i32))
                .collect(),
            drive: vec![DriveStats::default(); nj],
            integrator: Integrator::default(),
            h_rule,
            h_max: h_rule[0],
            rho,
            arm,
        })
    }

    /// Replace the state x = [z; ż] (extra values ignored, missing ones kept).
    pub fn set_initial(&mut self, x: &[f64]) {
        let n = self.x.len().min(x.len());
        self.x[..n].copy_from_slice(&x[..n]);
    }

    /// The state x = [z; ż].
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Change the true payload (kg, ≥ 0) from now on.
    pub fn set_payload(&mut self, kg: f64) {
        self.arm.payload = if kg.is_finite() {
            kg.max(0.0)
        } else {
            self.arm.payload
        };
    }

    /// A constant torque disturbance on each joint, N·m (missing entries are zero).
    pub fn set_disturbance(&mut self, torque: &[f64]) {
        for (j, d) in self.dist.iter_mut().enumerate() {
            *d = torque
                .get(j)
                .copied()
                .filter(|v| v.is_finite())
                .unwrap_or(0.0);
        }
    }

    /// Sample all sensors into `y` (measurement order; see [`SimRig::measurements`]).
    pub fn read(&mut self, y: &mut [f64]) {
        let ns = self.x.len();
        for (i, out) in y.iter_mut().enumerate().take(self.gain.len()) {
            let row = &self.c_m[i * ns..(i + 1) * ns];
            let clean: f64 = row.iter().zip(&self.x).map(|(c, x)| c * x).sum();
            let v = clean + self.offset[i] + self.noise[i] * self.rng.normal();
            let volts = quantise(
                self.gain[i] * v,
                self.adc_lo[i],
                self.adc_hi[i],
                self.adc_levels[i],
            );
            *out = volts / self.gain[i];
        }
    }

    /// Apply u (V, one per joint) through the DAC and advance the plant by dt seconds.
    pub fn write(&mut self, u: &[f64], dt: f64) {
        for j in 0..self.u.len() {
            let v = u.get(j).copied().unwrap_or(0.0);
            self.u[j] = quantise(v, self.dac_lo[j], self.dac_hi[j], self.dac_levels[j]);
        }
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        let (integrator, nsub) = self.substeps(dt);
        let h = dt / nsub as f64;
        let step = integrator.step();
        // [voltage, current] limit hit in this sample, per joint (a rig has 1 or 2).
        let mut hit = [[false; 2]; 2];
        let ndof = self.arm.ndof;
        for _ in 0..nsub {
            self.record_drive(&mut hit, ndof);
            step(&self.arm, &mut self.ws, &mut self.x, &self.u, &self.dist, h);
        }
        for (d, [v, c]) in self.drive.iter_mut().zip(hit) {
            d.samples += 1;
            d.voltage_limited += u64::from(v);
            d.current_limited += u64::from(c);
        }
        self.t += dt;
    }

    /// Fold the armature at the current state into the drive statistics and `hit`.
    fn record_drive(&mut self, hit: &mut [[bool; 2]; 2], ndof: usize) {
        for (j, ((d, jb), h)) in self
            .drive
            .iter_mut()
            .zip(&self.arm.joints)
            .zip(hit.iter_mut())
            .enumerate()
        {
            let a = jb.actuator.armature(self.u[j], self.x[ndof + j]);
            let i = a.current.abs();
            d.peak_voltage = d.peak_voltage.max(a.voltage.abs());
            d.peak_current = d.peak_current.max(i);
            d.peak_power = d.peak_power.max(i * i * jb.actuator.drive.resistance);
            h[0] |= a.voltage_limited;
            h[1] |= a.current_limited;
        }
    }

    /// Per joint, how often and how hard the drive ran into its limits.
    pub fn drive_stats(&self) -> &[DriveStats] {
        &self.drive
    }

    /// Start the drive statistics afresh.
    pub fn reset_drive_stats(&mut self) {
        self.drive.fill(DriveStats::default());
    }

    /// The armature of `joint` now: at the current state with the input last written (after the
    /// DAC) held; None for a joint the rig does not have.
    pub fn armature(&self, joint: usize) -> Option<Armature> {
        let a = &self.arm.joints.get(joint)?.actuator;
        Some(a.armature(self.u[joint], self.x[self.arm.ndof + joint]))
    }

    /// The measured signals (fixed order: pots, tachos, strain gauges).
    pub fn measurements(&self) -> &[Signal] {
        &self.signals
    }

    /// Number of motor inputs.
    pub fn n_inputs(&self) -> usize {
        self.u.len()
    }

    /// The true tip angle of each link (the controlled outputs' first half), rad.
    pub fn tip_angles(&self, out: &mut [f64]) {
        let ns = self.x.len();
        for (j, o) in out.iter_mut().enumerate().take(self.u.len()) {
            *o = self.c_tip[j * ns..(j + 1) * ns]
                .iter()
                .zip(&self.x)
                .map(|(c, x)| c * x)
                .sum();
        }
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Total mechanical energy of the plant, J.
    pub fn energy(&self) -> f64 {
        self.arm.energy(&mut self.energy_ws.borrow_mut(), &self.x)
    }

    /// DAC output limits (lo, hi) per motor, V.
    pub fn dac_limits(&self) -> (&[f64], &[f64]) {
        (&self.dac_lo, &self.dac_hi)
    }

    /// The measurable range (lo, hi) of each measurement, in its unit.
    pub fn sensor_ranges(&self) -> (&[f64], &[f64]) {
        (&self.range_lo, &self.range_hi)
    }

    /// The input that holds the start pose (θ = 0) at the nominal payload, V.
    pub fn u_hold(&self) -> &[f64] {
        &self.u_hold
    }

    /// Largest substep used by [`SimRig::write`], s.
    pub fn max_substep(&self) -> f64 {
        self.h_max
    }

    /// The integrator (never [`Integrator::Auto`]) and the number of substeps that
    /// [`SimRig::write`] takes to advance by `dt` seconds.
    pub fn substeps(&self, dt: f64) -> (Integrator, usize) {
        let nsub = (dt / self.h_max).ceil().max(1.0) as usize;
        let integrator = match self.integrator {
            Integrator::Auto if dt / nsub as f64 <= self.h_rule[1] => Integrator::Rk4,
            Integrator::Auto => Integrator::Exponential,
            other => other,
        };
        (integrator, nsub)
    }

    /// Integrate with `integrator` from now on, at its substep rule (replaces any
    /// [`SimRig::set_max_substep`]).
    pub fn set_integrator(&mut self, integrator: Integrator) {
        self.integrator = integrator;
        self.h_max = match integrator {
            Integrator::Auto | Integrator::Exponential => self.h_rule[0],
            Integrator::Rk4 => self.h_rule[1],
        };
    }

    /// Use substeps of at most `h` seconds from now on instead of the rule's h_max (a fine-step
    /// reference for accuracy studies; ignored unless finite and positive).
    pub fn set_max_substep(&mut self, h: f64) {
        if h.is_finite() && h > 0.0 {
            self.h_max = h;
        }
    }

    /// ρ, the largest |eigenvalue| of the linearisations behind [`SimRig::max_substep`], rad/s.
    pub fn stiffest_rate(&self) -> f64 {
        self.rho
    }

    /// The nonlinear model being simulated.
    pub fn arm(&self) -> &ArmModel {
        &self.arm
    }
}
