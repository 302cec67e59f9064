//! The foreshortening sums of one link for the floating-frame assembly (`inertia` has the formulas):
//! G_m, G_x, T3 and T4 contracted with q and q̇, the payload added as one more point at the tip.
//! Allocation-free: the buffers live in the `Workspace`.

use super::ArmModel;

/// Per-link buffers of the foreshortening sums (sized for the largest link, n shape functions).
#[derive(Debug, Clone)]
pub(crate) struct ShortenBuffers {
    /// G_m q, G_x q.
    pub(super) gq: Vec<f64>,
    pub(super) gxq: Vec<f64>,
    /// Y q − ½A3 q: the J_α–q coupling of M (becomes `mcross`); A3 q, A3ᵀq̇, A3 q̇.
    pub(super) mcross: Vec<f64>,
    pub(super) a3q: Vec<f64>,
    pub(super) a3tqd: Vec<f64>,
    pub(super) a3qd: Vec<f64>,
    /// P q and Σm Gq (q̇ᵀGq̇); then the link-vector part of Σm Bᵀv (`evec`).
    pub(super) pq: Vec<f64>,
    pub(super) evec: Vec<f64>,
    /// A3 = Σm ψ(Gq)ᵀ, Y = Σm w G, P = Σm Gq(Gq)ᵀ (n²); X_acd = Σm (Gq)_a G_cd (n³).
    pub(super) a3: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) p: Vec<f64>,
    pub(super) x: Vec<f64>,
}

impl ShortenBuffers {
    pub(crate) fn new(n: usize) -> Self {
        let v = || vec![0.0; n];
        ShortenBuffers {
            gq: v(),
            gxq: v(),
            mcross: v(),
            a3q: v(),
            a3tqd: v(),
            a3qd: v(),
            pq: v(),
            evec: v(),
            a3: vec![0.0; n * n],
            y: vec![0.0; n * n],
            p: vec![0.0; n * n],
            x: vec![0.0; n * n * n],
        }
    }
}

/// One link's foreshortening scalars (payload included when it rides on this link).
pub(super) struct ShortenSums {
    /// qᵀG_m q, qᵀG_m q̇, q̇ᵀG_m q̇.
    pub(super) qgq: f64,
    pub(super) qgqd: f64,
    pub(super) qdgqd: f64,
    /// Added to qᵀM_ψψq in M's J_αJ_αᵀ coefficient: −qᵀG_x q + ¼qᵀPq.
    pub(super) daa: f64,
    /// The J_α coefficient of Σm Bᵀv beyond 2α̇ qᵀM_ψψq̇.
    pub(super) kappa: f64,
}

impl ArmModel {
    /// The foreshortening sums of link `j` at (q, q̇) with a point mass `tip` at its tip and the link's
    /// rate α̇ (see `inertia`). Fills `fs`: gq = G_m q, mcross, evec (the link-vector part of Σm Bᵀv
    /// without −α̇²M_ψψq) and P.
    #[allow(clippy::needless_range_loop)]
    pub(super) fn shorten_sums<const Q: usize>(
        &self,
        j: usize,
        tip: f64,
        ad: f64,
        z: &[f64],
        zd: &[f64],
        fs: &mut ShortenBuffers,
    ) -> ShortenSums {
        let l = &self.links[j];
        let li = &self.inertia.links[j];
        let n = if Q == 0 { l.basis.n() } else { Q };
        let (nn, nnn) = (n * n, n * n * n);
        let q = &z[l.offset..l.offset + n];
        let qd = &zd[l.offset..l.offset + n];
        let ShortenBuffers {
            gq,
            gxq,
            mcross,
            a3q,
            a3tqd,
            a3qd,
            pq,
            evec,
            a3,
            y,
            p,
            x,
        } = fs;
        let (gq, gxq, mcross, a3q, a3tqd, a3qd, pq, evec) = (
            &mut gq[..n],
            &mut gxq[..n],
            &mut mcross[..n],
            &mut a3q[..n],
            &mut a3tqd[..n],
            &mut a3qd[..n],
            &mut pq[..n],
            &mut evec[..n],
        );
        let (a3, y, p, x) = (&mut a3[..nn], &mut y[..nn], &mut p[..nn], &mut x[..nnn]);
        let (gm, gx, t3, t4) = (&li.gm[..nn], &li.gx[..nn], &li.t3[..nnn], &li.t4[..nn * nn]);
        let (mut qgq, mut qgqd, mut qdgqd, mut qgxq, mut qgxqd) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for a in 0..n {
            let (mut g0, mut g1, mut x0) = (0.0, 0.0, 0.0);
            for b in 0..n {
                g0 += gm[a * n + b] * q[b];
                g1 += gm[a * n + b] * qd[b];
                x0 += gx[a * n + b] * q[b];
            }
            gq[a] = g0;
            gxq[a] = x0;
            qgq += q[a] * g0;
            qgqd += qd[a] * g0;
            qdgqd += qd[a] * g1;
            qgxq += q[a] * x0;
            qgxqd += qd[a] * x0;
        }
        // A3_ab = Σ_c T3_abc q_c, Y_bc = Σ_a q_a T3_abc.
        y.fill(0.0);
        for a in 0..n {
            for b in 0..n {
                let row = &t3[a * nn + b * n..a * nn + b * n + n];
                let mut v = 0.0;
                for c in 0..n {
                    v += row[c] * q[c];
                    y[b * n + c] += q[a] * row[c];
                }
                a3[a * n + b] = v;
            }
        }
        let mut wqdgqd = 0.0;
        for a in 0..n {
            let (mut yq, mut a3q_a, mut a3qd_a, mut a3t, mut yqd) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for b in 0..n {
                yq += y[a * n + b] * q[b];
                yqd += y[a * n + b] * qd[b];
                a3q_a += a3[a * n + b] * q[b];
                a3qd_a += a3[a * n + b] * qd[b];
                a3t += a3[b * n + a] * qd[b];
            }
            wqdgqd += qd[a] * yqd;
            mcross[a] = yq;
            a3q[a] = a3q_a;
            a3qd[a] = a3qd_a;
            a3tqd[a] = a3t;
        }
        // X_acd = Σ_b T4_abcd q_b, P_ac = Σ_d X_acd q_d, (Σm Gq q̇ᵀGq̇)_a = Σ_cd X_acd q̇_c q̇_d.
        x.fill(0.0);
        for a in 0..n {
            for b in 0..n {
                let qb = q[b];
                let src = &t4[(a * n + b) * nn..(a * n + b + 1) * nn];
                let dst = &mut x[a * nn..(a + 1) * nn];
                for cd in 0..nn {
                    dst[cd] += qb * src[cd];
                }
            }
        }
        for a in 0..n {
            let mut e = 0.0;
            for c in 0..n {
                let row = &x[a * nn + c * n..a * nn + c * n + n];
                let (mut v, mut vd) = (0.0, 0.0);
                for d in 0..n {
                    v += row[d] * q[d];
                    vd += row[d] * qd[d];
                }
                p[a * n + c] = v;
                e += qd[c] * vd;
            }
            evec[a] = e;
        }
        if tip != 0.0 {
            // The payload as one more point at ξ = L: c = G(L)q, c_d = G(L)q̇.
            let (g_l, psi) = (&l.tip_gram[..nn], &l.tip_psi[..n]);
            let (mut cq, mut cqd, mut cdqd, mut wl, mut wdl) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for a in 0..n {
                let (mut c0, mut c1) = (0.0, 0.0);
                for b in 0..n {
                    c0 += g_l[a * n + b] * q[b];
                    c1 += g_l[a * n + b] * qd[b];
                }
                cq += q[a] * c0;
                cqd += qd[a] * c0;
                cdqd += qd[a] * c1;
                wl += psi[a] * q[a];
                wdl += psi[a] * qd[a];
                // c_a, kept in pq's slot until P q is formed below.
                pq[a] = c0;
            }
            let len = l.length;
            qgq += tip * cq;
            qgqd += tip * cqd;
            qdgqd += tip * cdqd;
            qgxq += tip * len * cq;
            qgxqd += tip * len * cqd;
            wqdgqd += tip * wl * cdqd;
            for a in 0..n {
                let ca = pq[a];
                gq[a] += tip * ca;
                gxq[a] += tip * len * ca;
                mcross[a] += tip * wl * ca;
                a3q[a] += tip * psi[a] * cq;
                a3tqd[a] += tip * wdl * ca;
                a3qd[a] += tip * psi[a] * cqd;
                evec[a] += tip * ca * cdqd;
                for c in 0..n {
                    p[a * n + c] += tip * ca * pq[c];
                }
            }
        }
        let (mut qpq, mut qpqd) = (0.0, 0.0);
        for a in 0..n {
            let mut v = 0.0;
            for c in 0..n {
                v += p[a * n + c] * q[c];
            }
            pq[a] = v;
            qpq += q[a] * v;
            qpqd += qd[a] * v;
        }
        for a in 0..n {
            mcross[a] -= 0.5 * a3q[a];
            evec[a] += 2.0 * ad * (a3tqd[a] - a3qd[a]) + ad * ad * (gxq[a] - 0.5 * pq[a]);
        }
        ShortenSums {
            qgq,
            qgqd,
            qdgqd,
            daa: -qgxq + 0.25 * qpq,
            kappa: 2.0 * ad * (-qgxqd + 0.5 * qpqd) + wqdgqd,
        }
    }
}
