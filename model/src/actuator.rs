//! The DC motor in its tacho loop, behind a stiff gear (§19.4.1), seen from the joint.
//!
//! J_m θ̈_m = T_m − f θ̇_m + (k_t/R_a)(V_a − k_e θ̇_m), V_a = k_p (u − k_tg θ̇_m), θ_m = N θ_b, T_b = N T_m
//! reduce to eq. 19.1, θ̈_b = k1 u + k2 T_b + k3 θ̇_b, with
//! k1 = k_t k_p/(R_a J_m N), k2 = 1/(N² J_m), k3 = −(f + k_t (k_p k_tg + k_e)/R_a)/J_m.
//! Multiplied by N² J_m this is the joint torque balance N² J_m θ̈_b = b_u u − c θ̇_b + T_b with the
//! torque gain b_u = N k_t k_p/R_a and the loop damping c = N²(f + k_t (k_p k_tg + k_e)/R_a): that is how
//! the arm model uses it, the reflected rotor inertia N² J_m joining the arm's mass matrix. The
//! first-order form (k1 u + k2 T_b + k3 θ̇_b = 0) keeps b_u and c and drops N² J_m.

use crate::config::{ActuatorOrder, Motor};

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
}

impl Actuator {
    pub fn new(m: &Motor, order: ActuatorOrder) -> Actuator {
        let n = m.gear_ratio;
        let loop_f = m.viscous
            + m.torque_constant * (m.amplifier_gain * m.tacho_gain + m.back_emf) / m.resistance;
        Actuator {
            k1: m.torque_constant * m.amplifier_gain / (m.resistance * m.inertia * n),
            k2: 1.0 / (n * n * m.inertia),
            k3: -loop_f / m.inertia,
            torque_gain: n * m.torque_constant * m.amplifier_gain / m.resistance,
            damping: n * n * loop_f,
            rotor_inertia: match order {
                ActuatorOrder::Second => n * n * m.inertia,
                ActuatorOrder::First => 0.0,
            },
            coulomb: n * m.coulomb,
            stiction: n * m.stiction,
        }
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
