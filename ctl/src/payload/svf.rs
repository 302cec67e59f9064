//! The state-variable filter λ⁴/(s+λ)⁴ that gives a signal's filtered derivatives, discretised
//! exactly (zero-order hold) in normalised time.

/// Filter order: the fit needs the second derivative of the strain, the fourth order gives a
/// steeper roll-off above the first mode.
pub const ORDER: usize = 4;

/// The discretised filter x ← Φ·x + Γ·u with x = [f, f', f'', f'''] (derivatives in normalised
/// time): f = F·u and each further state the derivative of the previous one.
#[derive(Debug, Clone, PartialEq)]
pub struct Svf {
    pub phi: [[f64; ORDER]; ORDER],
    pub gamma: [f64; ORDER],
}

impl Svf {
    /// The filter of bandwidth `lambda` (in normalised time) sampled every `dt` (normalised).
    pub fn new(lambda: f64, dt: f64) -> Svf {
        // Augmented [[A, B], [0, 0]]·dt, whose exponential holds Φ and Γ.
        const N: usize = ORDER + 1;
        let mut m = [[0.0; N]; N];
        for (i, row) in m.iter_mut().enumerate().take(ORDER - 1) {
            row[i + 1] = dt;
        }
        let l2 = lambda * lambda;
        let coeffs = [l2 * l2, 4.0 * l2 * lambda, 6.0 * l2, 4.0 * lambda];
        for (j, c) in coeffs.iter().enumerate() {
            m[ORDER - 1][j] = -c * dt;
        }
        m[ORDER - 1][ORDER] = coeffs[0] * dt;
        let e = expm(m);
        let mut svf = Svf {
            phi: [[0.0; ORDER]; ORDER],
            gamma: [0.0; ORDER],
        };
        for (i, row) in e.iter().take(ORDER).enumerate() {
            svf.phi[i].copy_from_slice(&row[..ORDER]);
            svf.gamma[i] = row[ORDER];
        }
        svf
    }

    /// The state at rest under a constant input `u`: f = u, all derivatives 0.
    pub fn rest(u: f64) -> [f64; ORDER] {
        let mut x = [0.0; ORDER];
        x[0] = u;
        x
    }

    /// One sample: x ← Φ·x + Γ·u.
    pub fn step(&self, x: &mut [f64; ORDER], u: f64) {
        let old = *x;
        for (i, xi) in x.iter_mut().enumerate() {
            let mut acc = self.gamma[i] * u;
            for (a, b) in self.phi[i].iter().zip(&old) {
                acc += a * b;
            }
            *xi = acc;
        }
    }
}

/// exp(m) by nalgebra (scaling and squaring with Padé approximants; built once, off the loop).
fn expm<const N: usize>(m: [[f64; N]; N]) -> [[f64; N]; N] {
    let e = nalgebra::DMatrix::<f64>::from_fn(N, N, |i, j| m[i][j]).exp();
    std::array::from_fn(|i| std::array::from_fn(|j| e[(i, j)]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant input leaves the rest state unchanged; the filter's DC gain is 1.
    #[test]
    fn rest_is_a_fixed_point_and_dc_gain_is_one() {
        let f = Svf::new(3.0, 0.05);
        let mut x = Svf::rest(2.5);
        f.step(&mut x, 2.5);
        assert!((x[0] - 2.5).abs() < 1e-12 && x[1..].iter().all(|v| v.abs() < 1e-12));
        let mut x = Svf::rest(0.0);
        for _ in 0..2000 {
            f.step(&mut x, 1.0);
        }
        assert!((x[0] - 1.0).abs() < 1e-9, "{x:?}");
    }

    /// On a slow sine the states are the filtered signal's derivatives: f' ≈ ω cos and
    /// f'' ≈ −ω² sin once the transient has died, up to the filter's small lag.
    #[test]
    fn states_are_derivatives_of_a_slow_sine() {
        let (lambda, dt, w) = (20.0, 1e-3, 1.0);
        let f = Svf::new(lambda, dt);
        let mut x = Svf::rest(0.0);
        let steps = 20_000;
        for k in 0..steps {
            f.step(&mut x, (w * k as f64 * dt).sin());
        }
        // The held input lags half a sample; the filter 4/λ.
        let t = (steps - 1) as f64 * dt - 0.5 * dt - 4.0 / lambda;
        assert!((x[0] - (w * t).sin()).abs() < 1e-2, "f {}", x[0]);
        assert!((x[1] - w * (w * t).cos()).abs() < 5e-3, "f' {}", x[1]);
        assert!((x[2] + w * w * (w * t).sin()).abs() < 5e-3, "f'' {}", x[2]);
    }
}
