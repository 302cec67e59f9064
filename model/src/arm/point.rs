//! Kinematics of one mass point: position, Jacobian and convective acceleration (see the module doc of
//! `arm`). Everything here writes into caller-provided buffers.

/// A link's moving frame: origin O with its Jacobian and convective acceleration, angle α with its
/// (constant) Jacobian row and rate.
pub(crate) struct Frame<'a> {
    pub o: [f64; 2],
    pub jo: [&'a [f64]; 2],
    pub ao: [f64; 2],
    pub cs: [f64; 2],
    pub alpha_dot: f64,
    pub j_alpha: &'a [f64],
}

/// The point at arc length ξ on a link whose shape functions there are `psi` and slope Gram matrix
/// `gram` = G(ξ), the link's coordinates starting at `off` in z (q = z[off..], q̇ = zd[off..]). Writes
/// the Jacobian rows into `jx`, `jy` and returns (p, J̇ż). In the link frame the point is at
/// [u, w] = [ξ − ½qᵀGq, ψ·q], so its body Jacobian is [−w J_α − E Gq; u J_α + E ψ] and its
/// convective acceleration R[−2α̇ẇ − α̇²u − q̇ᵀGq̇, 2α̇u̇ − α̇²w] (u̇ = −qᵀGq̇).
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn eval_point(
    f: &Frame,
    xi: f64,
    psi: &[f64],
    gram: &[f64],
    off: usize,
    z: &[f64],
    zd: &[f64],
    jx: &mut [f64],
    jy: &mut [f64],
) -> ([f64; 2], [f64; 2]) {
    eval_point_inline(f, xi, psi, gram, off, z, zd, jx, jy)
}

/// [`eval_point`], always inlined: the fast assembly calls it with slices of constant length.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn eval_point_inline(
    f: &Frame,
    xi: f64,
    psi: &[f64],
    gram: &[f64],
    off: usize,
    z: &[f64],
    zd: &[f64],
    jx: &mut [f64],
    jy: &mut [f64],
) -> ([f64; 2], [f64; 2]) {
    let nq = psi.len();
    let q = &z[off..off + nq];
    let qd = &zd[off..off + nq];
    let mut w = 0.0;
    let mut wd = 0.0;
    for k in 0..nq {
        w += psi[k] * q[k];
        wd += psi[k] * qd[k];
    }
    // qᵀGq, qᵀGq̇ and q̇ᵀGq̇; (Gq)_k is recomputed below where the Jacobian needs it.
    let (mut qgq, mut qgqd, mut qdgqd) = (0.0, 0.0, 0.0);
    for (a, row) in gram[..nq * nq].chunks_exact(nq).enumerate() {
        let (mut gq, mut gqd) = (0.0, 0.0);
        for b in 0..nq {
            gq += row[b] * q[b];
            gqd += row[b] * qd[b];
        }
        qgq += q[a] * gq;
        qgqd += q[a] * gqd;
        qdgqd += qd[a] * gqd;
    }
    let u = xi - 0.5 * qgq;
    let [c, s] = f.cs;
    let rx = c * u - s * w;
    let ry = s * u + c * w;
    let n = jx.len();
    let (jy, jo0, jo1, ja) = (&mut jy[..n], &f.jo[0][..n], &f.jo[1][..n], &f.j_alpha[..n]);
    for i in 0..n {
        jx[i] = jo0[i] - ry * ja[i];
        jy[i] = jo1[i] + rx * ja[i];
    }
    for (k, row) in gram[..nq * nq].chunks_exact(nq).enumerate() {
        let mut gq = 0.0;
        for b in 0..nq {
            gq += row[b] * q[b];
        }
        jx[off + k] -= c * gq + s * psi[k];
        jy[off + k] += c * psi[k] - s * gq;
    }
    let ad = f.alpha_dot;
    let v0 = -2.0 * ad * wd - ad * ad * u - qdgqd;
    let v1 = -2.0 * ad * qgqd - ad * ad * w;
    (
        [f.o[0] + rx, f.o[1] + ry],
        [f.ao[0] + c * v0 - s * v1, f.ao[1] + s * v0 + c * v1],
    )
}

/// ∂²p_y/∂z∂z of the same point, added (times `scale`) into the row-major ndof² `h`:
/// H_y = H_O,y − (R r)_y J_αJ_αᵀ + sym(J_α (cos α ∇u − sin α ∇w)ᵀ) − sin α E G Eᵀ, with ∇u = −E Gq and
/// ∇w = E ψ. `h_o` is H_O,y (None for a fixed origin).
#[allow(clippy::too_many_arguments)]
pub(crate) fn add_hessian_y(
    f: &Frame,
    h_o: Option<&[f64]>,
    xi: f64,
    psi: &[f64],
    gram: &[f64],
    off: usize,
    z: &[f64],
    scale: f64,
    h: &mut [f64],
) {
    let n = f.j_alpha.len();
    let nq = psi.len();
    let q = &z[off..off + nq];
    let w: f64 = psi.iter().zip(q).map(|(p, v)| p * v).sum();
    let gq: Vec<f64> = gram
        .chunks_exact(nq)
        .map(|row| row.iter().zip(q).map(|(g, v)| g * v).sum())
        .collect();
    let qgq: f64 = gq.iter().zip(q).map(|(a, b)| a * b).sum();
    let [c, s] = f.cs;
    let ry = s * (xi - 0.5 * qgq) + c * w;
    // d = cos α ∇u − sin α ∇w, embedded in z.
    let mut d = vec![0.0; n];
    for k in 0..nq {
        d[off + k] = -c * gq[k] - s * psi[k];
    }
    for r in 0..n {
        for col in 0..n {
            let mut v =
                -ry * f.j_alpha[r] * f.j_alpha[col] + d[r] * f.j_alpha[col] + f.j_alpha[r] * d[col];
            if let Some(ho) = h_o {
                v += ho[r * n + col];
            }
            h[r * n + col] += scale * v;
        }
    }
    for a in 0..nq {
        for b in 0..nq {
            h[(off + a) * n + off + b] -= scale * s * gram[a * nq + b];
        }
    }
}
