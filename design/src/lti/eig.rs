//! Eigenvalues of a general real matrix through nalgebra's real Schur form.

use super::{LtiError, check};
use nalgebra::{Complex, DMatrix};

/// The eigenvalues (poles, for a discrete system matrix) of a square matrix.
pub fn poles(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, LtiError> {
    let n = m.nrows();
    check(m, "matrix for eigenvalues", n, n)?;
    if n == 0 {
        return Ok(Vec::new());
    }
    ctl::verify::closed_loop::eigenvalues(m).ok_or(LtiError::Eigen { n })
}

/// ρ(M) = max |λᵢ(M)|.
pub fn spectral_radius(m: &DMatrix<f64>) -> Result<f64, LtiError> {
    Ok(poles(m)?.iter().map(|p| p.norm()).fold(0.0, f64::max))
}

/// The pole of largest modulus (the slowest, for a stable discrete system).
pub fn slowest(poles: &[Complex<f64>]) -> Option<Complex<f64>> {
    poles
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
}
