//! The discrete algebraic Riccati equation
//!
//! X = AᵀXA − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q,
//!
//! solved for its stabilising solution by the structure-preserving doubling algorithm (SDA;
//! Chu, Fan, Lin & Wang, J. Phys. A 2004; Huang, Li & Lin, "Structure-preserving doubling
//! algorithms for nonlinear matrix equations", SIAM 2018, ch. 3). With G = BR⁻¹Bᵀ the equation
//! reads X = Aᵀ X (I + G X)⁻¹ A + Q, and the doubling iteration
//!
//! ```text
//! W_k     = I + G_k H_k
//! A_{k+1} = A_k W_k⁻¹ A_k
//! G_{k+1} = G_k + A_k W_k⁻¹ G_k A_kᵀ
//! H_{k+1} = H_k + A_kᵀ H_k W_k⁻¹ A_k
//! ```
//!
//! from (A₀, G₀, H₀) = (A, G, Q) converges quadratically, H_k → X, at the rate ρ(A − BK)^{2^k}:
//! a closed-loop pole at 1 − 10⁻⁶ (1 ms sampling, slow mode) costs about 25 doublings. Unlike
//! the Hamiltonian Schur method it never forms the symplectic pencil, so marginally stable A
//! (hub integrators) and lightly damped modes cost nothing extra; Q and R are scaled by ‖Q‖ so
//! weights spanning many decades keep G and H of comparable size. Every solution is checked
//! against the equation itself (relative residual) and its closed loop for stability; on failure,
//! a Popov–Belevitch–Hautus test names the mode that is not stabilisable or not detectable.

use super::eig::poles;
use super::{LtiError, check, dense, symmetrize};
use nalgebra::{Cholesky, Complex, DMatrix, SVD};

/// Largest accepted relative residual ‖AᵀXA − X − AᵀXB(R+BᵀXB)⁻¹BᵀXA + Q‖_F / ‖X‖_F.
pub const RESIDUAL_TOLERANCE: f64 = 1e-9;
const MAX_DOUBLINGS: usize = 80;
const CHANGE_TOLERANCE: f64 = 1e-14;
/// Relative accuracy of a Newton correction (it is ≤ 10⁻⁹ of X, so a few digits are enough).
const STEIN_TOLERANCE: f64 = 1e-8;
/// Below this relative residual no Newton correction is attempted.
const REFINE_TARGET: f64 = 1e-13;

/// The stabilising solution of the DARE with what comes with it.
#[derive(Debug, Clone)]
pub struct Dare {
    /// The Riccati solution X (symmetric, positive semidefinite).
    pub x: DMatrix<f64>,
    /// K = (R + BᵀXB)⁻¹BᵀXA, so that A − BK is stable.
    pub k: DMatrix<f64>,
    /// Eigenvalues of A − BK.
    pub poles: Vec<Complex<f64>>,
    /// Relative residual of X in its equation (Frobenius norms).
    pub residual: f64,
    /// Doubling steps taken.
    pub iterations: usize,
}

/// Solves X = AᵀXA − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q (A n×n, B n×m, Q ⪰ 0 n×n, R ≻ 0 m×m).
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Dare, LtiError> {
    let n = a.nrows();
    let m = b.ncols();
    check(a, "A", n, n)?;
    check(b, "B", n, m)?;
    check(q, "Q", n, n)?;
    check(r, "R", m, m)?;
    let q = symmetrize(q);
    let r = symmetrize(r);
    let q_norm = q.norm();
    if q_norm == 0.0 {
        return Err(LtiError::NotPositiveDefinite {
            what: "Q (it is zero)",
        });
    }
    // Positive semidefinite up to rounding: Q + δI must have a Cholesky factor.
    let shift = DMatrix::<f64>::identity(n, n) * (1e-10 * q_norm);
    if Cholesky::new(&q + shift).is_none() {
        return Err(LtiError::NotPositiveDefinite {
            what: "Q (must be positive semidefinite)",
        });
    }
    // Scale the equation by 1/‖Q‖: X/‖Q‖ solves it with Q/‖Q‖ and R/‖Q‖.
    let scale = q_norm;
    let r_scaled = &r / scale;
    let r_chol =
        Cholesky::new(r_scaled.clone()).ok_or(LtiError::NotPositiveDefinite { what: "R" })?;
    let g0 = b * r_chol.solve(&b.transpose());
    let h0 = &q / scale;
    let (h, iterations) = match doubling(a, g0, h0) {
        Ok(v) => v,
        Err(e) => return Err(diagnose(a, b, &q).unwrap_or(e)),
    };
    let mut x = symmetrize(&(h * scale));
    let mut k = gain(a, b, &r, &x)?;
    // The relative residual of the X returned (the same number as `dare_residual`).
    let residual = refine(a, b, &q, &r, &mut x, &mut k);
    let closed = a - b * &k;
    let poles = poles(&closed)?;
    let rho = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
    if rho.is_nan() || rho >= 1.0 {
        return Err(diagnose(a, b, &q).unwrap_or(LtiError::Unstable {
            what: "A − BK",
            rho,
        }));
    }
    if residual.is_nan() || residual > RESIDUAL_TOLERANCE {
        return Err(LtiError::Residual {
            residual,
            tolerance: RESIDUAL_TOLERANCE,
        });
    }
    Ok(Dare {
        x,
        k,
        poles,
        residual,
        iterations,
    })
}

/// The SDA iteration; returns H_∞ and the number of doublings.
///
/// One step: W = I + GH; [Y_A Y_G] = W⁻¹[A G] in one elimination; H ← H + Aᵀ(H·Y_A);
/// G ← G + (A·Y_G)Aᵀ; A ← A·Y_A. The products go through nalgebra's `gemm` (matrixmultiply)
/// into buffers allocated once, Aᵀ kept as a copy so that no product is a slow `tr_mul`.
fn doubling(
    a: &DMatrix<f64>,
    mut g: DMatrix<f64>,
    mut h: DMatrix<f64>,
) -> Result<(DMatrix<f64>, usize), LtiError> {
    let n = a.nrows();
    let mut ak = a.clone();
    let mut at = a.transpose();
    let mut a_next = DMatrix::<f64>::zeros(n, n);
    let mut w = DMatrix::<f64>::zeros(n, n);
    let mut y = DMatrix::<f64>::zeros(n, 2 * n);
    let mut t = DMatrix::<f64>::zeros(n, n);
    let mut inc = DMatrix::<f64>::zeros(n, n);
    let mut buf = Vec::new();
    let mut change = f64::INFINITY;
    for it in 1..=MAX_DOUBLINGS {
        w.gemm(1.0, &g, &h, 0.0);
        for i in 0..n {
            w[(i, i)] += 1.0;
        }
        y.columns_mut(0, n).copy_from(&ak);
        y.columns_mut(n, n).copy_from(&g);
        dense::solve_in_place(&w, &mut y, &mut buf).ok_or(LtiError::Singular {
            what: "I + G_k H_k",
        })?;
        let (y_a, y_g) = (y.columns(0, n), y.columns(n, n));
        t.gemm(1.0, &h, &y_a, 0.0);
        inc.gemm(1.0, &at, &t, 0.0);
        let (dh, h_norm, h_finite) = dense::add_symmetric(&mut h, &inc);
        t.gemm(1.0, &ak, &y_g, 0.0);
        inc.gemm(1.0, &t, &at, 0.0);
        let (_, _, g_finite) = dense::add_symmetric(&mut g, &inc);
        a_next.gemm(1.0, &ak, &y_a, 0.0);
        let (a_norm, a_next_norm) = (ak.norm(), a_next.norm());
        std::mem::swap(&mut ak, &mut a_next);
        ak.transpose_to(&mut at);
        if !(h_finite && g_finite) {
            return Err(LtiError::NoConvergence {
                iterations: it,
                change,
            });
        }
        change = dh / h_norm.max(f64::MIN_POSITIVE);
        if settled(change, a_norm, a_next_norm, CHANGE_TOLERANCE) {
            return Ok((h, it));
        }
    }
    Err(LtiError::NoConvergence {
        iterations: MAX_DOUBLINGS,
        change,
    })
}

/// K = (R + BᵀXB)⁻¹BᵀXA.
fn gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Result<DMatrix<f64>, LtiError> {
    let xb = x * b;
    let s = symmetrize(&(r + b.tr_mul(&xb)));
    let chol = Cholesky::new(s).ok_or(LtiError::Singular { what: "R + BᵀXB" })?;
    Ok(chol.solve(&(xb.tr_mul(a))))
}

/// Newton steps on the residual (defect correction): with A_K = A − BK, the correction Δ solves
/// the Stein equation A_Kᵀ Δ A_K − Δ + 𝓡(X) = 0 (the Fréchet derivative of the Riccati operator
/// 𝓡 at X), by Smith's doubling Δ = Σ (A_Kᵀ)^i 𝓡(X) A_K^i. The doubling recursion for X loses
/// accuracy when A is unstable (A_k grows before it decays); one or two corrections recover it.
/// Returns the relative residual of the final X (NaN if R + BᵀXB is singular).
fn refine(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &mut DMatrix<f64>,
    k: &mut DMatrix<f64>,
) -> f64 {
    let Some(mut res) = residual_matrix(a, b, q, r, x) else {
        return f64::NAN;
    };
    let mut rel = res.norm() / x.norm().max(f64::MIN_POSITIVE);
    for _ in 0..3 {
        if rel <= REFINE_TARGET {
            break;
        }
        let a_k = a - b * &*k;
        let Some(delta) = stein(&a_k, &res) else {
            break;
        };
        let x_new = symmetrize(&(&*x + delta));
        let Ok(k_new) = gain(a, b, r, &x_new) else {
            break;
        };
        let Some(res_new) = residual_matrix(a, b, q, r, &x_new) else {
            break;
        };
        let rel_new = res_new.norm() / x_new.norm().max(f64::MIN_POSITIVE);
        if rel_new.is_nan() || rel_new >= rel {
            break;
        }
        (*x, *k, res, rel) = (x_new, k_new, res_new, rel_new);
    }
    rel
}

/// Smith's squared iteration for Δ = Σ_{i≥0} (Mᵀ)^i W M^i (ρ(M) < 1); None if it does not settle.
///
/// Δ is a correction of X of relative size ≈ the residual (≤ 10⁻⁹), so it is needed to a few
/// digits only: the iteration stops at [`STEIN_TOLERANCE`].
fn stein(m: &DMatrix<f64>, w: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = m.nrows();
    let mut s = w.clone();
    let mut mk = m.clone();
    let mut mt = m.transpose();
    let (mut t, mut inc, mut next) = (
        DMatrix::<f64>::zeros(n, n),
        DMatrix::<f64>::zeros(n, n),
        DMatrix::<f64>::zeros(n, n),
    );
    for _ in 0..MAX_DOUBLINGS {
        t.gemm(1.0, &s, &mk, 0.0);
        inc.gemm(1.0, &mt, &t, 0.0);
        let (d, s_norm, finite) = dense::add_symmetric(&mut s, &inc);
        if !finite {
            return None;
        }
        next.gemm(1.0, &mk, &mk, 0.0);
        let change = d / s_norm.max(f64::MIN_POSITIVE);
        let (m_norm, m_next_norm) = (mk.norm(), next.norm());
        std::mem::swap(&mut mk, &mut next);
        if settled(change, m_norm, m_next_norm, STEIN_TOLERANCE) {
            return Some(s);
        }
        mk.transpose_to(&mut mt);
    }
    None
}

/// Whether a doubling has settled to `tolerance`, from its last relative change and the norms
/// of the iteration matrix's power before and after the step (A_k → A_{k+1} for the SDA, M^(2^k)
/// → M^(2^(k+1)) for Smith's). Each increment is Mᵀ S M with S converging, so once past the
/// linear phase (change ≤ √tolerance) the next change is ≈ change·(‖M_next‖/‖M‖)²: when that is
/// below `tolerance` the step that would only confirm convergence is skipped. The residual check
/// (and Newton's correction) after the doubling stands behind the estimate.
fn settled(change: f64, m_norm: f64, m_next_norm: f64, tolerance: f64) -> bool {
    let ratio = m_next_norm / m_norm.max(f64::MIN_POSITIVE);
    change <= tolerance || (change <= tolerance.sqrt() && change * ratio * ratio <= tolerance)
}

/// 𝓡(X) = AᵀXA − X − AᵀXB(R+BᵀXB)⁻¹BᵀXA + Q (None if R + BᵀXB is singular).
fn residual_matrix(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let xb = x * b;
    let s = r + b.tr_mul(&xb);
    let s_inv_bxa = s.lu().solve(&xb.tr_mul(a))?;
    let atxb = a.tr_mul(&xb);
    // Aᵀ as a copy: `tr_mul` does not go through matrixmultiply.
    Some(symmetrize(
        &(a.transpose() * (x * a) - x - atxb * s_inv_bxa + q),
    ))
}

/// ‖AᵀXA − X − AᵀXB(R+BᵀXB)⁻¹BᵀXA + Q‖_F / ‖X‖_F (NaN if R + BᵀXB is singular).
pub fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> f64 {
    residual_matrix(a, b, q, r, x)
        .map_or(f64::NAN, |res| res.norm() / x.norm().max(f64::MIN_POSITIVE))
}

/// Popov–Belevitch–Hautus: the first mode with |λ| ≥ 1 for which [A − λI, B] or [A − λI; Q]
/// loses rank.
fn diagnose(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<LtiError> {
    let n = a.nrows();
    let eigs = poles(a).ok()?;
    // Rank is blind to the scale of B and Q: bring both to the size of A − λI.
    let scale = a.norm() + 1.0;
    let b = b * (scale / b.norm().max(f64::MIN_POSITIVE));
    let q = q * (scale / q.norm().max(f64::MIN_POSITIVE));
    // Eigenvalues of Jordan blocks (repeated hub integrators) are accurate to √ε only.
    let tol = 1e-6 * scale;
    let ac = a.map(|v| Complex::new(v, 0.0));
    for lam in eigs.iter().filter(|l| l.norm() >= 1.0 - 1e-6) {
        let shifted = &ac - DMatrix::<Complex<f64>>::identity(n, n) * *lam;
        let mut ctrb = DMatrix::<Complex<f64>>::zeros(n, n + b.ncols());
        ctrb.view_mut((0, 0), (n, n)).copy_from(&shifted);
        ctrb.view_mut((0, n), (n, b.ncols()))
            .copy_from(&b.map(|v| Complex::new(v, 0.0)));
        let (re, im, abs) = (lam.re, lam.im, lam.norm());
        if min_singular(ctrb)? < tol {
            return Some(LtiError::NotStabilisable { re, im, abs });
        }
        let mut obsv = DMatrix::<Complex<f64>>::zeros(2 * n, n);
        obsv.view_mut((0, 0), (n, n)).copy_from(&shifted);
        obsv.view_mut((n, 0), (n, n))
            .copy_from(&q.map(|v| Complex::new(v, 0.0)));
        if min_singular(obsv)? < tol {
            return Some(LtiError::NotDetectable { re, im, abs });
        }
    }
    None
}

fn min_singular(m: DMatrix<Complex<f64>>) -> Option<f64> {
    let k = m.nrows().min(m.ncols());
    let svd = SVD::try_new(m, false, false, f64::EPSILON, 1000 * k.max(10))?;
    svd.singular_values.iter().copied().reduce(f64::min)
}
