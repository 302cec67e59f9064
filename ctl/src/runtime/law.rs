//! The control law of one sample (equations in the [`super`] module doc) and the bumpless start.

use super::Controller;
use super::linalg::{matvec, matvec_add, matvec_sub, sub};
use super::schedule::interpolate;

impl Controller {
    pub(super) fn bumpless_init(&mut self, y: &[f64]) {
        let k = self.sched.grids.len();
        let np = self.d.n * self.d.p;
        interpolate(&self.pinvs, np, &self.sel[..k], &mut self.pinv_cur);
        let lay = &self.sched.layout;
        let x0 = &self.cur[lay.x0.clone()];
        let y0 = &self.cur[lay.y0.clone()];
        sub(&mut self.e_y, y, y0);
        self.xp.copy_from_slice(x0);
        matvec_add(&mut self.xp, &self.pinv_cur, &self.e_y);
        self.z.fill(0.0);
        self.initialised = true;
    }

    /// `derivs`: the plan's derivatives for the model feedforward (c·K entries, order by order),
    /// or empty for the static map alone.
    pub(super) fn compute(&mut self, y: &[f64], r: &[f64], derivs: &[f64]) {
        let Controller {
            d,
            sched,
            cur,
            xp,
            xf,
            z,
            z_used,
            u,
            v,
            yc,
            sat,
            e_y,
            dx,
            du,
            dr,
            xref,
            dz,
            ..
        } = self;
        let (u_min, u_max, anti_windup) = (&self.u_min, &self.u_max, self.anti_windup);
        let d = *d;
        let lay = &sched.layout;
        let part = |r: &std::ops::Range<usize>| &cur[r.clone()];
        let (a_d, b_d, c_m, c_c) = (
            part(&lay.a_d),
            part(&lay.b_d),
            part(&lay.c_m),
            part(&lay.c_c),
        );
        let (k_est, k_c, k_z) = (part(&lay.k_est), part(&lay.k_c), part(&lay.k_z));
        let (n_x, n_u) = (part(&lay.n_x), part(&lay.n_u));
        let (ff_x, ff_u) = (part(&lay.ff_x), part(&lay.ff_u));
        let (x0, u0, y0) = (part(&lay.x0), part(&lay.u0), part(&lay.y0));
        let c_p = &c_c[..d.c * d.n];

        // Data update: x̂(t|t) = x̂(t|t−1) + k_est (y − y0 − c_m (x̂(t|t−1) − x0)).
        sub(dx, xp, x0);
        sub(e_y, y, y0);
        matvec_sub(e_y, c_m, dx);
        xf.copy_from_slice(xp);
        matvec_add(xf, k_est, e_y);

        // Feed-forward: dr = r − c_p x0, x_ref = x0 + n_x dr, u_ref = u0 + n_u dr.
        dr.copy_from_slice(r);
        matvec_sub(dr, c_p, x0);
        xref.copy_from_slice(x0);
        matvec_add(xref, n_x, dr);
        v.copy_from_slice(u0);
        matvec_add(v, n_u, dr);
        // Model feedforward: x_ref += ff_x [r′; r″; …], u_ref += ff_u [r′; r″; …].
        if !derivs.is_empty() {
            matvec_add(xref, ff_x, derivs);
            matvec_add(v, ff_u, derivs);
        }

        // Control: v = u_ref − k_c (x̂ − x_ref) − k_z z, u = clamp(v).
        sub(dx, xf, xref);
        matvec_sub(v, k_c, dx);
        matvec_sub(v, k_z, z);
        for i in 0..d.m {
            let (lo, hi) = (u_min[i], u_max[i]);
            sat[i] = if v[i] > hi {
                1
            } else if v[i] < lo {
                -1
            } else {
                0
            };
            u[i] = v[i].max(lo).min(hi);
        }

        // Controlled outputs for telemetry: c_c x̂(t|t).
        matvec(yc, c_c, xf);

        // Integral: Δz = r − c_p x̂(t|t), frozen where it deepens a saturation.
        z_used.copy_from_slice(z);
        for j in 0..d.cz {
            dz[j] = r[j] - yc[j];
            if anti_windup {
                let deepens = (0..d.m)
                    .any(|i| sat[i] != 0 && f64::from(sat[i]) * (-k_z[i * d.cz + j] * dz[j]) > 0.0);
                if deepens {
                    dz[j] = 0.0;
                }
            }
            z[j] += dz[j];
        }

        // Time update: x̂(t+1|t) = x0 + a_d (x̂(t|t) − x0) + b_d (u − u0).
        sub(dx, xf, x0);
        sub(du, u, u0);
        xp.copy_from_slice(x0);
        matvec_add(xp, a_d, dx);
        matvec_add(xp, b_d, du);
    }

    pub(super) fn all_finite(&self) -> bool {
        let ok = |v: &[f64]| v.iter().all(|x| x.is_finite());
        ok(&self.u) && ok(&self.xp) && ok(&self.xf) && ok(&self.z)
    }
}
