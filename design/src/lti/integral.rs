//! LQR with integral action, as in §19.5 of the seed.
//!
//! With C_p and C_v the position and velocity rows of C_c (one row per joint), the design model is
//!
//! ```text
//! [x̃; z]_{i+1} = [A_d 0; −C_p I] [x̃; z]_i + [B_d; 0] u_i,
//! ỹ = C̃ [x̃; z],  C̃ = [C_p 0; C_v 0; 0 I],
//! ```
//!
//! weighted by C̃ᵀ diag(q_p, q_v, q_i) C̃ on the state and R = diag(r) on the input; the optimal
//! feedback u = −K_c x̃ − K_z z is the augmented LQR gain split after the n-th column. The weights
//! are per joint (a scalar design repeats its value). Without integral action the state is x̃
//! alone, Q = C_pᵀ diag(q_p) C_p + C_vᵀ diag(q_v) C_v, and K_z has no columns.

use super::{LtiError, check, dlqr};
use nalgebra::{Complex, DMatrix};

/// Per-joint weights (length c) and per-input effort weights (length m).
#[derive(Debug, Clone, PartialEq)]
pub struct IntegralWeights {
    pub q_p: Vec<f64>,
    pub q_v: Vec<f64>,
    pub q_i: Vec<f64>,
    pub r: Vec<f64>,
}

/// Gains, Riccati solution and poles of the (augmented) design.
#[derive(Debug, Clone)]
pub struct LqrIntegral {
    /// m×n state feedback.
    pub k_c: DMatrix<f64>,
    /// m×c integral gain (m×0 without integral action).
    pub k_z: DMatrix<f64>,
    /// Riccati solution of the augmented problem, (n+c_z)².
    pub x: DMatrix<f64>,
    /// Eigenvalues of the augmented state-feedback loop.
    pub poles: Vec<Complex<f64>>,
    pub residual: f64,
}

/// The augmented model ([A_d 0; −C_p I], [B_d; 0]).
pub fn augment(
    a_d: &DMatrix<f64>,
    b_d: &DMatrix<f64>,
    c_p: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m, c) = (a_d.nrows(), b_d.ncols(), c_p.nrows());
    let mut a = DMatrix::zeros(n + c, n + c);
    a.view_mut((0, 0), (n, n)).copy_from(a_d);
    a.view_mut((n, 0), (c, n)).copy_from(&(-c_p));
    a.view_mut((n, n), (c, c)).fill_with_identity();
    let mut b = DMatrix::zeros(n + c, m);
    b.view_mut((0, 0), (n, m)).copy_from(b_d);
    (a, b)
}

/// Designs u = −K_c x̃ − K_z z (or u = −K_c x̃ when `integral` is false).
pub fn dlqr_integral(
    a_d: &DMatrix<f64>,
    b_d: &DMatrix<f64>,
    c_p: &DMatrix<f64>,
    c_v: &DMatrix<f64>,
    w: &IntegralWeights,
    integral: bool,
) -> Result<LqrIntegral, LtiError> {
    let (n, m, c) = (a_d.nrows(), b_d.ncols(), c_p.nrows());
    check(a_d, "A_d", n, n)?;
    check(b_d, "B_d", n, m)?;
    check(c_p, "C_p", c, n)?;
    check(c_v, "C_v", c, n)?;
    let vec_check = |v: &[f64], what: &'static str, len: usize| {
        if v.len() != len {
            Err(LtiError::Dimension {
                what,
                expected_rows: len,
                expected_cols: 1,
                rows: v.len(),
                cols: 1,
            })
        } else {
            Ok(())
        }
    };
    vec_check(&w.q_p, "q_p", c)?;
    vec_check(&w.q_v, "q_v", c)?;
    vec_check(&w.r, "r", m)?;
    let qp = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&w.q_p));
    let qv = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&w.q_v));
    let r = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&w.r));
    let q_x = c_p.tr_mul(&(&qp * c_p)) + c_v.tr_mul(&(&qv * c_v));
    if !integral {
        let lqr = dlqr(a_d, b_d, &q_x, &r)?;
        return Ok(LqrIntegral {
            k_c: lqr.k,
            k_z: DMatrix::zeros(m, 0),
            x: lqr.x,
            poles: lqr.poles,
            residual: lqr.residual,
        });
    }
    vec_check(&w.q_i, "q_i", c)?;
    let (a, b) = augment(a_d, b_d, c_p);
    let mut q = DMatrix::zeros(n + c, n + c);
    q.view_mut((0, 0), (n, n)).copy_from(&q_x);
    for (j, qi) in w.q_i.iter().enumerate() {
        q[(n + j, n + j)] = *qi;
    }
    let lqr = dlqr(&a, &b, &q, &r)?;
    Ok(LqrIntegral {
        k_c: lqr.k.columns(0, n).into_owned(),
        k_z: lqr.k.columns(n, c).into_owned(),
        x: lqr.x,
        poles: lqr.poles,
        residual: lqr.residual,
    })
}
