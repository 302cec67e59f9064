//! The reference assembly: every lumped mass point of every link visited at every call (the form the
//! floating-frame assembly in `dynamics` was derived from). Kept callable so that tests can check the
//! fast path against it and benchmarks can time both; not used by the simulation.

use super::ArmModel;
use super::dynamics::Workspace;
use super::point::{Frame, eval_point};
use crate::linalg::cholesky_solve_in_place;

/// Accumulate one point of mass `m`: M += m(J_xᵀJ_x + J_yᵀJ_y) on the lower triangle of the active
/// indices, rhs −= m Jᵀ a_c, grav += m g J_yᵀ. Returns m g p_y.
#[allow(clippy::too_many_arguments)]
#[inline]
fn accumulate(
    mass: f64,
    g: f64,
    p: [f64; 2],
    a: [f64; 2],
    jx: &[f64],
    jy: &[f64],
    active: &[usize],
    n: usize,
    mm: &mut [f64],
    rhs: &mut [f64],
    grav: &mut [f64],
) -> f64 {
    for (ai, &r) in active.iter().enumerate() {
        let (xr, yr) = (mass * jx[r], mass * jy[r]);
        for &c in &active[..=ai] {
            mm[r * n + c] += xr * jx[c] + yr * jy[c];
        }
        rhs[r] -= xr * a[0] + yr * a[1];
        grav[r] += g * yr;
    }
    mass * g * p[1]
}

impl ArmModel {
    /// The original point-by-point assembly (kept as the reference for the floating-frame one and for
    /// benchmarks): fill `ws.m` (lower triangle, with the rotational part), `ws.rhs` = −Σ m Jᵀ J̇ż and `ws.grav` =
    /// ∂V_g/∂z at (z, ż). Returns the gravity potential V_g = Σ m g p_y.
    pub(crate) fn assemble_reference(&self, z: &[f64], zd: &[f64], ws: &mut Workspace) -> f64 {
        let n = self.ndof;
        let g = self.gravity;
        let Workspace {
            m,
            rhs,
            grav,
            jx,
            jy,
            zero,
            jo2,
            ja1,
            ja2,
            ..
        } = ws;
        m.copy_from_slice(&self.m_rot);
        rhs.iter_mut().for_each(|v| *v = 0.0);
        grav.iter_mut().for_each(|v| *v = 0.0);
        let mut vg = 0.0;
        let last = self.links.len() - 1;

        let l1 = &self.links[0];
        let n1 = l1.basis.n();
        let f1 = Frame {
            o: [0.0; 2],
            jo: [zero, zero],
            ao: [0.0; 2],
            cs: [z[0].cos(), z[0].sin()],
            alpha_dot: zd[0],
            j_alpha: ja1,
        };
        for (i, &(xi, mass)) in l1.points.iter().enumerate() {
            let (p, a) = eval_point(
                &f1,
                xi,
                &l1.psi[i * n1..(i + 1) * n1],
                &l1.gram[i * n1 * n1..(i + 1) * n1 * n1],
                l1.offset,
                z,
                zd,
                jx,
                jy,
            );
            vg += accumulate(mass, g, p, a, jx, jy, &l1.active, n, m, rhs, grav);
        }
        let (tip_p, tip_a) = {
            let [a, b] = jo2;
            eval_point(
                &f1,
                l1.length,
                &l1.tip_psi,
                &l1.tip_gram,
                l1.offset,
                z,
                zd,
                a,
                b,
            )
        };
        if last == 0 {
            // The payload sits at link 1's tip: the point just evaluated, with its Jacobians.
            let [jtx, jty] = &*jo2;
            vg += accumulate(
                self.payload,
                g,
                tip_p,
                tip_a,
                jtx,
                jty,
                &l1.active,
                n,
                m,
                rhs,
                grav,
            );
        } else {
            let l2 = &self.links[1];
            let n2 = l2.basis.n();
            let mut alpha = z[0] + z[1];
            let mut alpha_dot = zd[0] + zd[1];
            for (k, s) in l1.tip_slope.iter().enumerate() {
                alpha += s * z[l1.offset + k];
                alpha_dot += s * zd[l1.offset + k];
            }
            let f2 = Frame {
                o: tip_p,
                jo: [&jo2[0], &jo2[1]],
                ao: tip_a,
                cs: [alpha.cos(), alpha.sin()],
                alpha_dot,
                j_alpha: ja2,
            };
            for (i, &(xi, mass)) in l2.points.iter().enumerate() {
                let (p, a) = eval_point(
                    &f2,
                    xi,
                    &l2.psi[i * n2..(i + 1) * n2],
                    &l2.gram[i * n2 * n2..(i + 1) * n2 * n2],
                    l2.offset,
                    z,
                    zd,
                    jx,
                    jy,
                );
                vg += accumulate(mass, g, p, a, jx, jy, &l2.active, n, m, rhs, grav);
            }
            let (p, a) = eval_point(
                &f2,
                l2.length,
                &l2.tip_psi,
                &l2.tip_gram,
                l2.offset,
                z,
                zd,
                jx,
                jy,
            );
            vg += accumulate(self.payload, g, p, a, jx, jy, &l2.active, n, m, rhs, grav);
            self.add_rotor2(z, zd, m, rhs);
        }
        vg
    }

    /// ẋ = f(x, u) by the reference (point-by-point) assembly; same contract as [`ArmModel::deriv`].
    #[doc(hidden)]
    pub fn deriv_reference(
        &self,
        ws: &mut Workspace,
        x: &[f64],
        u: &[f64],
        dist: &[f64],
        xdot: &mut [f64],
    ) -> bool {
        let n = self.ndof;
        let (z, zd) = x.split_at(n);
        self.assemble_reference(z, zd, ws);
        for r in 0..n {
            ws.rhs[r] -= ws.grav[r];
        }
        self.add_forces(z, zd, u, dist, &mut ws.rhs);
        let ok = cholesky_solve_in_place(&mut ws.m, &mut ws.rhs, n);
        xdot[..n].copy_from_slice(zd);
        xdot[n..].copy_from_slice(&ws.rhs);
        ok
    }

    /// The reference total energy (same contract as [`ArmModel::energy`]).
    #[doc(hidden)]
    pub fn energy_reference(&self, ws: &mut Workspace, x: &[f64]) -> f64 {
        let (z, zd) = x.split_at(self.ndof);
        let vg = self.assemble_reference(z, zd, ws);
        self.kinetic_elastic(ws, z, zd) + vg
    }

    /// One RK4 step through [`ArmModel::deriv_reference`] (same contract as [`ArmModel::rk4_step`]).
    #[doc(hidden)]
    pub fn rk4_step_reference(
        &self,
        ws: &mut Workspace,
        x: &mut [f64],
        u: &[f64],
        dist: &[f64],
        h: f64,
    ) -> bool {
        self.rk4_with(ws, x, u, dist, h, ArmModel::deriv_reference)
    }
}
