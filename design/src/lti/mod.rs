//! Linear time-invariant numerics of the design cycle, in the textbook's words.
//!
//! - [`c2d`]: zero-order-hold sampling through the matrix exponential ([`expm`]);
//! - [`dare`]: the discrete algebraic Riccati equation by structure-preserving doubling;
//! - [`dlqr`] / [`dlqe`]: state feedback and the stationary Kalman filter on it;
//! - [`integral`]: the integral-action design model of §19.5;
//! - [`disturbance`]: the input-disturbance model of an offset-free estimator;
//! - [`closed_loop`]: the closed loop of plant, estimator and feedback as the runtime runs it;
//! - [`poles`] / [`spectral_radius`]: eigenvalues of a general real matrix (complex Schur).
//!
//! ```
//! use nalgebra::DMatrix;
//! let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]); // double integrator
//! let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
//! let (a_d, b_d) = design::lti::c2d(&a, &b, 0.1).unwrap();
//! let q = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
//! let lqr = design::lti::dlqr(&a_d, &b_d, &q, &DMatrix::from_element(1, 1, 1.0)).unwrap();
//! assert!(lqr.poles.iter().all(|p| p.norm() < 1.0));
//! ```

pub mod c2d;
pub mod closed_loop;
pub mod dare;
mod dense;
pub mod disturbance;
pub mod eig;
pub mod expm;
pub mod integral;
pub mod lqe;
pub mod lqr;

pub use c2d::c2d;
pub use closed_loop::{ControllerMatrices, closed_loop_matrix};
pub use dare::{Dare, dare, dare_residual};
pub use eig::{poles, spectral_radius};
pub use expm::expm;
pub use integral::{IntegralWeights, LqrIntegral, dlqr_integral};
pub use lqe::{Kalman, dlqe};
pub use lqr::{Lqr, dlqr};

use nalgebra::DMatrix;

/// What can go wrong in the numerics. Plain values: the operation, and the eigenvalue or
/// dimension at fault.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LtiError {
    /// Two operands do not fit together.
    #[error("{what}: expected {expected_rows}x{expected_cols}, got {rows}x{cols}")]
    Dimension {
        what: &'static str,
        expected_rows: usize,
        expected_cols: usize,
        rows: usize,
        cols: usize,
    },
    /// An operand holds NaN or infinity.
    #[error("{what} holds a non-finite entry")]
    NonFinite { what: &'static str },
    /// A weight that must be positive definite is not.
    #[error("{what} is not positive definite")]
    NotPositiveDefinite { what: &'static str },
    /// A linear system that must be solved is singular.
    #[error("{what} is singular")]
    Singular { what: &'static str },
    /// (A, B) has a mode on or outside the unit circle that B cannot reach.
    #[error(
        "not stabilisable: the mode at z = {re:.6}{im:+.6}i (|z| = {abs:.6}) is uncontrollable"
    )]
    NotStabilisable { re: f64, im: f64, abs: f64 },
    /// (A, Q) (or (A, C) for a filter) has a mode on or outside the unit circle that the
    /// weight (the measurements) cannot see.
    #[error("not detectable: the mode at z = {re:.6}{im:+.6}i (|z| = {abs:.6}) is unobservable")]
    NotDetectable { re: f64, im: f64, abs: f64 },
    /// The doubling iteration did not settle.
    #[error(
        "Riccati iteration did not converge in {iterations} steps (relative change {change:.3e})"
    )]
    NoConvergence { iterations: usize, change: f64 },
    /// The solution fails its own equation.
    #[error("Riccati residual {residual:.3e} exceeds {tolerance:.1e}")]
    Residual { residual: f64, tolerance: f64 },
    /// The closed loop designed is not stable (ρ ≥ 1) although no culprit mode was found.
    #[error("closed loop of {what} has spectral radius {rho:.6} >= 1")]
    Unstable { what: &'static str, rho: f64 },
    /// The Schur iteration for eigenvalues did not converge.
    #[error("eigenvalues of a {n}x{n} matrix did not converge")]
    Eigen { n: usize },
}

/// Checks that `m` is `rows`×`cols` and finite.
pub(crate) fn check(
    m: &DMatrix<f64>,
    what: &'static str,
    rows: usize,
    cols: usize,
) -> Result<(), LtiError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(LtiError::Dimension {
            what,
            expected_rows: rows,
            expected_cols: cols,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(LtiError::NonFinite { what });
    }
    Ok(())
}

/// (M + Mᵀ)/2.
pub(crate) fn symmetrize(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}
