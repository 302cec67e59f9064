//! Rotor 2 of a 2DOF arm. It turns at N_2 times the joint's own angle θ_b2 − w'³/6 relative to its
//! housing, and the housing with link 1's exact tip tangent β + w'³/6 (β = θ_b1 + w', w' = w_1'(L_1)):
//! its angle is β + N_2θ_b2 − (N_2 − 1)w'³/6, so with the reflected inertia R = N_2²J_m2
//! T = ½R (r·ż)², r = r_0 − c s, r_0 = e_2 + ∂β/∂z / N_2, s = E ψ'(L_1), c = (N_2 − 1)w'²/(2N_2).
//! r_0 r_0ᵀ is in the constant part of M; here the rest: M += R(c² ssᵀ − c sym(s r_0ᵀ)) and, as
//! ∂c/∂z ∥ s, the only convective force R r (ṙ·ż), ṙ·ż = −((N_2 − 1)/N_2) w' (s·ż)².
//! The w'³ term matters: held horizontal with 0.25 kg, link 1's tip slopes by ≈ 0.1 rad and the
//! large reflected inertia makes it worth 0.17 % of the 2DOF first mode.

use super::ArmModel;

/// Rotor 2's constants.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotor2 {
    /// N_2² J_m2, kg·m².
    pub reflected: f64,
    /// N_2.
    pub gear: f64,
    /// r_0 (ndof).
    pub r0: Vec<f64>,
}

impl ArmModel {
    /// Add rotor 2's configuration-dependent inertia to the full `m` (row-major ndof²) and its
    /// convective force to `rhs`.
    #[inline]
    pub(crate) fn add_rotor2(&self, z: &[f64], zd: &[f64], m: &mut [f64], rhs: &mut [f64]) {
        let Some(r2) = &self.rotor2 else { return };
        let n = self.ndof;
        let l1 = &self.links[0];
        let n1 = l1.basis.n();
        let (o, s) = (l1.offset, &l1.tip_slope[..n1]);
        let (mut w1, mut sd) = (0.0, 0.0);
        for ((sk, q), qd) in s.iter().zip(&z[o..o + n1]).zip(&zd[o..o + n1]) {
            w1 += sk * q;
            sd += sk * qd;
        }
        let k = (r2.gear - 1.0) / r2.gear;
        let c = 0.5 * k * w1 * w1;
        let rr = r2.reflected;
        let rdot = -k * w1 * sd * sd;
        let r0 = &r2.r0[..n];
        for a in 0..n1 {
            let row = &mut m[(o + a) * n..(o + a + 1) * n];
            for (mc, r0c) in row.iter_mut().zip(r0) {
                *mc -= rr * c * s[a] * r0c;
            }
            for b in 0..n1 {
                row[o + b] += rr * c * c * s[a] * s[b];
            }
        }
        for (r, row) in m[..n * n].chunks_exact_mut(n).enumerate() {
            let v = rr * c * r0[r];
            for (b, sb) in s.iter().enumerate() {
                row[o + b] -= v * sb;
            }
        }
        // rhs −= R r (ṙ·ż), r = r_0 − c s.
        for (rh, r0r) in rhs[..n].iter_mut().zip(r0) {
            *rh -= rr * r0r * rdot;
        }
        for (rh, sk) in rhs[o..o + n1].iter_mut().zip(s) {
            *rh += rr * c * sk * rdot;
        }
    }
}
