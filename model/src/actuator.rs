//! The DC motor in its tacho loop, behind a stiff gear (§19.4.1), seen from the joint.
//!
//! J_m θ̈_m = T_m − f θ̇_m + (k_t/R_a)(V_a − k_e θ̇_m), V_a = k_p (u − k_tg θ̇_m), θ_m = N θ_b, T_b = N T_m
//! reduce to eq. 19.1, θ̈_b = k1 u + k2 T_b + k3 θ̇_b, with
//! k1 = k_t k_p/(R_a J_m N), k2 = 1/(N² J_m), k3 = −(f + k_t (k_p k_tg + k_e)/R_a)/J_m.
//! Multiplied by N² J_m this is the joint torque balance N² J_m θ̈_b = b_u u − c θ̇_b + T_b with the
//! torque gain b_u = N k_t k_p/R_a and the loop damping c = N²(f + k_t (k_p k_tg + k_e)/R_a): that is how
//! the arm model uses it, the reflected rotor inertia N² J_m joining the arm's mass matrix. The
//! first-order form (k1 u + k2 T_b + k3 θ̇_b = 0) keeps b_u and c and drops N² J_m.
//!
//! The drive's limits ([`Drive`]): the amplifier's output V_a is clipped to ±supply, the armature
//! current i = (V_a − k_e θ̇_m)/R_a to ±its current limit, and the gear passes η of the motor's
//! electromagnetic torque: the joint torque is η N k_t i − N² f θ̇_b. The efficiency is a symmetric
//! loss (whichever way the power flows) so that inside the limits the law stays linear, the b_u u − c θ̇
//! above with k_t → η k_t in the torque (not in the back-EMF): b_u = η N k_t k_p/R_a,
//! c = N²(f + η k_t (k_p k_tg + k_e)/R_a), and the linear design model is the plant's law there. It is
//! exact when the motor drives the load (holding, lifting, accelerating: what the ratings are about)
//! and understates the braking torque by η² when the load back-drives the motor (a real gear's loss
//! then brakes too). A direction-dependent efficiency would need a smoothed switch at θ̇ = 0 as stiff
//! as the stiction band and has no linearisation at rest.

use crate::config::{ActuatorOrder, Motor};

/// The drive's electrical constants and limits, seen from the joint (θ̇ is the joint rate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// k_p: V_a per volt of reference.
    pub amplifier_gain: f64,
    /// k_p k_tg N: V_a per rad/s of joint rate (the tacho feedback).
    pub tacho_rate: f64,
    /// k_e N: back-EMF per rad/s of joint rate, V·s/rad.
    pub back_emf_rate: f64,
    /// R_a, Ω.
    pub resistance: f64,
    /// η N k_t: joint torque per ampere, N·m/A.
    pub torque_per_amp: f64,
    /// N² f: the motor shaft's viscous friction at the joint, N·m·s/rad.
    pub viscous: f64,
    /// |V_a| ≤ supply, V (inf: no limit).
    pub supply: f64,
    /// |i| ≤ current_limit, A (inf: no limit).
    pub current_limit: f64,
}

/// The armature at one instant: what the drive delivers for a reference u at a joint rate θ̇.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Armature {
    /// The amplifier's output V_a, V (after its supply and current limits).
    pub voltage: f64,
    /// The armature current i, A.
    pub current: f64,
    /// The motor's torque at the joint, η N k_t i − N² f θ̇, N·m.
    pub torque: f64,
    /// V_a was clipped to the supply.
    pub voltage_limited: bool,
    /// i was clipped to the current limit (the amplifier then lowers V_a to R_a i + k_e θ̇_m).
    pub current_limited: bool,
}

/// The joint-side actuator constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// Eq. 19.1 constants.
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    /// Torque per volt of tacho-loop reference, N·m/V.
    pub torque_gain: f64,
    /// Viscous damping of the loop at the joint, N·m·s/rad.
    pub damping: f64,
    /// Reflected rotor inertia N² J_m on the joint (0 for the first-order model), kg·m².
    pub rotor_inertia: f64,
    /// Coulomb and breakaway torques at the joint, N·m.
    pub coulomb: f64,
    pub stiction: f64,
    /// The electrical side and its limits.
    pub drive: Drive,
}

impl Actuator {
    pub fn new(m: &Motor, order: ActuatorOrder) -> Actuator {
        let n = m.gear_ratio;
        // η k_t is the torque constant the joint sees; at η = 1 every product below is the same
        // bits as without the efficiency (1·k_t = k_t).
        let kt = m.gear_efficiency * m.torque_constant;
        let loop_f = m.viscous + kt * (m.amplifier_gain * m.tacho_gain + m.back_emf) / m.resistance;
        Actuator {
            k1: kt * m.amplifier_gain / (m.resistance * m.inertia * n),
            k2: 1.0 / (n * n * m.inertia),
            k3: -loop_f / m.inertia,
            torque_gain: n * kt * m.amplifier_gain / m.resistance,
            damping: n * n * loop_f,
            rotor_inertia: match order {
                ActuatorOrder::Second => n * n * m.inertia,
                ActuatorOrder::First => 0.0,
            },
            coulomb: n * m.coulomb,
            stiction: n * m.stiction,
            drive: Drive {
                amplifier_gain: m.amplifier_gain,
                tacho_rate: m.amplifier_gain * m.tacho_gain * n,
                back_emf_rate: m.back_emf * n,
                resistance: m.resistance,
                torque_per_amp: n * kt,
                viscous: n * n * m.viscous,
                supply: m.supply_voltage,
                current_limit: m.current_limit,
            },
        }
    }

    /// The motor's torque at the joint for the reference `u` (V) at the joint rate `v` (rad/s):
    /// b_u u − c v inside the drive's limits (the same bits as the unlimited law), else that of
    /// [`Actuator::armature`]. Runs in every RK4 stage: the common case costs two comparisons.
    #[inline]
    pub fn drive_torque(&self, u: f64, v: f64) -> f64 {
        let d = &self.drive;
        let va = d.amplifier_gain * u - d.tacho_rate * v;
        if va.abs() <= d.supply
            && (va - d.back_emf_rate * v).abs() <= d.current_limit * d.resistance
        {
            return self.torque_gain * u - self.damping * v;
        }
        self.limited_torque(u, v)
    }

    /// Out of line, so that the common case stays small where it is inlined.
    #[cold]
    #[inline(never)]
    fn limited_torque(&self, u: f64, v: f64) -> f64 {
        self.armature(u, v).torque
    }

    /// The armature for the reference `u` (V) at the joint rate `v` (rad/s): V_a = k_p(u − k_tg θ̇_m)
    /// clipped to ±supply, i = (V_a − k_e θ̇_m)/R_a clipped to ±current limit (the amplifier's
    /// current limit lowers V_a to R_a i + k_e θ̇_m), torque η N k_t i − N² f θ̇.
    pub fn armature(&self, u: f64, v: f64) -> Armature {
        let d = &self.drive;
        let va = d.amplifier_gain * u - d.tacho_rate * v;
        let voltage_limited = va.abs() > d.supply;
        let mut voltage = if voltage_limited {
            d.supply.copysign(va)
        } else {
            va
        };
        let emf = d.back_emf_rate * v;
        let mut current = (voltage - emf) / d.resistance;
        let current_limited = current.abs() > d.current_limit;
        if current_limited {
            current = d.current_limit.copysign(current);
            voltage = d.resistance * current + emf;
        }
        let torque = if voltage_limited || current_limited {
            d.torque_per_amp * current - d.viscous * v
        } else {
            self.torque_gain * u - self.damping * v
        };
        Armature {
            voltage,
            current,
            torque,
            voltage_limited,
            current_limited,
        }
    }

    /// The same actuator without supply and current limits (the unsaturated law of the linear model).
    pub fn unlimited(&self) -> Actuator {
        let mut a = *self;
        a.drive.supply = f64::INFINITY;
        a.drive.current_limit = f64::INFINITY;
        a
    }

    /// Joint friction torque (opposing v) of the smoothed Coulomb–Stribeck law
    /// τ_f = [τ_c + (τ_s − τ_c) e^{−(v/5v_s)²}]·tanh(v/v_s); viscous friction is in `damping`.
    pub fn friction(&self, v: f64, v_s: f64) -> f64 {
        let s = v / (5.0 * v_s);
        (self.coulomb + (self.stiction - self.coulomb) * (-s * s).exp()) * tanh(v / v_s)
    }

    /// dτ_f/dv of [`Actuator::friction`]: τ_s/v_s at v = 0, the stiff part of the joint dynamics.
    pub fn friction_slope(&self, v: f64, v_s: f64) -> f64 {
        let s = v / (5.0 * v_s);
        let e = (-s * s).exp();
        let g = self.coulomb + (self.stiction - self.coulomb) * e;
        let dg = (self.stiction - self.coulomb) * e * (-2.0 * s) / (5.0 * v_s);
        let t = tanh(v / v_s);
        dg * t + g * (1.0 - t * t) / v_s
    }
}

/// tanh x = −expm1(−2|x|) / (2 + expm1(−2|x|)), signed like x: the one `expm1` libm's `tanh`
/// evaluates too, without its range dispatch (the friction law runs in every RK4 stage).
/// Within a few ulp of `f64::tanh` everywhere: expm1 keeps the relative accuracy near 0, and for
/// large |x| it saturates at −1, giving ±1.
fn tanh(x: f64) -> f64 {
    let t = (-2.0 * x.abs()).exp_m1();
    (-t / (2.0 + t)).copysign(x)
}

#[cfg(test)]
mod tests {
    use super::Actuator;

    #[test]
    fn friction_slope_is_the_derivative_of_the_friction_law() {
        let a = Actuator {
            k1: 0.0,
            k2: 0.0,
            k3: 0.0,
            torque_gain: 0.0,
            damping: 0.0,
            rotor_inertia: 0.0,
            coulomb: 0.08,
            stiction: 0.12,
            drive: super::Drive {
                amplifier_gain: 0.0,
                tacho_rate: 0.0,
                back_emf_rate: 0.0,
                resistance: 1.0,
                torque_per_amp: 0.0,
                viscous: 0.0,
                supply: f64::INFINITY,
                current_limit: f64::INFINITY,
            },
        };
        let vs = 0.02;
        assert!((a.friction_slope(0.0, vs) - a.stiction / vs).abs() < 1e-12);
        for k in -400..=400 {
            let v = k as f64 * 5e-4;
            let dv = 1e-7;
            let fd = (a.friction(v + dv, vs) - a.friction(v - dv, vs)) / (2.0 * dv);
            let got = a.friction_slope(v, vs);
            assert!(
                (got - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                "v = {v}: slope {got}, central difference {fd}"
            );
        }
    }

    #[test]
    fn tanh_matches_the_standard_library_to_a_few_ulp() {
        let mut x = 1e-300;
        while x < 800.0 {
            for v in [x, -x, x * 1.37, -x * 2.9] {
                let (got, want) = (super::tanh(v), v.tanh());
                assert!(
                    (got - want).abs() <= 4.0 * f64::EPSILON * want.abs(),
                    "tanh({v}) = {got}, std {want}"
                );
            }
            x *= 1.01;
        }
        assert_eq!(super::tanh(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(super::tanh(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(super::tanh(f64::INFINITY), 1.0);
        assert_eq!(super::tanh(f64::NEG_INFINITY), -1.0);
        assert!(super::tanh(f64::NAN).is_nan());
    }
}
