//! The model feedforward of a planned reference: the state and input with which the design model
//! follows a smooth reference exactly, and its check against the artifact's own model.
//!
//! For a reference r(t) whose K+1-th derivative vanishes (a polynomial of degree ≤ K, as every
//! piece of a planned move is), the design model x⁺ = A_d x + B_d u, r = C_p x has the exact
//! trajectory
//!
//! ```text
//! x_ref(t) = Σ_{k=0..K} M_k r⁽ᵏ⁾(t),    u_ref(t) = Σ_{k=0..K} L_k r⁽ᵏ⁾(t)
//! ```
//!
//! (in deviations from the operating point). Expanding x_ref(t + ts) in its Taylor series and
//! matching the coefficients of each r⁽ᵏ⁾ gives, with the same block matrix as the static map,
//!
//! ```text
//! [A_d − I  B_d] [M_k]   [Σ_{i=1..k} M_{k−i} tsⁱ/i!]
//! [C_p      0  ] [L_k] = [δ_{k0} I               ]
//! ```
//!
//! M_0, L_0 are the static map n_x, n_u; the higher terms are the series of the inverse model
//! around s = 0 (velocity, acceleration, … of the plan through the flexible arm). The series is
//! exact for polynomial plans; for a non-minimum-phase tip it converges for plans slower than
//! the smallest zero, which a rest-to-rest move of a few tenths of a second is.
//!
//! The disturbance states of an artifact ([`crate::Artifact::disturbance_states`]) are not part
//! of the plan: their rows of M_k are zero.

use nalgebra::{DMatrix, SVD};

use crate::artifact::{Artifact, Mat};
use crate::error::CtlError;

/// How far the stored terms may differ from the recomputed ones, relative to the largest entry.
pub const FEEDFORWARD_TOLERANCE: f64 = 1e-6;

/// One term (M_k, L_k) of the series: n×c and m×c.
pub type Term = (DMatrix<f64>, DMatrix<f64>);

/// The static map and the derivative terms of a plant, `order` + 1 terms (M_k, L_k), k = 0..=order.
pub fn series(
    a_d: &DMatrix<f64>,
    b_d: &DMatrix<f64>,
    c_p: &DMatrix<f64>,
    ts: f64,
    order: usize,
) -> Result<Vec<Term>, &'static str> {
    let (n, m, c) = (a_d.nrows(), b_d.ncols(), c_p.nrows());
    let mut big = DMatrix::zeros(n + c, n + m);
    big.view_mut((0, 0), (n, n))
        .copy_from(&(a_d - DMatrix::identity(n, n)));
    big.view_mut((0, n), (n, m)).copy_from(b_d);
    big.view_mut((n, 0), (c, n)).copy_from(c_p);
    let svd = SVD::try_new(big, true, true, f64::EPSILON, 0)
        .ok_or("feed-forward block matrix (SVD did not converge)")?;
    let tol = 1e-12 * svd.singular_values.max();
    let pinv = svd
        .pseudo_inverse(tol)
        .map_err(|_| "feed-forward block matrix")?;
    let mut terms: Vec<Term> = Vec::with_capacity(order + 1);
    for k in 0..=order {
        let mut rhs = DMatrix::zeros(n + c, c);
        if k == 0 {
            rhs.view_mut((n, 0), (c, c)).fill_with_identity();
        } else {
            let (mut top, mut fact) = (DMatrix::zeros(n, c), 1.0);
            for i in 1..=k {
                fact *= i as f64;
                top += &terms[k - i].0 * (ts.powi(i as i32) / fact);
            }
            rhs.view_mut((0, 0), (n, c)).copy_from(&top);
        }
        let sol = &pinv * rhs;
        terms.push((sol.rows(0, n).into_owned(), sol.rows(n, m).into_owned()));
    }
    Ok(terms)
}

/// The derivative terms k = 1..=order side by side, `[M_1 … M_K]` (n×K·c, rows of `pad` zeros
/// appended) and `[L_1 … L_K]` (m×K·c), as the artifact stores them.
pub fn stacked(terms: &[Term], pad: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, c) = terms[0].0.shape();
    let m = terms[0].1.nrows();
    let k = terms.len() - 1;
    let mut x = DMatrix::zeros(n + pad, k * c);
    let mut u = DMatrix::zeros(m, k * c);
    for (i, (mk, lk)) in terms.iter().enumerate().skip(1) {
        x.view_mut((0, (i - 1) * c), (n, c)).copy_from(mk);
        u.view_mut((0, (i - 1) * c), (m, c)).copy_from(lk);
    }
    (x, u)
}

fn dm(m: &Mat) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

/// Recomputes every point's derivative terms from its own plant (a_d, b_d, c_p without the
/// disturbance states) and refuses the artifact where a stored term differs: a feedforward that
/// is not the model's inverse would drive the arm along another trajectory than planned.
pub fn check(a: &Artifact) -> Result<(), CtlError> {
    let n = a.states.len();
    let c = a.controlled.len() / 2;
    let np = n - a.disturbance_states.min(n);
    for pt in &a.points {
        let k = pt.ff_x.cols.checked_div(c).unwrap_or(0);
        if k == 0 {
            continue;
        }
        let a_d = dm(&pt.a_d).view((0, 0), (np, np)).into_owned();
        let b_d = dm(&pt.b_d).rows(0, np).into_owned();
        let c_p = dm(&pt.c_c).view((0, 0), (c, np)).into_owned();
        let terms = series(&a_d, &b_d, &c_p, a.ts, k).map_err(|what| {
            CtlError::Invalid(format!(
                "feedforward at point {:?}: {what} is singular",
                pt.at
            ))
        })?;
        let (x, u) = stacked(&terms, n - np);
        for (name, stored, want) in [("ff_x", &pt.ff_x, x), ("ff_u", &pt.ff_u, u)] {
            let scale = want.amax().max(f64::MIN_POSITIVE);
            let worst = stored
                .data
                .iter()
                .zip(want.transpose().iter())
                .map(|(s, w)| (s - w).abs())
                .fold(0.0, f64::max);
            // NaN compares false: a non-finite entry is refused too.
            if worst.is_nan() || worst > FEEDFORWARD_TOLERANCE * scale {
                return Err(CtlError::Invalid(format!(
                    "{name} at point {:?} is not the feedforward of the point's own model \
                     (differs by {worst:.3e}, largest entry {scale:.3e})",
                    pt.at
                )));
            }
        }
    }
    Ok(())
}
