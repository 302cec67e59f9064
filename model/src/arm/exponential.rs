//! One step of a fourth-order exponential Runge–Kutta method (Krogstad's ETDRK4-B) for the arm with
//! joint friction: the stiff part of the smoothed Coulomb law, its slope, is linearised at the start
//! of the step and integrated exactly, the rest as by classical RK4.
//!
//! Why: near zero joint velocity the slope τ_s/v_s puts a real pole of ≈ 1 900 rad/s into the
//! shipped 2DOF rigs, three times their fastest mode, and classical RK4 needs two substeps per
//! millisecond to follow it. With the slope taken out, the step is set by the modes alone
//! (docs/model.md, "Simulated rig", has the accuracy study).
//!
//! The linear part, frozen over the step: A = [[0, 0], [0, −M⁻¹PDPᵀ]], with M = M(z_n), P the joint
//! columns of the identity (the joints are z's first coordinates) and D = diag(d_j), d_j the larger
//! of the friction slope at θ̇_j and at the velocity θ̇_j + h θ̈_j the step heads for (so a joint
//! decelerating into the stiff band is linearised there), never negative. With N(x) = f(x) − Ax,
//! z = hA, φ_k the φ-functions (φ_0 = e^z, φ_{k+1}(z) = (φ_k(z) − 1/k!)/z) and φ_k,½ = φ_k(z/2):
//!
//! ```text
//! X2 = φ_0,½ x + h ½φ_1,½ N(x)
//! X3 = φ_0,½ x + h ((½φ_1,½ − φ_2,½) N(x) + φ_2,½ N(X2))
//! X4 = φ_0 x + h ((φ_1 − 2φ_2) N(x) + 2φ_2 N(X3))
//! x⁺ = φ_0 x + h ((φ_1 − 3φ_2 + 4φ_3) N(x) + (2φ_2 − 4φ_3)(N(X2) + N(X3)) + (4φ_3 − φ_2) N(X4))
//! ```
//!
//! (Krogstad 2005; Hochbruck & Ostermann, Acta Numerica 2010, §2.3). At z = 0 the weights are those
//! of classical RK4, and positions, on which A is zero, are advanced exactly as by RK4.
//!
//! A has rank ≤ 2, so no function of the arm's size is needed: with Y = M⁻¹P and the symmetric
//! joints × joints B = D^½ PᵀY D^½ = Q Λ Qᵀ, a weight g(hA) acts on velocities as
//! g(hA) v = g(0) v + Y W Pᵀv, W = D^½ Q diag((g(−hλ) − g(0))/λ) Qᵀ D^½ (its power series summed).

use super::ArmModel;
use super::dynamics::Workspace;
use crate::linalg::cholesky_resolve;

/// The most joints the step handles (their eigenproblem is solved in closed form).
const MAX_JOINTS: usize = 2;

type Joints = [[f64; MAX_JOINTS]; MAX_JOINTS];

/// Buffers of [`ArmModel::exponential_step`], part of [`Workspace`].
#[derive(Debug, Clone, Default)]
pub(crate) struct ExponentialBuffers {
    /// Y = M⁻¹P, one column of ndof per joint.
    y: Vec<f64>,
}

impl ExponentialBuffers {
    pub(crate) fn new(arm: &ArmModel) -> ExponentialBuffers {
        let n = arm.ndof;
        ExponentialBuffers {
            y: vec![0.0; n * MAX_JOINTS],
        }
    }
}

/// One weight g(hA): g(0) on every component, W on the velocities (module doc).
#[derive(Debug, Clone, Copy, Default)]
struct Weight {
    g0: f64,
    w: Joints,
}

impl Weight {
    fn rk4(g0: f64) -> Weight {
        Weight {
            g0,
            w: [[0.0; MAX_JOINTS]; MAX_JOINTS],
        }
    }
}

/// The weights of one step (module doc).
#[derive(Debug, Clone, Copy)]
struct Weights {
    nj: usize,
    d: [f64; MAX_JOINTS],
    /// PᵀY = PᵀM⁻¹P.
    s: Joints,
    e_half: Weight,
    e_full: Weight,
    a21: Weight,
    a31: Weight,
    a32: Weight,
    a41: Weight,
    a43: Weight,
    b1: Weight,
    b23: Weight,
    b4: Weight,
}

impl Weights {
    /// A = 0: the weights of classical RK4.
    fn rk4(nj: usize) -> Weights {
        Weights {
            nj,
            d: [0.0; MAX_JOINTS],
            s: [[0.0; MAX_JOINTS]; MAX_JOINTS],
            e_half: Weight::rk4(1.0),
            e_full: Weight::rk4(1.0),
            a21: Weight::rk4(0.5),
            a31: Weight::rk4(0.0),
            a32: Weight::rk4(0.5),
            a41: Weight::rk4(0.0),
            a43: Weight::rk4(1.0),
            b1: Weight::rk4(1.0 / 6.0),
            b23: Weight::rk4(1.0 / 3.0),
            b4: Weight::rk4(1.0 / 6.0),
        }
    }

    /// ρ = D Pᵀv of a stage at velocities `v`: its N = f − Ax is f + Yρ on the velocities.
    fn rho(&self, v: &[f64]) -> [f64; MAX_JOINTS] {
        let mut r = [0.0; MAX_JOINTS];
        for (j, rj) in r.iter_mut().enumerate().take(self.nj) {
            *rj = self.d[j] * v[j];
        }
        r
    }

    /// out = g_b(hA) base + Σ c·g(hA) N over the terms (g, f, ρ, c), N = f + Yρ, on the velocities.
    /// g(hA) w = g(0) w + Y W Pᵀw, so the sum is the RK4 combination of base and the f's plus
    /// Y t, t = W_b Pᵀbase + Σ c (g(0) ρ + W (Pᵀf + PᵀYρ)): one pass of Y per combination.
    fn combine(
        &self,
        y: &[f64],
        (gb, base): (&Weight, &[f64]),
        terms: &[(&Weight, &[f64], [f64; MAX_JOINTS], f64)],
        out: &mut [f64],
    ) {
        let (n, nj) = (out.len(), self.nj);
        let mut t = [0.0; MAX_JOINTS];
        for (i, ti) in t.iter_mut().enumerate().take(nj) {
            *ti = (0..nj).map(|j| gb.w[i][j] * base[j]).sum();
        }
        for &(g, f, rho, scale) in terms {
            let mut fj = [0.0; MAX_JOINTS];
            for (j, v) in fj.iter_mut().enumerate().take(nj) {
                *v = f[j] + (0..nj).map(|k| self.s[j][k] * rho[k]).sum::<f64>();
            }
            for (i, ti) in t.iter_mut().enumerate().take(nj) {
                let wf: f64 = (0..nj).map(|j| g.w[i][j] * fj[j]).sum();
                *ti += scale * (g.g0 * rho[i] + wf);
            }
        }
        for (r, o) in out.iter_mut().enumerate() {
            let mut v = gb.g0 * base[r];
            for &(g, f, _, scale) in terms {
                v += scale * g.g0 * f[r];
            }
            *o = v;
        }
        for (i, ti) in t.iter().enumerate().take(nj) {
            for (o, yr) in out.iter_mut().zip(&y[i * n..(i + 1) * n]) {
                *o += yr * ti;
            }
        }
    }
}

/// φ_0..φ_4 at z ≤ 0. For |z| ≤ 2, φ_4 by its series and the others by the backward recurrence
/// φ_k = 1/k! + zφ_{k+1}, which is stable there; beyond, forward from e^z, stable for |z| > 1.
fn phis(z: f64) -> [f64; 5] {
    const INV_FACT: [f64; 5] = [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0];
    let mut p = [0.0; 5];
    if z.abs() <= 2.0 {
        // φ_4(z) = Σ z^j/(j + 4)!: after 24 terms the rest is below 2^24/28! ≈ 5e-23.
        let mut term = INV_FACT[4];
        let mut sum = term;
        for j in 1..24 {
            term *= z / (j + 4) as f64;
            sum += term;
        }
        p[4] = sum;
        for k in (0..4).rev() {
            p[k] = INV_FACT[k] + z * p[k + 1];
        }
    } else {
        p[0] = z.exp();
        for k in 0..4 {
            p[k + 1] = (p[k] - INV_FACT[k]) / z;
        }
    }
    p
}

/// The eigenvalues and eigenvectors (columns of q) of the symmetric [[a, b], [b, c]] by one Jacobi
/// rotation (Golub & Van Loan, sym.schur2).
fn sym_eig2(a: f64, b: f64, c: f64) -> ([f64; 2], [[f64; 2]; 2]) {
    if b == 0.0 {
        return ([a, c], [[1.0, 0.0], [0.0, 1.0]]);
    }
    let tau = (c - a) / (2.0 * b);
    let t = 1.0f64.copysign(tau) / (tau.abs() + (1.0 + tau * tau).sqrt());
    let cs = 1.0 / (1.0 + t * t).sqrt();
    let sn = t * cs;
    ([a - t * b, c + t * b], [[cs, sn], [-sn, cs]])
}

impl ArmModel {
    /// One exponential RK4 step of length h (module doc) with u and the disturbance held; classical
    /// RK4 ([`ArmModel::rk4_step`], the same bits) when friction is off. Returns false if the mass
    /// matrix lost positive definiteness (non-finite state).
    pub fn exponential_step(
        &self,
        ws: &mut Workspace,
        x: &mut [f64],
        u: &[f64],
        dist: &[f64],
        h: f64,
    ) -> bool {
        if !self.friction || self.joints.len() > MAX_JOINTS {
            return self.rk4_step(ws, x, u, dist, h);
        }
        let n = self.ndof;
        let mut k = std::mem::take(&mut ws.stage);
        let mut xt = std::mem::take(&mut ws.xtmp);
        let mut b = std::mem::take(&mut ws.exponential);

        let mut ok = self.deriv(ws, x, u, dist, &mut k[0]);
        // ws.m now holds the Cholesky factor of M(z_n), if the solve succeeded.
        let f = if ok {
            self.weights(&ws.m, &x[n..], &k[0][n..], h, &mut b.y)
        } else {
            Weights::rk4(self.joints.len())
        };
        let y = &b.y;
        let (xq, xv) = x.split_at_mut(n);
        let r0 = f.rho(xv);

        // X2, X3, X4: positions as RK4's stages, velocities by the weights.
        for (i, xi) in xq.iter().enumerate() {
            xt[i] = xi + 0.5 * h * k[0][i];
        }
        let n1 = (&f.a21, &k[0][n..], r0, h);
        f.combine(y, (&f.e_half, xv), &[n1], &mut xt[n..]);
        ok &= self.deriv(ws, &xt, u, dist, &mut k[1]);
        let r1 = f.rho(&xt[n..]);

        for (i, xi) in xq.iter().enumerate() {
            xt[i] = xi + 0.5 * h * k[1][i];
        }
        let terms = [(&f.a31, &k[0][n..], r0, h), (&f.a32, &k[1][n..], r1, h)];
        f.combine(y, (&f.e_half, xv), &terms, &mut xt[n..]);
        ok &= self.deriv(ws, &xt, u, dist, &mut k[2]);
        let r2 = f.rho(&xt[n..]);

        for (i, xi) in xq.iter().enumerate() {
            xt[i] = xi + h * k[2][i];
        }
        let terms = [(&f.a41, &k[0][n..], r0, h), (&f.a43, &k[2][n..], r2, h)];
        f.combine(y, (&f.e_full, xv), &terms, &mut xt[n..]);
        ok &= self.deriv(ws, &xt, u, dist, &mut k[3]);
        let r3 = f.rho(&xt[n..]);

        let [k0, k1, k2, k3] = &k;
        for (i, xi) in xq.iter_mut().enumerate() {
            *xi += h / 6.0 * (k0[i] + 2.0 * k1[i] + 2.0 * k2[i] + k3[i]);
        }
        let terms = [
            (&f.b1, &k0[n..], r0, h),
            (&f.b23, &k1[n..], r1, h),
            (&f.b23, &k2[n..], r2, h),
            (&f.b4, &k3[n..], r3, h),
        ];
        f.combine(y, (&f.e_full, xv), &terms, &mut xt[n..]);
        xv.copy_from_slice(&xt[n..]);

        ws.stage = k;
        ws.xtmp = xt;
        ws.exponential = b;
        ok
    }

    /// The step's weights from the joint velocities `v` and accelerations `a` at its start and the
    /// Cholesky factor `chol` of M there; writes Y = M⁻¹P into `y`.
    fn weights(&self, chol: &[f64], v: &[f64], a: &[f64], h: f64, y: &mut [f64]) -> Weights {
        let (n, nj) = (self.ndof, self.joints.len());
        let mut f = Weights::rk4(nj);
        let vs = self.friction_smoothing;
        for (j, jb) in self.joints.iter().enumerate() {
            let act = &jb.actuator;
            let ahead = act.friction_slope(v[j] + h * a[j], vs);
            f.d[j] = act.friction_slope(v[j], vs).max(ahead).max(0.0);
        }
        if f.d.iter().all(|d| *d == 0.0) {
            return f;
        }
        for j in 0..nj {
            let col = &mut y[j * n..(j + 1) * n];
            col.fill(0.0);
            col[j] = 1.0;
            cholesky_resolve(chol, col, n);
        }
        for (i, row) in f.s.iter_mut().enumerate().take(nj) {
            for (j, v) in row.iter_mut().enumerate().take(nj) {
                *v = y[j * n + i];
            }
        }
        let sd = f.d.map(f64::sqrt);
        // B = D^½ PᵀY D^½, symmetrised (PᵀM⁻¹P is symmetric up to rounding).
        let bij = |i: usize, j: usize| 0.5 * (y[j * n + i] + y[i * n + j]) * sd[i] * sd[j];
        let (lam, q) = if nj == 1 {
            ([bij(0, 0), 0.0], [[1.0, 0.0], [0.0, 1.0]])
        } else {
            sym_eig2(bij(0, 0), bij(0, 1), bij(1, 1))
        };
        // (g(−hλ) − g(0))/λ of each weight, written with φ_k(w) − 1/k! = wφ_{k+1}(w).
        let mut diag = [[0.0; MAX_JOINTS]; 10];
        for m in 0..nj {
            let p = phis(-h * lam[m]);
            let ph = phis(-0.5 * h * lam[m]);
            let values = [
                -0.5 * h * ph[1],                      // φ_0,½
                -h * p[1],                             // φ_0
                -0.25 * h * ph[2],                     // ½φ_1,½
                -0.5 * h * (0.5 * ph[2] - ph[3]),      // ½φ_1,½ − φ_2,½
                -0.5 * h * ph[3],                      // φ_2,½
                -h * (p[2] - 2.0 * p[3]),              // φ_1 − 2φ_2
                -2.0 * h * p[3],                       // 2φ_2
                -h * (p[2] - 3.0 * p[3] + 4.0 * p[4]), // φ_1 − 3φ_2 + 4φ_3
                -h * (2.0 * p[3] - 4.0 * p[4]),        // 2φ_2 − 4φ_3
                -h * (4.0 * p[4] - p[3]),              // 4φ_3 − φ_2
            ];
            for (d, v) in diag.iter_mut().zip(values) {
                d[m] = v;
            }
        }
        let w = |dm: &[f64; MAX_JOINTS]| -> Joints {
            let mut out = [[0.0; MAX_JOINTS]; MAX_JOINTS];
            for (i, row) in out.iter_mut().enumerate().take(nj) {
                for (j, o) in row.iter_mut().enumerate().take(nj) {
                    let s: f64 = (0..nj).map(|m| q[i][m] * q[j][m] * dm[m]).sum();
                    *o = sd[i] * sd[j] * s;
                }
            }
            out
        };
        for (g, dm) in [
            &mut f.e_half,
            &mut f.e_full,
            &mut f.a21,
            &mut f.a31,
            &mut f.a32,
            &mut f.a41,
            &mut f.a43,
            &mut f.b1,
            &mut f.b23,
            &mut f.b4,
        ]
        .into_iter()
        .zip(&diag)
        {
            g.w = w(dm);
        }
        f
    }
}

#[cfg(test)]
mod tests;
