//! ẋ = f(x, u): assembly of M(z), the convective and gravity forces (floating-frame form, see
//! `inertia`), the elastic, damping and joint forces, and the in-place Cholesky solve of M z̈ = rhs.
//! Allocation-free after [`Workspace::new`].

use super::ArmModel;
use super::exponential::ExponentialBuffers;
use super::point::{Frame, eval_point_inline};
use super::shorten::ShortenBuffers;
use crate::linalg::cholesky_solve_in_place;

/// A derivative x, u, dist ↦ ẋ with the contract of [`ArmModel::deriv`].
pub(crate) type DerivFn = fn(&ArmModel, &mut Workspace, &[f64], &[f64], &[f64], &mut [f64]) -> bool;

/// Preallocated buffers for [`ArmModel::deriv`], [`ArmModel::energy`], [`ArmModel::rk4_step`] and
/// [`ArmModel::exponential_step`].
/// A workspace belongs to the arm it was made for (that arm's payload may change; its masses and
/// shapes may not).
#[derive(Debug, Clone)]
pub struct Workspace {
    pub(crate) m: Vec<f64>,
    pub(crate) rhs: Vec<f64>,
    /// Σ m g J_yᵀ (the gradient of the gravity potential) after an assembly.
    pub(crate) grav: Vec<f64>,
    pub(crate) jx: Vec<f64>,
    pub(crate) jy: Vec<f64>,
    pub(crate) zero: Vec<f64>,
    pub(crate) jo2: [Vec<f64>; 2],
    pub(crate) ja1: Vec<f64>,
    pub(crate) ja2: Vec<f64>,
    /// M_ψψ q of the current link, B_c, and J_b = Rᵀ J_O (floating-frame assembly).
    mq: Vec<f64>,
    bc: Vec<f64>,
    jb: [Vec<f64>; 2],
    /// ½m_t J_b0, v and ½m_t J_b1 + B_c of the rank-2 updates of link 2's M.
    wv: [Vec<f64>; 3],
    /// The foreshortening sums of the current link.
    fs: ShortenBuffers,
    /// M_c0 + m_p M_c1 for the payload `m_const_payload` it was last formed at (NaN: never).
    m_const: Vec<f64>,
    m_const_payload: f64,
    pub(crate) stage: [Vec<f64>; 4],
    pub(crate) xtmp: Vec<f64>,
    pub(crate) exponential: ExponentialBuffers,
}

impl Workspace {
    pub fn new(arm: &ArmModel) -> Workspace {
        let n = arm.ndof;
        let mut ja1 = vec![0.0; n];
        ja1[0] = 1.0;
        let mut ja2 = ja1.clone();
        if arm.links.len() == 2 {
            ja2[1] = 1.0;
            let l1 = &arm.links[0];
            for (k, s) in l1.tip_slope.iter().enumerate() {
                ja2[l1.offset + k] = *s;
            }
        }
        let ns = 2 * n;
        Workspace {
            m: vec![0.0; n * n],
            rhs: vec![0.0; n],
            grav: vec![0.0; n],
            jx: vec![0.0; n],
            jy: vec![0.0; n],
            zero: vec![0.0; n],
            jo2: [vec![0.0; n], vec![0.0; n]],
            ja1,
            ja2,
            mq: vec![0.0; n],
            bc: vec![0.0; n],
            jb: [vec![0.0; n], vec![0.0; n]],
            wv: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            fs: ShortenBuffers::new(arm.links.iter().map(|l| l.basis.n()).max().unwrap_or(0)),
            m_const: vec![0.0; n * n],
            m_const_payload: f64::NAN,
            stage: [vec![0.0; ns], vec![0.0; ns], vec![0.0; ns], vec![0.0; ns]],
            xtmp: vec![0.0; ns],
            exponential: ExponentialBuffers::new(arm),
        }
    }
}

/// One link's configuration-dependent sums (payload included when it rides on this link).
struct LinkSums {
    /// m_t, S_x, S·q, S·q̇, qᵀM_ψψq, qᵀM_ψψq̇.
    mt: f64,
    sx: f64,
    sq: f64,
    sqd: f64,
    qmq: f64,
    qmqd: f64,
}

impl ArmModel {
    /// The sums of link `j` at (q, q̇) with a point mass `tip` at its tip; writes M_ψψ q into `mq` and
    /// B_c into `bc`.
    ///
    /// `Q` is the link's number of modes when known at compile time (0: read it from the basis).
    fn link_sums<const Q: usize>(
        &self,
        j: usize,
        tip: f64,
        z: &[f64],
        zd: &[f64],
        mq: &mut [f64],
        bc: &mut [f64],
    ) -> LinkSums {
        let l = &self.links[j];
        let li = &self.inertia.links[j];
        let n = if Q == 0 { l.basis.n() } else { Q };
        // Every slice cut to its length up front: the loops below carry no bounds checks.
        let q = &z[l.offset..l.offset + n];
        let qd = &zd[l.offset..l.offset + n];
        let (psi, sv) = (&l.tip_psi[..n], &li.s[..n]);
        let (mut wl, mut wdl, mut sq, mut sqd) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..n {
            wl += psi[k] * q[k];
            wdl += psi[k] * qd[k];
            sq += sv[k] * q[k];
            sqd += sv[k] * qd[k];
        }
        let (mut qmq, mut qmqd) = (0.0, 0.0);
        let twl = tip * wl;
        for ((a, row), mqa) in li.mpp[..n * n]
            .chunks_exact(n)
            .enumerate()
            .zip(&mut mq[..n])
        {
            let mut v = twl * psi[a];
            for (r, qb) in row.iter().zip(q) {
                v += r * qb;
            }
            *mqa = v;
            qmq += q[a] * v;
            qmqd += qd[a] * v;
        }
        for ((out, b), bt) in bc.iter_mut().zip(&li.bc).zip(&li.bc_tip) {
            *out = b + tip * bt;
        }
        LinkSums {
            mt: li.mass + tip,
            sx: li.sx + tip * l.length,
            sq: sq + tip * wl,
            sqd: sqd + tip * wdl,
            qmq,
            qmqd,
        }
    }

    /// Fill `ws.m` (lower triangle, with the rotational part), `ws.rhs` = −Σ m Jᵀ J̇ż and `ws.grav` =
    /// ∂V_g/∂z at (z, ż), in the floating-frame form of `inertia`. Returns the gravity potential
    /// V_g = Σ m g p_y.
    pub(crate) fn assemble(&self, z: &[f64], zd: &[f64], ws: &mut Workspace) -> f64 {
        // The shipped modal arms get a copy compiled for their sizes (ndof N, Q modes per link):
        // with constant trip counts the short loops unroll and lose their bounds checks. The
        // operations and their order are the generic ones, so the results are the same bits.
        let modes = |q: usize| self.links.iter().all(|l| l.basis.n() == q);
        match (self.links.len(), self.ndof) {
            (1, 3) if modes(2) => self.assemble_n::<3, 2>(z, zd, ws),
            (1, 4) if modes(3) => self.assemble_n::<4, 3>(z, zd, ws),
            (2, 6) if modes(2) => self.assemble_n::<6, 2>(z, zd, ws),
            (2, 8) if modes(3) => self.assemble_n::<8, 3>(z, zd, ws),
            _ => self.assemble_n::<0, 0>(z, zd, ws),
        }
    }

    /// [`ArmModel::assemble`] for `N` generalised coordinates and `Q` modes on every link (both
    /// checked by the caller), or for any sizes with `N = Q = 0`.
    fn assemble_n<const N: usize, const Q: usize>(
        &self,
        z: &[f64],
        zd: &[f64],
        ws: &mut Workspace,
    ) -> f64 {
        let n = if N == 0 { self.ndof } else { N };
        let g = self.gravity;
        let p = self.payload;
        let Workspace {
            m,
            rhs,
            grav,
            zero,
            jo2,
            ja1,
            mq,
            bc,
            jb,
            wv,
            fs,
            m_const,
            m_const_payload,
            ..
        } = ws;
        if m_const_payload.to_bits() != p.to_bits() {
            for ((mc, c0), c1) in m_const
                .iter_mut()
                .zip(&self.inertia.m_c0)
                .zip(&self.inertia.m_c1)
            {
                *mc = c0 + p * c1;
            }
            *m_const_payload = p;
        }
        m[..n * n].copy_from_slice(&m_const[..n * n]);
        let last = self.links.len() - 1;

        // Link 1: fixed origin, J_α = e_1.
        let l1 = &self.links[0];
        let tip1 = if last == 0 { p } else { 0.0 };
        let s1 = self.link_sums::<Q>(0, tip1, z, zd, mq, bc);
        let (s, c) = z[0].sin_cos();
        let ad = zd[0];
        let f1s = self.shorten_sums::<Q>(0, tip1, ad, z, zd, fs);
        let n1 = if Q == 0 { l1.basis.n() } else { Q };
        let o1 = l1.offset;
        m[0] += s1.qmq + f1s.daa;
        for a in 0..n1 {
            let row = &mut m[(o1 + a) * n..(o1 + a + 1) * n];
            row[0] += fs.mcross[a];
            for (b, mb) in row[o1..=o1 + a].iter_mut().enumerate() {
                *mb += fs.p[a * n1 + b];
            }
        }
        rhs[..n].fill(0.0);
        rhs[0] -= 2.0 * ad * s1.qmqd + f1s.kappa;
        for ((r, mk), e) in rhs[o1..o1 + n1]
            .iter_mut()
            .zip(&mq[..n1])
            .zip(&fs.evec[..n1])
        {
            *r += ad * ad * mk - e;
        }
        for (gr, b) in grav[..n].iter_mut().zip(&bc[..n]) {
            *gr = g * c * b;
        }
        grav[0] -= g * (s * s1.sq + 0.5 * c * f1s.qgq);
        for (gr, gq) in grav[o1..o1 + n1].iter_mut().zip(&fs.gq[..n1]) {
            *gr -= g * s * gq;
        }
        let mut vg = g * (s * (s1.sx - 0.5 * f1s.qgq) + c * s1.sq);
        if last == 0 {
            return vg;
        }

        // Link 2: origin at link 1's tip, α = θ_b1 + w_1'(L_1) + θ_b2.
        // Slices cut to n and n1 so that the inlined kinematics see constant lengths.
        let f1 = Frame {
            o: [0.0; 2],
            jo: [&zero[..n], &zero[..n]],
            ao: [0.0; 2],
            cs: [c, s],
            alpha_dot: ad,
            j_alpha: &ja1[..n],
        };
        let (o, ao) = {
            let [a, b] = jo2;
            let psi = &l1.tip_psi[..n1];
            let gram = &l1.tip_gram[..n1 * n1];
            eval_point_inline(
                &f1,
                l1.length,
                psi,
                gram,
                l1.offset,
                z,
                zd,
                &mut a[..n],
                &mut b[..n],
            )
        };
        let l2 = &self.links[1];
        let ja = &self.inertia.links[1].j_alpha[..n];
        let (mut alpha, mut ad) = (0.0, 0.0);
        for ((j, q), qd) in ja.iter().zip(z).zip(zd) {
            alpha += j * q;
            ad += j * qd;
        }
        let s2 = self.link_sums::<Q>(1, p, z, zd, mq, bc);
        let f2s = self.shorten_sums::<Q>(1, p, ad, z, zd, fs);
        let n2 = if Q == 0 { l2.basis.n() } else { Q };
        let o2 = l2.offset;
        let (s, c) = alpha.sin_cos();
        let (jox, joy) = (&jo2[0][..n], &jo2[1][..n]);
        let [jb0, jb1] = jb;
        let [w0, v, w1] = wv;
        let (jb0, jb1, w0, v, w1, bc) = (
            &mut jb0[..n],
            &mut jb1[..n],
            &mut w0[..n],
            &mut v[..n],
            &mut w1[..n],
            &bc[..n],
        );
        // M += m_t(J_b0J_b0ᵀ + J_b1J_b1ᵀ) + sym(J_b0 ΣB_xᵀ) + sym(J_b1 ΣB_yᵀ) + Σm BᵀB
        //    = sym(J_b0 w0ᵀ) + sym(J_α vᵀ) + sym(J_b1 w1ᵀ) + E P Eᵀ with w0 = ½m_t J_b0 − E G_m q,
        // v = ½(qᵀM_ψψq − qᵀG_x q + ¼qᵀPq) J_α − (S·q) J_b0 + E(mcross),
        // w1 = ½m_t J_b1 + B_c − ½qᵀG_m q J_α (J_OᵀJ_O = J_bᵀJ_b as R is a rotation).
        let hm = 0.5 * s2.mt;
        let hq = 0.5 * (s2.qmq + f2s.daa);
        let hg = 0.5 * f2s.qgq;
        for r in 0..n {
            jb0[r] = c * jox[r] + s * joy[r];
            jb1[r] = -s * jox[r] + c * joy[r];
            w0[r] = hm * jb0[r];
            v[r] = hq * ja[r] - s2.sq * jb0[r];
            w1[r] = hm * jb1[r] + bc[r] - hg * ja[r];
        }
        for a in 0..n2 {
            w0[o2 + a] -= fs.gq[a];
            v[o2 + a] += fs.mcross[a];
        }
        for (r, row) in m[..n * n].chunks_exact_mut(n).enumerate() {
            let (b0r, b1r, jar) = (jb0[r], jb1[r], ja[r]);
            let (w0r, vr, w1r) = (w0[r], v[r], w1[r]);
            let k = r + 1;
            // Equal-length slices: the indexed loop has no bounds checks.
            let (row, b0, w0, ja, v, b1, w1) = (
                &mut row[..k],
                &jb0[..k],
                &w0[..k],
                &ja[..k],
                &v[..k],
                &jb1[..k],
                &w1[..k],
            );
            for c in 0..k {
                row[c] +=
                    b0r * w0[c] + w0r * b0[c] + jar * v[c] + vr * ja[c] + b1r * w1[c] + w1r * b1[c];
            }
        }
        for a in 0..n2 {
            let row = &mut m[(o2 + a) * n + o2..(o2 + a) * n + o2 + a + 1];
            for (b, mb) in row.iter_mut().enumerate() {
                *mb += fs.p[a * n2 + b];
            }
        }
        // Σ m Jᵀ a_p with Σmv and a_O in the link frame.
        let mv0 = -2.0 * ad * s2.sqd - ad * ad * (s2.sx - hg) - f2s.qdgqd;
        let mv1 = -2.0 * ad * f2s.qgqd - ad * ad * s2.sq;
        let ab0 = c * ao[0] + s * ao[1];
        let ab1 = -s * ao[0] + c * ao[1];
        let ka = -s2.sq * ab0 + 2.0 * ad * s2.qmqd - hg * ab1 + f2s.kappa;
        let (ao0, ao1) = (s2.mt * ao[0], s2.mt * ao[1]);
        let (gm, gs, gc) = (g * s2.mt, g * s * s2.sq, g * c);
        let (rhs_n, grav_n) = (&mut rhs[..n], &mut grav[..n]);
        for r in 0..n {
            rhs_n[r] -= jox[r] * ao0
                + joy[r] * ao1
                + jb0[r] * mv0
                + jb1[r] * mv1
                + ka * ja[r]
                + ab1 * bc[r];
            grav_n[r] += gm * joy[r] - (gs + gc * hg) * ja[r] + gc * bc[r];
        }
        for (((r, gr), mk), (gq, e)) in rhs[o2..o2 + n2]
            .iter_mut()
            .zip(&mut grav[o2..o2 + n2])
            .zip(&mq[..n2])
            .zip(fs.gq[..n2].iter().zip(&fs.evec[..n2]))
        {
            *r += ad * ad * mk + ab0 * gq - e;
            *gr -= g * s * gq;
        }
        vg += g * (s2.mt * o[1] + s * (s2.sx - hg) + c * s2.sq);
        self.add_rotor2(z, zd, m, rhs);
        vg
    }

    /// Generalised forces that are not inertial or gravitational, added to `rhs`: −K z − ∇E4 − D ż and at each
    /// joint b_u u − c θ̇ (within the drive's limits, `actuator`) − τ_f(θ̇) + τ_dist.
    pub(crate) fn add_forces(
        &self,
        z: &[f64],
        zd: &[f64],
        u: &[f64],
        dist: &[f64],
        rhs: &mut [f64],
    ) {
        let n = self.ndof;
        // K and D are block diagonal, one block per link.
        for l in &self.links {
            let span = l.offset..l.offset + l.basis.n();
            let (zs, zds) = (&z[span.clone()], &zd[span.clone()]);
            for r in span.clone() {
                let cols = r * n + span.start..r * n + span.end;
                let mut s = 0.0;
                for (((k, d), zc), zdc) in self.k[cols.clone()]
                    .iter()
                    .zip(&self.d[cols])
                    .zip(zs)
                    .zip(zds)
                {
                    s += k * zc + d * zdc;
                }
                rhs[r] -= s;
            }
        }
        self.add_curvature_force(z, rhs);
        for (j, jb) in self.joints.iter().enumerate() {
            let a = &jb.actuator;
            let mut t = a.drive_torque(u[j], zd[j]) + dist.get(j).copied().unwrap_or(0.0);
            if self.friction {
                t -= a.friction(zd[j], self.friction_smoothing);
            }
            rhs[j] += t;
            if j == 1 && self.second_order {
                // The elbow motor turns link 2 against its housing, whose angle is link 1's tip
                // tangent θ_b1 + w' + w'³/6 (w' = w_1'(L_1)), not the θ_b1 + w' that θ_b2 is measured
                // from: its torque acts on θ_b2 − w'³/6, i.e. along e_2 − ½w'² E ψ'(L_1).
                let l1 = &self.links[0];
                let n1 = l1.basis.n();
                let slope = &l1.tip_slope[..n1];
                let q = &z[l1.offset..l1.offset + n1];
                let w1: f64 = slope.iter().zip(q).map(|(s, v)| s * v).sum();
                let ht = 0.5 * w1 * w1 * t;
                for (r, s) in rhs[l1.offset..l1.offset + n1].iter_mut().zip(slope) {
                    *r -= ht * s;
                }
            }
        }
    }

    /// w_1'(L_1), the slope at link 1's tip of a 2DOF arm (0 for 1DOF): the elbow torque's direction
    /// e_2 − ½w'² E ψ'(L_1) (see `add_forces`).
    pub fn elbow_tip_slope(&self, z: &[f64]) -> f64 {
        if self.joints.len() < 2 || !self.second_order {
            return 0.0;
        }
        let l1 = &self.links[0];
        let n1 = l1.basis.n();
        l1.tip_slope
            .iter()
            .zip(&z[l1.offset..l1.offset + n1])
            .map(|(s, v)| s * v)
            .sum()
    }

    /// ẋ = f(x, u) with a constant joint torque disturbance `dist` (N·m, may be empty). Returns false if
    /// the mass matrix lost positive definiteness (non-finite state).
    pub fn deriv(
        &self,
        ws: &mut Workspace,
        x: &[f64],
        u: &[f64],
        dist: &[f64],
        xdot: &mut [f64],
    ) -> bool {
        let n = self.ndof;
        let (z, zd) = x.split_at(n);
        self.assemble(z, zd, ws);
        for r in 0..n {
            ws.rhs[r] -= ws.grav[r];
        }
        self.add_forces(z, zd, u, dist, &mut ws.rhs);
        let ok = cholesky_solve_in_place(&mut ws.m, &mut ws.rhs, n);
        xdot[..n].copy_from_slice(zd);
        xdot[n..].copy_from_slice(&ws.rhs);
        ok
    }

    /// Total mechanical energy T + V_elastic + V_gravity = ½żᵀM(z)ż + ½qᵀKq + E4(q) + Σ m g p_y, J.
    pub fn energy(&self, ws: &mut Workspace, x: &[f64]) -> f64 {
        let (z, zd) = x.split_at(self.ndof);
        let vg = self.assemble(z, zd, ws);
        self.kinetic_elastic(ws, z, zd) + vg
    }

    /// ½żᵀMż + ½qᵀKq + E4(q) from the lower triangle of an assembled `ws.m`.
    pub(crate) fn kinetic_elastic(&self, ws: &Workspace, z: &[f64], zd: &[f64]) -> f64 {
        let n = self.ndof;
        let mut t = 0.0;
        let mut ve = 0.0;
        for r in 0..n {
            for c in 0..=r {
                let f = if r == c { 0.5 } else { 1.0 };
                t += f * ws.m[r * n + c] * zd[r] * zd[c];
            }
            for c in 0..n {
                ve += 0.5 * z[r] * self.k[r * n + c] * z[c];
            }
        }
        t + ve + self.curvature_energy(z)
    }

    /// One classical RK4 step of length h with u and the disturbance held constant.
    pub fn rk4_step(
        &self,
        ws: &mut Workspace,
        x: &mut [f64],
        u: &[f64],
        dist: &[f64],
        h: f64,
    ) -> bool {
        self.rk4_with(ws, x, u, dist, h, ArmModel::deriv)
    }

    /// One classical RK4 step through the derivative `f`.
    pub(crate) fn rk4_with(
        &self,
        ws: &mut Workspace,
        x: &mut [f64],
        u: &[f64],
        dist: &[f64],
        h: f64,
        f: DerivFn,
    ) -> bool {
        let ns = x.len();
        let mut stages = std::mem::take(&mut ws.stage);
        let mut xt = std::mem::take(&mut ws.xtmp);
        let mut ok = f(self, ws, x, u, dist, &mut stages[0]);
        for i in 0..ns {
            xt[i] = x[i] + 0.5 * h * stages[0][i];
        }
        ok &= f(self, ws, &xt, u, dist, &mut stages[1]);
        for i in 0..ns {
            xt[i] = x[i] + 0.5 * h * stages[1][i];
        }
        ok &= f(self, ws, &xt, u, dist, &mut stages[2]);
        for i in 0..ns {
            xt[i] = x[i] + h * stages[2][i];
        }
        ok &= f(self, ws, &xt, u, dist, &mut stages[3]);
        for i in 0..ns {
            x[i] +=
                h / 6.0 * (stages[0][i] + 2.0 * stages[1][i] + 2.0 * stages[2][i] + stages[3][i]);
        }
        ws.stage = stages;
        ws.xtmp = xt;
        ok
    }
}
