//! The bending energy to fourth order in the deflection. The link's centre line
//! [ξ − ½qᵀG(ξ)q, w(ξ)] (see `arm`) has the curvature κ = w''(1 + ½w'²) + O(q⁵), so
//! ½∫EI κ² = ½qᵀKq + ½∫EI w''² w'² + O(q⁶). The quartic term matters where the arm sags under
//! gravity (held horizontal, a 0.3 kg payload bends the 1DOF link's tip by ≈ 0.13 rad: its first mode
//! is ≈ 1.2 % stiffer than ½qᵀKq alone says).
//!
//! Per link it is one integral, C4_abcd = ∫EI ψ''_a ψ''_b ψ'_c ψ'_d (n⁴, summed at build time), so
//! E4 = ½ Σ C4_abcd q_a q_b q_c q_d and its gradient and Hessian are contractions of C4 with q;
//! nothing visits the quadrature points at run time.

use super::ArmModel;

impl ArmModel {
    /// E4 = ½∫EI w''² w'² summed over the links, J: ¼ Σ_ab q_a q_b (S(q⊗q))_ab with S = C4 + C4ᵀ.
    pub fn curvature_energy(&self, z: &[f64]) -> f64 {
        let mut e = 0.0;
        for l in &self.links {
            let n = l.basis.n();
            let q = &z[l.offset..l.offset + n];
            for (ab, row) in l.curvature_sym[..n.pow(4)].chunks_exact(n * n).enumerate() {
                e += 0.25 * q[ab / n] * q[ab % n] * quad_form(row, q);
            }
        }
        e
    }

    /// rhs −= ∇E4: with Z_ab = Σ_cd C4_abcd q_c q_d (= ∫EI w'² ψ''_aψ''_b) and
    /// Z'_ab = Σ_cd C4_cdab q_c q_d (= ∫EI w''² ψ'_aψ'_b), ∇E4 = (Z + Z')q = (S(q⊗q)) q.
    #[inline]
    pub(crate) fn add_curvature_force(&self, z: &[f64], rhs: &mut [f64]) {
        for l in &self.links {
            // The shipped mode counts get copies with constant trip counts (the loops unroll).
            match l.basis.n() {
                2 => curvature_force::<2>(l, z, rhs),
                3 => curvature_force::<3>(l, z, rhs),
                _ => curvature_force::<0>(l, z, rhs),
            }
        }
    }

    /// ∇E4 at z (ndof; zero on the joints).
    pub fn curvature_gradient(&self, z: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; self.ndof];
        self.add_curvature_force(z, &mut g);
        g.iter_mut().for_each(|v| *v = -*v);
        g
    }

    /// ∂²E4/∂z² at z (row-major ndof²): Z + Z' + 2 sym(X), X_ac = Σ_bd C4_abcd q_b q_d.
    pub fn curvature_hessian(&self, z: &[f64]) -> Vec<f64> {
        let nd = self.ndof;
        let mut h = vec![0.0; nd * nd];
        for l in &self.links {
            let n = l.basis.n();
            let nn = n * n;
            let q = &z[l.offset..l.offset + n];
            let mut blk = vec![0.0; nn];
            for a in 0..n {
                for b in 0..n {
                    for c in 0..n {
                        for d in 0..n {
                            let k = l.curvature[(a * n + b) * nn + c * n + d];
                            blk[a * n + b] += k * q[c] * q[d];
                            blk[c * n + d] += k * q[a] * q[b];
                            let x = 2.0 * k * q[b] * q[d];
                            blk[a * n + c] += x;
                            blk[c * n + a] += x;
                        }
                    }
                }
            }
            for a in 0..n {
                for b in 0..n {
                    h[(l.offset + a) * nd + l.offset + b] += blk[a * n + b];
                }
            }
        }
        h
    }
}

/// One link's share of [`ArmModel::add_curvature_force`]; `N` its number of shape functions when
/// known at compile time (0: read it from the basis).
#[inline(always)]
fn curvature_force<const N: usize>(l: &super::LinkBody, z: &[f64], rhs: &mut [f64]) {
    let n = if N == 0 { l.basis.n() } else { N };
    let nn = n * n;
    let q = &z[l.offset..l.offset + n];
    let r = &mut rhs[l.offset..l.offset + n];
    let mut rows = l.curvature_sym[..nn * nn].chunks_exact(nn);
    for ra in r.iter_mut() {
        let mut f = 0.0;
        for qb in q {
            f += quad_form(rows.next().expect("n² rows"), q) * qb;
        }
        *ra -= f;
    }
}

/// Σ_cd m_cd q_c q_d of a row-major n×n `m`.
#[inline(always)]
fn quad_form(m: &[f64], q: &[f64]) -> f64 {
    let mut t = 0.0;
    for (row, qc) in m.chunks_exact(q.len()).zip(q) {
        let mut v = 0.0;
        for (x, qd) in row.iter().zip(q) {
            v += x * qd;
        }
        t += v * qc;
    }
    t
}
