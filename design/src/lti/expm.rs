//! The matrix exponential e^M: nalgebra's `Matrix::exp` (Al-Mohy & Higham, "A new scaling and
//! squaring algorithm for the matrix exponential", SIAM J. Matrix Anal. Appl. 31(3), 2009),
//! behind the module's checks so that bad input is an error rather than a panic.
//!
//! It replaced a Higham-2005 Padé implementation of our own: on the rig's augmented ZOH
//! matrices both agree to round-off at the same speed, and on matrices of large norm that are
//! far from normal (a lightly damped mode sampled slowly) the 2005 scaling over-squares and loses
//! up to seven digits that the 2009 one keeps (BENCHMARKS.md,
//! "matrix exponential").

use super::{LtiError, check};
use nalgebra::DMatrix;

/// e^M of a square real matrix.
pub fn expm(m: &DMatrix<f64>) -> Result<DMatrix<f64>, LtiError> {
    let n = m.nrows();
    check(m, "expm argument", n, n)?;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let e = m.clone().exp();
    if e.iter().any(|v| !v.is_finite()) {
        return Err(LtiError::NonFinite {
            what: "matrix exponential (the argument's norm overflows it)",
        });
    }
    Ok(e)
}
