//! Invariant-subspace splitting through the matrix sign function, and Lyapunov equations by
//! the squared Smith iteration: the numerics under model reduction. Both use only inverses and
//! products of n×n matrices (nalgebra has no ordered Schur form or Sylvester solver).

use super::AnalysisError;
use nalgebra::DMatrix;

/// sign(M) by Newton's iteration X ← (cX + (cX)⁻¹)/2 with determinant scaling c = |det X|^(−1/n)
/// (Higham, Functions of Matrices, §5.5). M must have no eigenvalue on the imaginary axis.
pub fn sign(m: &DMatrix<f64>) -> Result<DMatrix<f64>, AnalysisError> {
    let n = m.nrows();
    let mut x = m.clone();
    for it in 0..100 {
        let lu = x.clone().lu();
        let inv = lu.try_inverse().ok_or_else(|| {
            AnalysisError::Numeric("sign function: an eigenvalue on the splitting line".into())
        })?;
        let logdet: f64 = x
            .clone()
            .lu()
            .u()
            .diagonal()
            .iter()
            .map(|v| v.abs().ln())
            .sum();
        // Scaling only while far from convergence; near it plain Newton converges quadratically.
        let c = if it < 10 {
            (-logdet / n as f64).exp()
        } else {
            1.0
        };
        let next = (&x * c + inv / c) * 0.5;
        let change = (&next - &x).norm() / next.norm();
        x = next;
        if !change.is_finite() {
            break;
        }
        if change < 1e-13 {
            return Ok(x);
        }
    }
    Err(AnalysisError::Numeric(
        "sign function: Newton's iteration did not converge".into(),
    ))
}

/// Orthonormal bases of the two complementary invariant subspaces that sign(M) separates
/// (M a function of A: same invariant subspaces), as T = [V₊ V₋] with its inverse, and dim V₊.
pub fn split(m: &DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>, usize), AnalysisError> {
    let n = m.nrows();
    let s = sign(m)?;
    let id = DMatrix::<f64>::identity(n, n);
    let plus = (&id + &s) * 0.5;
    // rank(P₊) = trace(P₊) for a projector.
    let k = plus.trace().round().clamp(0.0, n as f64) as usize;
    let basis = |p: DMatrix<f64>, k: usize| -> DMatrix<f64> {
        let svd = p.svd(true, false);
        svd.u
            .map_or_else(|| DMatrix::zeros(n, 0), |u| u.columns(0, k).into_owned())
    };
    let vp = basis(plus, k);
    let vm = basis((&id - &s) * 0.5, n - k);
    let mut t = DMatrix::zeros(n, n);
    t.columns_mut(0, k).copy_from(&vp);
    t.columns_mut(k, n - k).copy_from(&vm);
    let ti = t.clone().try_inverse().ok_or_else(|| {
        AnalysisError::Numeric(
            "spectral split: the invariant subspaces are not complementary".into(),
        )
    })?;
    Ok((t, ti, k))
}

/// X solving A X + X Aᵀ + Q = 0 for a stable A: the Cayley transform with shift p,
/// X = F X Fᵀ + 2p G Q Gᵀ with G = (A − pI)⁻¹, F = G(A + pI), summed by squaring F.
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, AnalysisError> {
    let n = a.nrows();
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let ev = crate::analysis::poles(a)?;
    if ev.iter().any(|l| l.re >= 0.0) {
        return Err(AnalysisError::Numeric(
            "Lyapunov equation: A is not stable".into(),
        ));
    }
    // The shift that best contracts the spread of |λ|: their geometric mean.
    let p = (ev.iter().map(|l| l.norm().ln()).sum::<f64>() / n as f64).exp();
    let id = DMatrix::<f64>::identity(n, n);
    let g = (a - &id * p)
        .try_inverse()
        .ok_or_else(|| AnalysisError::Numeric("Lyapunov equation: singular shift".into()))?;
    let mut f = &g * (a + &id * p);
    let mut x = &g * q * g.transpose() * (2.0 * p);
    for _ in 0..80 {
        let inc = &f * &x * f.transpose();
        let (d, s) = (inc.norm(), x.norm());
        if !(d.is_finite() && s.is_finite()) {
            break;
        }
        x += inc;
        if d <= 1e-17 * s || s == 0.0 {
            return Ok((&x + x.transpose()) * 0.5);
        }
        f = &f * &f;
    }
    Err(AnalysisError::Numeric(
        "Lyapunov equation: the Smith iteration did not converge (a pole too close to the axis, or A far from normal)"
            .into(),
    ))
}
