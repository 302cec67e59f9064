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

/// The point at ξ on a link whose shape functions there are `psi`, the link's coordinates starting at
/// `off` in z (q = z[off..], q̇ = zd[off..]). Writes the Jacobian rows into `jx`, `jy` and returns
/// (p, J̇ż).
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn eval_point(
    f: &Frame,
    xi: f64,
    psi: &[f64],
    off: usize,
    z: &[f64],
    zd: &[f64],
    jx: &mut [f64],
    jy: &mut [f64],
) -> ([f64; 2], [f64; 2]) {
    eval_point_inline(f, xi, psi, off, z, zd, jx, jy)
}

/// [`eval_point`], always inlined: the fast assembly calls it with slices of constant length.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn eval_point_inline(
    f: &Frame,
    xi: f64,
    psi: &[f64],
    off: usize,
    z: &[f64],
    zd: &[f64],
    jx: &mut [f64],
    jy: &mut [f64],
) -> ([f64; 2], [f64; 2]) {
    let mut w = 0.0;
    let mut wd = 0.0;
    for (k, p) in psi.iter().enumerate() {
        w += p * z[off + k];
        wd += p * zd[off + k];
    }
    let [c, s] = f.cs;
    let rx = c * xi - s * w;
    let ry = s * xi + c * w;
    let n = jx.len();
    let (jy, jo0, jo1, ja) = (&mut jy[..n], &f.jo[0][..n], &f.jo[1][..n], &f.j_alpha[..n]);
    for i in 0..n {
        jx[i] = jo0[i] - ry * ja[i];
        jy[i] = jo1[i] + rx * ja[i];
    }
    for (k, p) in psi.iter().enumerate() {
        jx[off + k] -= s * p;
        jy[off + k] += c * p;
    }
    let ad = f.alpha_dot;
    let v0 = -2.0 * ad * wd - ad * ad * xi;
    let v1 = -ad * ad * w;
    (
        [f.o[0] + rx, f.o[1] + ry],
        [f.ao[0] + c * v0 - s * v1, f.ao[1] + s * v0 + c * v1],
    )
}

/// ∂²p_y/∂z∂z of the same point, added (times `scale`) into the row-major ndof² `h`:
/// H_y = H_O,y − (R r)_y J_α J_αᵀ − sin α (ψ_q J_αᵀ + J_α ψ_qᵀ). `h_o` is H_O,y (None for a fixed origin).
#[allow(clippy::too_many_arguments)]
pub(crate) fn add_hessian_y(
    f: &Frame,
    h_o: Option<&[f64]>,
    xi: f64,
    psi: &[f64],
    off: usize,
    z: &[f64],
    scale: f64,
    h: &mut [f64],
) {
    let n = f.j_alpha.len();
    let w: f64 = psi.iter().enumerate().map(|(k, p)| p * z[off + k]).sum();
    let [c, s] = f.cs;
    let ry = s * xi + c * w;
    let mut psi_q = vec![0.0; n];
    psi_q[off..off + psi.len()].copy_from_slice(psi);
    for r in 0..n {
        for col in 0..n {
            let mut v = -ry * f.j_alpha[r] * f.j_alpha[col]
                - s * (psi_q[r] * f.j_alpha[col] + f.j_alpha[r] * psi_q[col]);
            if let Some(ho) = h_o {
                v += ho[r * n + col];
            }
            h[r * n + col] += scale * v;
        }
    }
}
