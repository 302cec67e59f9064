//! Floating-frame inertia integrals: the link's lumped mass points summed once at build time, so that
//! M(z), the convective force and gravity become a few closed-form sums over modes.
//!
//! A point (ξ, m) of link j sits at p = O + R(α)[ξ, w], w = ψ·q, so J_p = J_O + R(α) B with the body-frame
//! Jacobian B = [−w J_α; ξ J_α + E ψ] (E places a link vector at the link's q in z) and
//! J̇_p ż = a_O + R(α) v, v = [−2α̇ẇ − α̇²ξ, −α̇² w]. Summing over the points, with
//! m_t = Σm, S_x = Σmξ, I_xx = Σmξ², S = Σmψ, S_xψ = Σmξψ, M_ψψ = Σmψψᵀ:
//! * Σ m J_pᵀJ_p = m_t J_OᵀJ_O + sym(J_bᵀ ΣmB) + (qᵀM_ψψq + I_xx) J_αJ_αᵀ + sym(J_α (E S_xψ)ᵀ) + E M_ψψ Eᵀ,
//!   with J_b = Rᵀ J_O, ΣmB = [−(S·q) J_α; B_c], B_c = S_x J_α + E S and sym(A) = A + Aᵀ;
//! * Σ m J_pᵀ a_p = m_t J_Oᵀa_O + J_bᵀ Σmv + (ΣmB)ᵀ Rᵀa_O + 2α̇ (qᵀM_ψψq̇) J_α − α̇² E M_ψψ q, with
//!   Σmv = [−2α̇ S·q̇ − α̇² S_x, −α̇² S·q] (the α̇² S_xψ·q terms cancel);
//! * Σ m g J_p,y = g (m_t J_O,y − sin α (S·q) J_α + cos α B_c), V_g = g (m_t O_y + sin α S_x + cos α S·q).
//!
//! The foreshortening u = ξ − ½qᵀG(ξ)q (see `arm`) adds −E Gq to B's first row and −½qᵀGq J_α to its
//! second, and R[−q̇ᵀGq̇, 2α̇u̇ + α̇²·½qᵀGq] to the convective acceleration. Its sums need
//! G_m = ΣmG, G_x = ΣmξG, T3_abc = Σmψ_a G_bc and T4_abcd = Σm G_ab G_cd, which `dynamics` contracts
//! with q and q̇ (P = Σm Gq(Gq)ᵀ, Y = Σm w G, …; O(n⁴) per link for n shape functions).
//!
//! The payload is a point of mass m_p at ξ = L, ψ = ψ(L), G = G(L) on the last link, so all of these are
//! affine in m_p; the configuration-independent part of M is stored as M_c0 + m_p M_c1.

use super::LinkBody;

/// The inertia integrals of one link's mass points (Gauss points and lumped tip bodies, not the
/// payload), and the constant vectors of its Jacobian.
#[derive(Debug, Clone)]
pub struct LinkInertia {
    /// m_t = Σ m, kg.
    pub mass: f64,
    /// S_x = Σ m ξ.
    pub sx: f64,
    /// S = Σ m ψ (n).
    pub s: Vec<f64>,
    /// M_ψψ = Σ m ψψᵀ (row-major n×n).
    pub mpp: Vec<f64>,
    /// G_m = Σ m G and G_x = Σ m ξ G (row-major n×n).
    pub gm: Vec<f64>,
    pub gx: Vec<f64>,
    /// T3 = Σ m ψ_a G_bc (n³) and T4 = Σ m G_ab G_cd (n⁴), row-major.
    pub t3: Vec<f64>,
    pub t4: Vec<f64>,
    /// J_α, the constant row of ∂α/∂z (ndof).
    pub j_alpha: Vec<f64>,
    /// B_c = S_x J_α + E S (ndof), and its change per kg of tip mass L J_α + E ψ(L).
    pub bc: Vec<f64>,
    pub bc_tip: Vec<f64>,
}

/// All links' integrals and the configuration-independent part of M.
#[derive(Debug, Clone)]
pub struct FloatingFrame {
    pub links: Vec<LinkInertia>,
    /// M_c0 (payload 0, including the rotational inertias) and M_c1 = ∂M_c/∂m_p, row-major ndof².
    pub m_c0: Vec<f64>,
    pub m_c1: Vec<f64>,
}

/// m Σ (a bᵀ + b aᵀ) or m a aᵀ added into the row-major n² `m`.
fn add_outer(m: &mut [f64], n: usize, scale: f64, a: &[f64], b: &[f64]) {
    for r in 0..n {
        for c in 0..n {
            m[r * n + c] += scale * a[r] * b[c];
        }
    }
}

impl FloatingFrame {
    /// The integrals of `links` (rates of α in `j_alpha`, one row per link) on top of the rotational
    /// inertias `m_rot`.
    pub fn new(links: &[LinkBody], j_alpha: &[Vec<f64>], m_rot: &[f64], ndof: usize) -> Self {
        let mut m_c0 = m_rot.to_vec();
        let mut m_c1 = vec![0.0; ndof * ndof];
        let last = links.len() - 1;
        let mut out = Vec::with_capacity(links.len());
        for (j, (l, ja)) in links.iter().zip(j_alpha).enumerate() {
            let n = l.basis.n();
            let (mut mass, mut sx, mut ixx) = (0.0, 0.0, 0.0);
            let mut s = vec![0.0; n];
            let mut sxpsi = vec![0.0; n];
            let mut mpp = vec![0.0; n * n];
            let (mut gm, mut gx) = (vec![0.0; n * n], vec![0.0; n * n]);
            let (mut t3, mut t4) = (vec![0.0; n * n * n], vec![0.0; n * n * n * n]);
            for (i, &(xi, m)) in l.points.iter().enumerate() {
                let psi = &l.psi[i * n..(i + 1) * n];
                let g = &l.gram[i * n * n..(i + 1) * n * n];
                for (ab, gab) in g.iter().enumerate() {
                    gm[ab] += m * gab;
                    gx[ab] += m * xi * gab;
                    for (cd, gcd) in g.iter().enumerate() {
                        t4[ab * n * n + cd] += m * gab * gcd;
                    }
                }
                for (a, pa) in psi.iter().enumerate() {
                    for (bc, gbc) in g.iter().enumerate() {
                        t3[a * n * n + bc] += m * pa * gbc;
                    }
                }
                mass += m;
                sx += m * xi;
                ixx += m * xi * xi;
                for a in 0..n {
                    s[a] += m * psi[a];
                    sxpsi[a] += m * xi * psi[a];
                    for b in 0..n {
                        mpp[a * n + b] += m * psi[a] * psi[b];
                    }
                }
            }
            let embed = |v: &[f64]| {
                let mut e = vec![0.0; ndof];
                e[l.offset..l.offset + n].copy_from_slice(v);
                e
            };
            let mut bc = embed(&s);
            let mut bc_tip = embed(&l.tip_psi);
            for r in 0..ndof {
                bc[r] += sx * ja[r];
                bc_tip[r] += l.length * ja[r];
            }
            // I_xx J_αJ_αᵀ + sym(J_α (E S_xψ)ᵀ) + E M_ψψ Eᵀ, and the same for a unit mass at the tip.
            let add_const =
                |m: &mut Vec<f64>, ixx: f64, sxpsi: &[f64], mpp: &dyn Fn(usize, usize) -> f64| {
                    add_outer(m, ndof, ixx, ja, ja);
                    let e = embed(sxpsi);
                    add_outer(m, ndof, 1.0, ja, &e);
                    add_outer(m, ndof, 1.0, &e, ja);
                    for a in 0..n {
                        for b in 0..n {
                            m[(l.offset + a) * ndof + l.offset + b] += mpp(a, b);
                        }
                    }
                };
            add_const(&mut m_c0, ixx, &sxpsi, &|a, b| mpp[a * n + b]);
            if j == last {
                let tip_x: Vec<f64> = l.tip_psi.iter().map(|p| l.length * p).collect();
                add_const(&mut m_c1, l.length * l.length, &tip_x, &|a, b| {
                    l.tip_psi[a] * l.tip_psi[b]
                });
            }
            out.push(LinkInertia {
                mass,
                sx,
                s,
                mpp,
                gm,
                gx,
                t3,
                t4,
                j_alpha: ja.clone(),
                bc,
                bc_tip,
            });
        }
        FloatingFrame {
            links: out,
            m_c0,
            m_c1,
        }
    }
}
