//! Discrete linear-quadratic state feedback.

use super::{LtiError, dare};
use nalgebra::{Complex, DMatrix};

/// Gain, Riccati solution and closed-loop poles of a discrete LQR design.
#[derive(Debug, Clone)]
pub struct Lqr {
    /// u = −K x, K = (R + BᵀXB)⁻¹BᵀXA.
    pub k: DMatrix<f64>,
    /// The stabilising solution of X = AᵀXA − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q.
    pub x: DMatrix<f64>,
    /// Eigenvalues of A − BK.
    pub poles: Vec<Complex<f64>>,
    /// Relative residual of X.
    pub residual: f64,
}

/// Minimises Σ xᵢᵀQxᵢ + uᵢᵀRuᵢ subject to xᵢ₊₁ = A xᵢ + B uᵢ (MATLAB/python-control `dlqr`).
pub fn dlqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Lqr, LtiError> {
    let d = dare(a, b, q, r)?;
    Ok(Lqr {
        k: d.k,
        x: d.x,
        poles: d.poles,
        residual: d.residual,
    })
}
