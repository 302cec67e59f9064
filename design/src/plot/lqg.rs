//! The LQG loop of a grid point broken at one plant input: the loop transfer function the
//! margins and the Bode plot are computed on, and the closed loop the pole map shows.
//!
//! The loop is broken at the plant input with the whole controller in it: the Kalman filter
//! (including its input-disturbance states `d_*`, if the design has them), the state feedback
//! and the integral action, exactly as `ctl`'s runtime computes u. The disturbance states are
//! states of the controller only: the plant side of the loop is the rig's model without them
//! (they are uncontrollable from the input and would otherwise add spurious modes at z = 1).

use super::PlotError;
use super::freq::DiscreteLoop;
use nalgebra::DMatrix;

fn mat(m: &ctl::Mat) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

/// The number of input-disturbance states of an artifact: its last m states when they are named
/// `d_<input>` after its m inputs in order (added by `[estimator] disturbance_model`), else 0.
pub fn disturbance_states(artifact: &ctl::Artifact) -> usize {
    let (n, m) = (artifact.states.len(), artifact.inputs.len());
    let named = m > 0
        && n > m
        && artifact.states[n - m..]
            .iter()
            .zip(&artifact.inputs)
            .all(|(s, i)| *s == format!("d_{}", i.name));
    if named { m } else { 0 }
}

/// [`lqg_loop`] of grid point `point` of `artifact`, with the plant taken without the
/// artifact's disturbance states ([`disturbance_states`]).
pub fn artifact_loop(
    artifact: &ctl::Artifact,
    point: usize,
    input: usize,
) -> Result<DiscreteLoop, PlotError> {
    let p = artifact.points.get(point).ok_or_else(|| {
        PlotError::Loop(format!("grid point {point} of {}", artifact.points.len()))
    })?;
    lqg_loop(p, artifact.ts, input, disturbance_states(artifact))
}

/// The LQG loop of one grid point broken at plant input `input`, the other inputs closed; the
/// last `n_d` of the n controller states are disturbance states that the plant does not have.
///
/// Plant (the first n_p = n − n_d states) x⁺ = A_p x + B_p v, y = C_mp x. Controller as in
/// `ctl`'s runtime (operating point and reference at zero), on all n states: x̂ = F x̂⁻ + G x
/// with F = I − K_est C_m, G = K_est C_mp; u = −K_c x̂ − K_z z; x̂⁻⁺ = A x̂ + B u;
/// z⁺ = z − C_p x̂ (C_p the first c_z rows of c_c; no z when k_z has no columns). In the state
/// s = [x; x̂⁻; z] the map v → u is s⁺ = A_s s + B_s v, u = C_s s with
///
/// A_s = [[A_p, 0, 0], [(A − B K_c) G, (A − B K_c) F, −B K_z], [−C_p G, −C_p F, I]],
/// B_s = [B_p; 0; 0], C_s = [−K_c G, −K_c F, −K_z].
///
/// Closing every input but `input` (v_j = u_j) and with the negative-feedback sign convention,
/// L = −e_iᵀ C_s (zI − A_s − B_s P C_s)⁻¹ B_s e_i, P = I − e_i e_iᵀ. Closing `input` too
/// (A_L − b c) gives the full closed loop of n_p + n + c_z poles.
pub fn lqg_loop(
    p: &ctl::GridPoint,
    ts: f64,
    input: usize,
    n_d: usize,
) -> Result<DiscreteLoop, PlotError> {
    let (a, b, cm, cc) = (mat(&p.a_d), mat(&p.b_d), mat(&p.c_m), mat(&p.c_c));
    let (kest, kc, kz) = (mat(&p.k_est), mat(&p.k_c), mat(&p.k_z));
    let (n, m, cz) = (a.nrows(), b.ncols(), kz.ncols());
    let dims_ok = a.ncols() == n
        && b.nrows() == n
        && cm.ncols() == n
        && kest.shape() == (n, cm.nrows())
        && kc.shape() == (m, n)
        && kz.nrows() == m
        && cc.ncols() == n
        && cc.nrows() >= cz
        && n_d < n;
    if !dims_ok || input >= m {
        return Err(PlotError::Loop(format!(
            "grid point {:?}: inconsistent dimensions, input {input} of {m} or {n_d} disturbance states of {n}",
            p.at
        )));
    }
    let np = n - n_d;
    let ap = a.view((0, 0), (np, np)).into_owned();
    let bp = b.rows(0, np).into_owned();
    let cmp = cm.columns(0, np).into_owned();
    let cp = cc.rows(0, cz).into_owned();
    let abk = &a - &b * &kc;
    let g = &kest * &cmp;
    let f = DMatrix::identity(n, n) - &kest * &cm;
    let ns = np + n + cz;
    let mut as_ = DMatrix::zeros(ns, ns);
    as_.view_mut((0, 0), (np, np)).copy_from(&ap);
    as_.view_mut((np, 0), (n, np)).copy_from(&(&abk * &g));
    as_.view_mut((np, np), (n, n)).copy_from(&(&abk * &f));
    as_.view_mut((np, np + n), (n, cz)).copy_from(&(-&b * &kz));
    as_.view_mut((np + n, 0), (cz, np)).copy_from(&(-&cp * &g));
    as_.view_mut((np + n, np), (cz, n)).copy_from(&(-&cp * &f));
    as_.view_mut((np + n, np + n), (cz, cz))
        .fill_with_identity();
    let mut bs = DMatrix::zeros(ns, m);
    bs.view_mut((0, 0), (np, m)).copy_from(&bp);
    let mut cs = DMatrix::zeros(m, ns);
    cs.view_mut((0, 0), (m, np)).copy_from(&(-&kc * &g));
    cs.view_mut((0, np), (m, n)).copy_from(&(-&kc * &f));
    cs.view_mut((0, np + n), (m, cz)).copy_from(&(-&kz));
    let mut pm = DMatrix::identity(m, m);
    pm[(input, input)] = 0.0;
    let acl = &as_ + &bs * &pm * &cs;
    let bi = DMatrix::from_iterator(ns, 1, bs.column(input).iter().copied());
    let ci = DMatrix::from_iterator(1, ns, cs.row(input).iter().map(|v| -v));
    DiscreteLoop::new(acl, bi, ci, 0.0, ts)
}
