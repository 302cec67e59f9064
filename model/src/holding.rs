//! The static load of a rig at an operating point (`design modes`, `design linearize`): what each
//! drive spends holding the joints against gravity, and what the strain gauges read at rest.
//!
//! The holding torque is the gravity torque ∂V_g/∂θ_j at the equilibrium, u0_j b_u,j; the drive
//! delivers it at θ̇ = 0 with the armature current i = k_p u0/R_a = torque/(η N k_t) and the winding
//! power i²R_a (`actuator`). A gauge's static reading is its row of C_m at the equilibrium x0.

use crate::actuator::Actuator;
use crate::config::{Rig, measurable};
use crate::linear::LinearModel;

/// Above this fraction of its measurable range a gauge's reading at rest is reported: the rest of
/// the range is all that is left for the motion.
pub const GAUGE_WARN_FRACTION: f64 = 0.7;

/// What one joint's drive spends holding the operating point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointHold {
    /// Holding torque at the joint, N·m.
    pub torque: f64,
    /// Holding input u0, V.
    pub input: f64,
    /// Armature voltage and current at rest, V and A.
    pub voltage: f64,
    pub current: f64,
    /// Winding power i²R_a, W.
    pub power: f64,
    /// The amplifier's current limit and the winding's continuous rating, A (inf: none).
    pub current_limit: f64,
    pub continuous_current: f64,
    /// The drive cannot deliver the holding torque: u0 needs more than the supply or the current
    /// limit gives (or more than the DAC range).
    pub cannot_hold: bool,
}

impl JointHold {
    /// |i| / current limit (0 without a limit).
    pub fn limit_fraction(&self) -> f64 {
        self.current.abs() / self.current_limit
    }
    /// The holding current exceeds the winding's continuous rating.
    pub fn over_rating(&self) -> bool {
        self.current.abs() > self.continuous_current
    }
}

/// One strain gauge at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct GaugeAtRest {
    pub name: String,
    /// Reading at the equilibrium, µstrain.
    pub reading: f64,
    /// What the gauge's ADC measures, [lo, hi] µstrain.
    pub range: [f64; 2],
}

impl GaugeAtRest {
    /// The reading as a fraction of the range on its side.
    pub fn fraction(&self) -> f64 {
        let side = if self.reading >= 0.0 {
            self.range[1]
        } else {
            self.range[0]
        };
        if side == 0.0 {
            f64::INFINITY
        } else {
            self.reading / side
        }
    }
    /// Beyond [`GAUGE_WARN_FRACTION`] of the range.
    pub fn near_limit(&self) -> bool {
        self.fraction() > GAUGE_WARN_FRACTION
    }
}

/// The static load at `lin`'s operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticLoad {
    pub joints: Vec<JointHold>,
    pub gauges: Vec<GaugeAtRest>,
}

impl StaticLoad {
    /// Warnings in words (empty: none): holding currents above the rating or the drive's reach,
    /// gauges beyond [`GAUGE_WARN_FRACTION`] of their range.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        for (j, h) in self.joints.iter().enumerate() {
            if h.cannot_hold {
                w.push(format!(
                    "joint {}: the drive cannot hold the operating point (u0 = {:.3} V needs \
                     {:.2} A, {:.1} V)",
                    j + 1,
                    h.input,
                    h.current,
                    h.voltage
                ));
            } else if h.over_rating() {
                w.push(format!(
                    "joint {}: holding current {:.2} A exceeds the continuous rating {} A \
                     ({:.1} W in the winding)",
                    j + 1,
                    h.current.abs(),
                    h.continuous_current,
                    h.power
                ));
            }
        }
        for g in &self.gauges {
            if g.near_limit() {
                w.push(format!(
                    "{}: reads {:.0} µstrain at rest, {:.0} % of its range [{}, {}]",
                    g.name,
                    g.reading,
                    100.0 * g.fraction(),
                    g.range[0],
                    g.range[1]
                ));
            }
        }
        w
    }
}

/// The holding currents and gauge readings of `rig` at the equilibrium `lin` was linearised at.
pub fn static_load(rig: &Rig, lin: &LinearModel) -> StaticLoad {
    let nj = rig.n_joints();
    let joints = rig
        .joints
        .iter()
        .enumerate()
        .map(|(j, jn)| {
            let act = Actuator::new(&jn.motor, rig.fidelity.actuator);
            let u0 = lin.u0[j];
            // The unlimited drive's armature at rest, then whether the limited one matches it.
            let a = act.unlimited().armature(u0, 0.0);
            let limited = act.armature(u0, 0.0);
            let dac = jn.dac.range;
            JointHold {
                torque: u0 * act.torque_gain,
                input: u0,
                voltage: a.voltage,
                current: a.current,
                power: a.current * a.current * jn.motor.resistance,
                current_limit: jn.motor.current_limit,
                continuous_current: jn.motor.continuous_current,
                cannot_hold: limited.voltage_limited
                    || limited.current_limited
                    || !(dac[0]..=dac[1]).contains(&u0),
            }
        })
        .collect();
    let gauges = rig
        .links
        .iter()
        .flat_map(|l| &l.strain_gauges)
        .enumerate()
        .map(|(g, sg)| {
            let row = 2 * nj + g;
            let (lo, hi) = measurable(sg.sensor.adc_range, sg.sensor.gain);
            GaugeAtRest {
                name: lin.measurements[row].name.clone(),
                reading: lin.y0[row],
                range: [lo, hi],
            }
        })
        .collect();
    StaticLoad { joints, gauges }
}

impl std::fmt::Display for StaticLoad {
    /// The table `design modes` and `design linearize` print, then the warnings.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "holding at rest (gear efficiency included):")?;
        for (j, h) in self.joints.iter().enumerate() {
            let rating = if h.continuous_current.is_finite() {
                format!(", rating {} A", h.continuous_current)
            } else {
                String::new()
            };
            let limit = if h.current_limit.is_finite() {
                format!(
                    ", {:.0} % of the {} A limit",
                    100.0 * h.limit_fraction(),
                    h.current_limit
                )
            } else {
                String::new()
            };
            writeln!(
                f,
                "  joint {}: {:.3} N·m, u0 = {:.3} V, i = {:.3} A{limit}{rating}, i²R = {:.2} W",
                j + 1,
                h.torque,
                h.input,
                h.current,
                h.power
            )?;
        }
        for g in &self.gauges {
            writeln!(
                f,
                "  {}: {:.1} µstrain at rest, {:.0} % of [{}, {}]",
                g.name,
                g.reading,
                100.0 * g.fraction(),
                g.range[0],
                g.range[1]
            )?;
        }
        for w in self.warnings() {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}
