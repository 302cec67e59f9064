//! Levenberg–Marquardt on weighted residuals r(θ), with the Jacobian by forward differences
//! (columns in parallel), and the covariance of the estimate from it.
//!
//! Minimises ½‖r(θ)‖²: each step solves (JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀr (Marquardt's scaling,
//! so that parameters of any unit step alike), accepts it if the cost falls and lowers λ, else
//! raises λ and tries again. With residuals weighted by the noise σ of their channel, the
//! Fisher information is JᵀJ and the covariance of θ̂ is s²(JᵀJ)⁻¹, s² = ‖r‖²/(N − p) (≈ 1
//! when the model fits down to the noise).

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// The share of a null direction (in the scaled coordinates) above which a parameter counts as
/// undetermined.
pub const NULL_SHARE: f64 = 1e-2;

/// Result of a fit.
#[derive(Debug, Clone)]
pub struct LmFit {
    pub theta: Vec<f64>,
    /// ‖r‖² at θ̂.
    pub cost: f64,
    /// ‖r‖² at the start.
    pub cost0: f64,
    /// The Jacobian at θ̂ (residuals × parameters).
    pub jacobian: DMatrix<f64>,
    pub iterations: usize,
    pub residuals: usize,
}

impl LmFit {
    /// s²: the residual variance per degree of freedom.
    pub fn s2(&self) -> f64 {
        self.cost / (self.residuals.saturating_sub(self.theta.len())).max(1) as f64
    }

    /// The Fisher information JᵀJ (per unit s²).
    pub fn information(&self) -> DMatrix<f64> {
        self.jacobian.transpose() * &self.jacobian
    }

    /// The covariance s²(JᵀJ)⁻¹ by the eigenvectors of the information scaled to a unit
    /// diagonal: a direction the data do not see (an eigenvalue below 1e-12 of the largest, a
    /// parameter the residuals do not depend on, two that enter only as a sum) gives every
    /// parameter with a share in it an infinite variance, not the pseudo-inverse's zero.
    pub fn covariance(&self) -> DMatrix<f64> {
        let info = self.information();
        let p = info.nrows();
        let d: Vec<f64> = (0..p).map(|i| info[(i, i)].max(0.0).sqrt()).collect();
        let dmax = d.iter().copied().fold(0.0, f64::max).max(1e-300);
        let d: Vec<f64> = d.iter().map(|&v| v.max(1e-150 * dmax)).collect();
        let scaled = DMatrix::from_fn(p, p, |i, j| info[(i, j)] / (d[i] * d[j]));
        let eig = scaled.symmetric_eigen();
        let top = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
        let mut inv = DMatrix::<f64>::zeros(p, p);
        for (k, &lam) in eig.eigenvalues.iter().enumerate() {
            let v = eig.eigenvectors.column(k);
            if lam > 1e-12 * top {
                inv += (v * v.transpose()) / lam;
            } else {
                // A share below 1 % is the forward differences' noise, not the direction.
                for i in 0..p {
                    if v[i].abs() > NULL_SHARE {
                        inv[(i, i)] = f64::INFINITY;
                    }
                }
            }
        }
        DMatrix::from_fn(p, p, |i, j| {
            let c = inv[(i, j)];
            if c.is_infinite() {
                c
            } else {
                self.s2() * c / (d[i] * d[j])
            }
        })
    }
}

/// Forward-difference Jacobian of `f` at `theta` (whose value is `r0`), step `h[i]` per
/// parameter, columns evaluated in parallel.
fn jacobian<F, E>(f: &F, theta: &[f64], r0: &[f64], h: &[f64]) -> Result<DMatrix<f64>, E>
where
    F: Fn(&[f64]) -> Result<Vec<f64>, E> + Sync,
    E: Send,
{
    let cols: Vec<Vec<f64>> = (0..theta.len())
        .into_par_iter()
        .map(|i| {
            let mut t = theta.to_vec();
            t[i] += h[i];
            let r = f(&t)?;
            Ok(r.iter().zip(r0).map(|(a, b)| (a - b) / h[i]).collect())
        })
        .collect::<Result<_, E>>()?;
    Ok(DMatrix::from_fn(r0.len(), theta.len(), |k, i| cols[i][k]))
}

fn norm2(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

/// An accepted step that lowers the cost by less than this ends the fit: with residuals in units
/// of the noise σ, a change of ‖r‖² by 0.05 is nothing the data can tell (a parameter's 1σ
/// moves it by 1).
pub const COST_TOLERANCE: f64 = 0.05;

/// Minimise ‖f(θ)‖² from `theta0` (forward-difference steps `h`), at most `max_iter` Jacobians;
/// stops when an accepted step lowers the cost by less than [`COST_TOLERANCE`].
pub fn levenberg_marquardt<F, E>(
    f: F,
    theta0: &[f64],
    h: &[f64],
    max_iter: usize,
) -> Result<LmFit, E>
where
    F: Fn(&[f64]) -> Result<Vec<f64>, E> + Sync,
    E: Send,
{
    let mut theta = theta0.to_vec();
    let mut r = f(&theta)?;
    let cost0 = norm2(&r);
    let mut cost = cost0;
    let mut lambda = 1e-3;
    let mut j = jacobian(&f, &theta, &r, h)?;
    let mut iterations = 1;
    let p = theta.len();
    while iterations < max_iter {
        let jt = j.transpose();
        let a = &jt * &j;
        let g = &jt * DVector::from_column_slice(&r);
        let mut improved = false;
        for _ in 0..12 {
            let mut m = a.clone();
            for i in 0..p {
                m[(i, i)] += lambda * a[(i, i)].max(1e-12);
            }
            let Some(delta) = m.cholesky().map(|c| c.solve(&(-&g))) else {
                lambda *= 10.0;
                continue;
            };
            let trial: Vec<f64> = theta.iter().zip(delta.iter()).map(|(t, d)| t + d).collect();
            match f(&trial) {
                Ok(rt) if norm2(&rt) < cost => {
                    let new = norm2(&rt);
                    let gain = cost - new;
                    theta = trial;
                    r = rt;
                    cost = new;
                    lambda = (lambda / 5.0).max(1e-9);
                    improved = gain > COST_TOLERANCE;
                    break;
                }
                // A candidate the plant cannot simulate (diverged) counts as worse.
                _ => lambda *= 10.0,
            }
        }
        j = jacobian(&f, &theta, &r, h)?;
        iterations += 1;
        if !improved {
            break;
        }
    }
    Ok(LmFit {
        theta,
        cost,
        cost0,
        jacobian: j,
        iterations,
        residuals: r.len(),
    })
}
