//! The stationary Kalman filter in the lab's form (MATLAB's `dlqe`).
//!
//! Model x(t+1) = A x(t) + B u(t) + G w(t), y(t) = C x(t) + v(t), E wwᵀ = Q_w, E vvᵀ = R_v.
//! Time update x̂(t+1|t) = A x̂(t|t) + B u(t); data update
//! x̂(t|t) = x̂(t|t−1) + M (y(t) − C x̂(t|t−1)) with M = P Cᵀ (C P Cᵀ + R_v)⁻¹, where the a-priori
//! covariance P solves the dual Riccati equation
//! P = A P Aᵀ − A P Cᵀ (C P Cᵀ + R_v)⁻¹ C P Aᵀ + G Q_w Gᵀ.

use super::{LtiError, check, dare, symmetrize};
use nalgebra::{Complex, DMatrix};

/// Gain, covariances and error poles of a stationary Kalman filter.
#[derive(Debug, Clone)]
pub struct Kalman {
    /// The data-update gain M (`k_est`), n×p.
    pub k_est: DMatrix<f64>,
    /// The a-priori error covariance P = E[(x − x̂(t|t−1))(…)ᵀ].
    pub p: DMatrix<f64>,
    /// The a-posteriori error covariance Z = P − M C P.
    pub z: DMatrix<f64>,
    /// Eigenvalues of the prediction-error dynamics A − A M C.
    pub poles: Vec<Complex<f64>>,
    /// Relative residual of P in its Riccati equation.
    pub residual: f64,
}

/// Designs the stationary filter; `g` is n×w, `q_w` w×w, `c` p×n, `r_v` p×p.
pub fn dlqe(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    c: &DMatrix<f64>,
    q_w: &DMatrix<f64>,
    r_v: &DMatrix<f64>,
) -> Result<Kalman, LtiError> {
    let n = a.nrows();
    check(g, "G", n, g.ncols())?;
    check(q_w, "Q_w", g.ncols(), g.ncols())?;
    check(c, "C_m", c.nrows(), n)?;
    let gqg = symmetrize(&(g * q_w * g.transpose()));
    let dual = dare(&a.transpose(), &c.transpose(), &gqg, r_v).map_err(|e| match e {
        // Duality: a mode the measurements cannot see, or one the noise does not excite.
        LtiError::NotStabilisable { re, im, abs } => LtiError::NotDetectable { re, im, abs },
        LtiError::NotDetectable { re, im, abs } => LtiError::NotStabilisable { re, im, abs },
        LtiError::NotPositiveDefinite { what: "R" } => {
            LtiError::NotPositiveDefinite { what: "R_v" }
        }
        LtiError::NotPositiveDefinite { .. } => LtiError::NotPositiveDefinite {
            what: "G Q_w Gᵀ (must be positive semidefinite, nonzero)",
        },
        other => other,
    })?;
    let p = dual.x;
    let s = symmetrize(&(c * &p * c.transpose() + r_v));
    // M = P Cᵀ S⁻¹  ⇔  S Mᵀ = C P.
    let k_est = s
        .cholesky()
        .ok_or(LtiError::Singular {
            what: "C P Cᵀ + R_v",
        })?
        .solve(&(c * &p))
        .transpose();
    let z = symmetrize(&(&p - &k_est * c * &p));
    Ok(Kalman {
        k_est,
        p,
        z,
        poles: dual.poles,
        residual: dual.residual,
    })
}
