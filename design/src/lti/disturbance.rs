//! The input-disturbance model that makes the LQG loop offset-free.
//!
//! A constant disturbance d (one per input, in the input's unit) is added to the plant input and
//! modelled as a random walk:
//!
//! ```text
//! [x; d]⁺ = [A_d B_d; 0 I] [x; d] + [B_d; 0] u + [G 0; 0 I] [w; w_d],
//! y = [C_m 0] [x; d] + v,        E w_d w_dᵀ = Q_d,
//! ```
//!
//! The Kalman filter designed on this model estimates d; the feedback u = −K_c x̂ − K_d d̂ − K_z z
//! with K_d = I cancels it at the plant input (u + d = −K_c x̂ − K_z z when d̂ = d). The augmented
//! pair is detectable iff (A_d, C_m) is and [A_d − I B_d; C_m 0] has full column rank (no
//! transmission zero of the plant at z = 1).

use nalgebra::DMatrix;

/// The augmented estimator model (A_d, B_d, C_m) → ([A_d B_d; 0 I], [B_d; 0], [C_m 0]).
pub fn augment_input_disturbance(
    a_d: &DMatrix<f64>,
    b_d: &DMatrix<f64>,
    c_m: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a_d.nrows(), b_d.ncols());
    let mut a = DMatrix::zeros(n + m, n + m);
    a.view_mut((0, 0), (n, n)).copy_from(a_d);
    a.view_mut((0, n), (n, m)).copy_from(b_d);
    a.view_mut((n, n), (m, m)).fill_with_identity();
    (a, pad_rows(b_d, m), pad_cols(c_m, m))
}

/// The augmented noise model: G → [G 0; 0 I], Q_w → blockdiag(Q_w, Q_d).
pub fn augment_noise(
    g: &DMatrix<f64>,
    q_w: &DMatrix<f64>,
    q_d: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    (
        block_diag(g, &DMatrix::identity(q_d.nrows(), q_d.nrows())),
        block_diag(q_w, q_d),
    )
}

/// The augmented state feedback [K_c K_d] with K_d = I (m×m): u = −K_c x̂ − d̂.
pub fn augment_feedback(k_c: &DMatrix<f64>) -> DMatrix<f64> {
    let m = k_c.nrows();
    let mut k = pad_cols(k_c, m);
    k.view_mut((0, k_c.ncols()), (m, m)).fill_with_identity();
    k
}

/// `m` with `extra` zero rows below.
pub fn pad_rows(m: &DMatrix<f64>, extra: usize) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(m.nrows() + extra, m.ncols());
    out.rows_mut(0, m.nrows()).copy_from(m);
    out
}

/// `m` with `extra` zero columns to the right.
pub fn pad_cols(m: &DMatrix<f64>, extra: usize) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(m.nrows(), m.ncols() + extra);
    out.columns_mut(0, m.ncols()).copy_from(m);
    out
}

fn block_diag(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(a.nrows() + b.nrows(), a.ncols() + b.ncols());
    out.view_mut((0, 0), a.shape()).copy_from(a);
    out.view_mut(a.shape(), b.shape()).copy_from(b);
    out
}
