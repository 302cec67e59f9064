//! Recursive least squares with forgetting in fixed-size arrays (no allocation, bounded work).

/// Most parameters the fit can carry.
pub const MAX_PARAMS: usize = 12;

/// θ̂ minimising Σ λ^(k−i)·(z_i − φ_iᵀθ)² with covariance P, the first `n` of `MAX_PARAMS`.
#[derive(Debug, Clone, PartialEq)]
pub struct Rls {
    n: usize,
    theta: [f64; MAX_PARAMS],
    p: [[f64; MAX_PARAMS]; MAX_PARAMS],
    p0: f64,
    /// Exponentially weighted variance of the prediction error z − φᵀθ̂.
    var_e: f64,
    updates: u64,
}

impl Rls {
    /// `n` parameters (clamped to `MAX_PARAMS`) starting at `theta0`, P = p0·I.
    pub fn new(n: usize, theta0: &[f64], p0: f64) -> Rls {
        let n = n.min(MAX_PARAMS);
        let mut r = Rls {
            n,
            theta: [0.0; MAX_PARAMS],
            p: [[0.0; MAX_PARAMS]; MAX_PARAMS],
            p0,
            var_e: 0.0,
            updates: 0,
        };
        r.reset(theta0);
        r
    }

    /// Back to θ = `theta0`, P = p0·I.
    pub fn reset(&mut self, theta0: &[f64]) {
        self.theta = [0.0; MAX_PARAMS];
        for (t, v) in self.theta.iter_mut().zip(theta0).take(self.n) {
            *t = *v;
        }
        self.p = [[0.0; MAX_PARAMS]; MAX_PARAMS];
        for i in 0..self.n {
            self.p[i][i] = self.p0;
        }
        self.var_e = 0.0;
        self.updates = 0;
    }

    /// One measurement z = φᵀθ + e with forgetting factor `lambda` ∈ (0, 1]:
    /// k = Pφ/(λ + φᵀPφ), θ ← θ + k·(z − φᵀθ), P ← (P − k·φᵀP)/λ, then each diagonal of P is
    /// bounded by p0 (rows and columns scaled, which keeps P positive semi-definite): no
    /// covariance wind-up however long the excitation lacks a direction.
    /// Returns the prediction error z − φᵀθ̂ before the update.
    // Index loops: the first n of fixed arrays, in the textbook's notation.
    #[allow(clippy::needless_range_loop)]
    pub fn update(&mut self, phi: &[f64], z: f64, lambda: f64) -> f64 {
        let n = self.n;
        let mut e = z;
        for i in 0..n {
            e -= phi[i] * self.theta[i];
        }
        let mut pphi = [0.0; MAX_PARAMS];
        let mut den = lambda;
        for i in 0..n {
            for j in 0..n {
                pphi[i] += self.p[i][j] * phi[j];
            }
            den += phi[i] * pphi[i];
        }
        for i in 0..n {
            self.theta[i] += pphi[i] / den * e;
        }
        for i in 0..n {
            for j in 0..n {
                self.p[i][j] = (self.p[i][j] - pphi[i] * pphi[j] / den) / lambda;
            }
        }
        for i in 0..n {
            let d = self.p[i][i];
            if d > self.p0 {
                let s = (self.p0 / d).sqrt();
                for j in 0..n {
                    self.p[i][j] *= s;
                    self.p[j][i] *= s;
                }
            }
        }
        self.var_e = if self.updates == 0 {
            e * e
        } else {
            lambda * self.var_e + (1.0 - lambda) * e * e
        };
        self.updates = self.updates.saturating_add(1);
        e
    }

    /// The exponentially weighted variance of the prediction errors.
    pub fn error_variance(&self) -> f64 {
        self.var_e
    }

    pub fn theta(&self) -> &[f64] {
        &self.theta[..self.n]
    }

    /// P[i][i]·σ_e²: the variance of parameter i under the fit's own error level.
    pub fn variance(&self, i: usize) -> f64 {
        self.p[i][i] * self.var_e
    }

    /// The bound (and start) of P's diagonal.
    pub fn p0(&self) -> f64 {
        self.p0
    }

    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// θ and P all finite.
    pub fn is_finite(&self) -> bool {
        self.theta.iter().all(|v| v.is_finite())
            && self.p.iter().flatten().all(|v| v.is_finite())
            && self.var_e.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without noise and forgetting, RLS recovers the exact parameters of z = φᵀθ.
    #[test]
    fn recovers_exact_parameters() {
        let truth = [2.0, -0.5, 0.25];
        let mut r = Rls::new(3, &[0.0; 3], 1e8);
        for k in 0..200 {
            let x = k as f64 * 0.1;
            let phi = [x.sin(), x.cos(), 1.0];
            let z: f64 = phi.iter().zip(&truth).map(|(a, b)| a * b).sum();
            r.update(&phi, z, 1.0);
        }
        for (a, b) in r.theta().iter().zip(&truth) {
            assert!((a - b).abs() < 1e-6, "{:?}", r.theta());
        }
    }

    /// With forgetting, a parameter that jumps is tracked; P stays bounded by p0 even when one
    /// direction is never excited.
    #[test]
    fn tracks_a_jump_and_bounds_the_covariance() {
        let mut r = Rls::new(2, &[0.0; 2], 100.0);
        for k in 0..4000 {
            let a = if k < 2000 { 1.0 } else { 3.0 };
            let phi = [(k as f64 * 0.05).sin(), 0.0];
            r.update(&phi, a * phi[0], 0.99);
        }
        assert!((r.theta()[0] - 3.0).abs() < 1e-6);
        assert!(r.p[1][1] <= 100.0 && r.p[0][0] <= 100.0);
    }
}
