//! Zero-order-hold sampling.
//!
//! With u held constant over each period T,
//! exp([A B; 0 0]·T) = [A_d B_d; 0 I], i.e. A_d = e^{AT}, B_d = ∫₀ᵀ e^{Aτ} dτ B.
//! The augmented exponential needs no inverse of A, so the hub integrators (A singular) and stiff
//! modes are handled alike.

use super::{LtiError, check, expm};
use nalgebra::DMatrix;

/// (A_d, B_d) of the zero-order-hold discretisation of ẋ = A x + B u with period `ts` (s).
pub fn c2d(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    ts: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), LtiError> {
    let n = a.nrows();
    let m = b.ncols();
    check(a, "A", n, n)?;
    check(b, "B", n, m)?;
    if !(ts.is_finite() && ts > 0.0) {
        return Err(LtiError::NonFinite {
            what: "sampling period (must be finite and > 0)",
        });
    }
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * ts));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * ts));
    let e = expm(&aug)?;
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}
