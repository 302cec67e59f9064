//! Reduced-order models: modal and balanced truncation of the stable part, the marginally stable
//! or unstable part (the hub integrator of a horizontal rig) kept exactly.
//!
//! A = T·blkdiag(A_u, A_s)·T⁻¹ splits the poles with Re λ > −1e-9·ρ(A) off by the sign function; the
//! stable part (A_s, B_s, C_s) is then reduced to order N − n_u:
//! - modal: keep the slowest poles (|λ| smallest; complex pairs whole), exactly;
//! - balanced (square-root method): the Gramians P, Q of the stable part, the Hankel singular
//!   values σ_i = √λ_i(PQ), and the truncation to the largest, whose H∞ error is at most
//!   2·Σ_{discarded} σ_i (Enns, Glover).
//!
//! The result is a projection: x_r = W x, x ≈ V x_r, W V = I, so that the same (V, W) can map
//! other models with the same states (other grid points of a schedule).

use super::spectral::{lyap, split};
use super::{AnalysisError, Ss, response};
use nalgebra::{Complex, DMatrix};

/// How to reduce.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    Modal,
    Balanced,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::Modal => "modal",
            Method::Balanced => "balanced",
        })
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Method, String> {
        match s {
            "modal" => Ok(Method::Modal),
            "balanced" => Ok(Method::Balanced),
            _ => Err(format!("method `{s}`: expected modal or balanced")),
        }
    }
}

/// A reduced model and how it was made.
#[derive(Debug, Clone)]
pub struct Reduced {
    pub method: Method,
    pub ss: Ss,
    /// n×r and r×n: x ≈ V x_r, x_r = W x.
    pub v: DMatrix<f64>,
    pub w: DMatrix<f64>,
    /// States of the marginally stable / unstable part, kept exactly.
    pub n_unstable: usize,
    /// The full model's stable part and its reduction (for the error).
    pub stable: Ss,
    pub stable_reduced: Ss,
    /// Hankel singular values of the stable part, descending (balanced; for modal, too, as a
    /// measure of what each order could achieve).
    pub hsv: Vec<f64>,
    /// 2·Σ discarded σ_i (balanced truncation's H∞ bound; `None` for modal truncation).
    pub bound: Option<f64>,
}

/// The split of `ss` into its marginally stable / unstable part and its stable part:
/// T, T⁻¹ and n_u (the first n_u columns of T span the unstable part).
fn unstable_split(ss: &Ss) -> Result<(DMatrix<f64>, DMatrix<f64>, usize), AnalysisError> {
    let n = ss.states();
    let ev = crate::analysis::poles(&ss.a)?;
    let tol = 1e-9 * ev.iter().map(|l| l.norm()).fold(1.0, f64::max);
    let n_u = ev.iter().filter(|l| l.re > -tol).count();
    // Split halfway between the axis and the least damped stable pole: both parts then sit
    // as far from the splitting line as the spectrum allows.
    let alpha = 0.5
        * ev.iter()
            .filter(|l| l.re <= -tol)
            .map(|l| -l.re)
            .fold(f64::INFINITY, f64::min);
    if n_u == 0 || n_u == n {
        let id = DMatrix::identity(n, n);
        return Ok((id.clone(), id, n_u));
    }
    let (t, ti, k) = split(&(&ss.a + DMatrix::identity(n, n) * alpha))?;
    if k != n_u {
        return Err(AnalysisError::Numeric(format!(
            "stable/unstable split: {k} states found, {n_u} eigenvalues with Re λ > −{tol:.1e}"
        )));
    }
    Ok((t, ti, n_u))
}

fn project(ss: &Ss, v: &DMatrix<f64>, w: &DMatrix<f64>) -> Ss {
    Ss {
        a: w * &ss.a * v,
        b: w * &ss.b,
        c: &ss.c * v,
        d: ss.d.clone(),
    }
}

/// Reduces `ss` to `order` states by `method`.
pub fn reduce(full: &Ss, order: usize, method: Method) -> Result<Reduced, AnalysisError> {
    // Work on the Osborne-balanced states x = D x_b (the Smith iteration's powers of a badly
    // scaled A overflow); V and W map back to the caller's states at the end.
    let dscale = super::zeros::osborne(&full.a);
    let n = full.states();
    let dm = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(dscale.clone()));
    let dinv = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        n,
        dscale.iter().map(|v| 1.0 / v),
    ));
    let ss = &project(full, &dm, &dinv);
    let (t, ti, n_u) = unstable_split(ss)?;
    if order < n_u.max(1) || order > n {
        return Err(AnalysisError::Value {
            what: "--order",
            value: order.to_string(),
            expected: format!(
                "{} to {n} states (the model has {n}; {n_u} marginally stable or unstable ones are kept exactly)",
                n_u.max(1)
            ),
        });
    }
    let ns = n - n_u;
    let (tu, ts) = (
        t.columns(0, n_u).into_owned(),
        t.columns(n_u, ns).into_owned(),
    );
    let (wu, ws) = (ti.rows(0, n_u).into_owned(), ti.rows(n_u, ns).into_owned());
    let stable = project(ss, &ts, &ws);
    let r = order - n_u;
    let hsv = hankel(&stable)?.0;
    let (vs, wsr, bound) = match method {
        Method::Balanced => {
            let (s, v, w) = balanced_basis(&stable, r)?;
            // 0.0 + …: an empty sum of floats is −0.0.
            (v, w, Some(0.0 + 2.0 * s[r..].iter().sum::<f64>()))
        }
        Method::Modal => {
            let (v, w) = modal_basis(&stable, r, n_u)?;
            (v, w, None)
        }
    };
    let stable_reduced = project(&stable, &vs, &wsr);
    let mut v = DMatrix::zeros(n, order);
    v.columns_mut(0, n_u).copy_from(&tu);
    v.columns_mut(n_u, r).copy_from(&(&ts * &vs));
    let mut w = DMatrix::zeros(order, n);
    w.rows_mut(0, n_u).copy_from(&wu);
    w.rows_mut(n_u, r).copy_from(&(&wsr * &ws));
    let (v, w) = (&dm * v, w * &dinv);
    let mut red = project(full, &v, &w);
    // The split is exact: clear the rounding in the off-diagonal blocks.
    for i in 0..order {
        for j in 0..order {
            if (i < n_u) != (j < n_u) {
                red.a[(i, j)] = 0.0;
            }
        }
    }
    Ok(Reduced {
        method,
        ss: red,
        v,
        w,
        n_unstable: n_u,
        stable,
        stable_reduced,
        hsv,
        bound,
    })
}

/// (σ, R, L) of a stable system: P = R Rᵀ, Q = L Lᵀ, σ the singular values of Lᵀ R.
/// Singular values with two factors (or bases).
type Factors = (Vec<f64>, DMatrix<f64>, DMatrix<f64>);

fn hankel(ss: &Ss) -> Result<Factors, AnalysisError> {
    let p = lyap(&ss.a, &(&ss.b * ss.b.transpose()))?;
    let q = lyap(&ss.a.transpose(), &(ss.c.transpose() * &ss.c))?;
    let factor = |m: DMatrix<f64>| {
        let e = m.symmetric_eigen();
        let mut f = e.eigenvectors;
        for (j, l) in e.eigenvalues.iter().enumerate() {
            f.column_mut(j).scale_mut(l.max(0.0).sqrt());
        }
        f
    };
    let (r, l) = (factor(p), factor(q));
    let s = (l.transpose() * &r).singular_values();
    let mut s: Vec<f64> = s.iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    Ok((s, r, l))
}

/// The square-root balanced truncation to `r` states: (σ, V, W) with W V = I.
fn balanced_basis(ss: &Ss, r: usize) -> Result<Factors, AnalysisError> {
    let (_, rr, l) = hankel(ss)?;
    let svd = (l.transpose() * &rr).svd(true, true);
    let (u, vt) = match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) => (u, vt),
        _ => return Err(AnalysisError::Numeric("balanced truncation: SVD".into())),
    };
    let s: Vec<f64> = svd.singular_values.iter().copied().collect();
    if r > 0 && s[r - 1].partial_cmp(&(1e-13 * s[0])) != Some(std::cmp::Ordering::Greater) {
        return Err(AnalysisError::Value {
            what: "--order",
            value: format!("{r} stable states"),
            expected: format!(
                "a stable part of at most the {} states that are controllable and observable (σ > 1e-13·σ₁)",
                s.iter().filter(|v| **v > 1e-13 * s[0]).count()
            ),
        });
    }
    let n = ss.states();
    let mut v = DMatrix::zeros(n, r);
    let mut w = DMatrix::zeros(r, n);
    for (k, sk) in s.iter().enumerate().take(r) {
        let f = 1.0 / sk.sqrt();
        v.column_mut(k)
            .copy_from(&(&rr * vt.row(k).transpose() * f));
        w.row_mut(k)
            .copy_from(&(u.column(k).transpose() * l.transpose() * f));
    }
    Ok((s, v, w))
}

/// The modal truncation to the `r` slowest poles: V, W from the split at |λ| = R between the
/// r-th and (r+1)-th pole magnitude.
fn modal_basis(
    ss: &Ss,
    r: usize,
    n_u: usize,
) -> Result<(DMatrix<f64>, DMatrix<f64>), AnalysisError> {
    let n = ss.states();
    if r == n {
        return Ok((DMatrix::identity(n, n), DMatrix::identity(n, n)));
    }
    if r == 0 {
        return Ok((DMatrix::zeros(n, 0), DMatrix::zeros(0, n)));
    }
    let mut mags: Vec<f64> = crate::analysis::poles(&ss.a)?
        .iter()
        .map(|l| l.norm())
        .collect();
    mags.sort_by(f64::total_cmp);
    let (lo, hi) = (mags[r - 1], mags[r]);
    if hi <= lo * (1.0 + 1e-9) {
        return Err(AnalysisError::Value {
            what: "--order",
            value: (r + n_u).to_string(),
            expected: format!(
                "an order that keeps pole pairs whole: the {}th and {}th stable poles have the same |λ| = {lo:.4}",
                r,
                r + 1
            ),
        });
    }
    let radius = (lo * hi).sqrt();
    let id = DMatrix::<f64>::identity(n, n);
    // Re((R + λ)/(R − λ)) > 0 ⇔ |λ| < R: the sign of this Möbius map of A splits at the circle.
    let m = (&id * radius - &ss.a)
        .try_inverse()
        .ok_or_else(|| AnalysisError::Numeric("modal split: a pole on the circle".into()))?
        * (&id * radius + &ss.a);
    let (t, ti, k) = split(&m)?;
    if k != r {
        return Err(AnalysisError::Numeric(format!(
            "modal split: {k} poles inside |λ| < {radius:.4}, expected {r}"
        )));
    }
    Ok((t.columns(0, r).into_owned(), ti.rows(0, r).into_owned()))
}

/// max over `omega` (and ω = 0) of σ_max(G₁(jω) − G₂(jω)).
pub fn hinf_error(g1: &Ss, g2: &Ss, omega: &[f64]) -> f64 {
    std::iter::once(0.0)
        .chain(omega.iter().copied())
        .filter_map(|w| {
            let s = Complex::new(0.0, w);
            let d = response::eval(g1, s)? - response::eval(g2, s)?;
            Some(d.singular_values().iter().copied().fold(0.0, f64::max))
        })
        .fold(0.0, f64::max)
}

/// The frequency grid of [`hinf_error`] for a stable part: 2000 log-spaced points over
/// [0.01, 100]·the range of its pole magnitudes, its resonances added.
pub fn error_grid(stable: &Ss) -> Vec<f64> {
    let mags: Vec<f64> = crate::analysis::poles(&stable.a)
        .unwrap_or_default()
        .iter()
        .map(|l| l.norm())
        .collect();
    let lo = mags.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = mags.iter().copied().fold(0.0, f64::max);
    if !(lo.is_finite() && hi > 0.0) {
        return vec![1.0];
    }
    response::grid(stable, Some(0.01 * lo), Some(100.0 * hi), 2000)
}
