//! The regressors the fit reads from a measurement vector besides the fitted strain: the
//! drives (joint rates, base strains), the rotation's terms (centrifugal softening, centripetal
//! drives across the elbow) and gravity's bending moment; all normalised as in the artifact.

use super::{CONVECTIVE, MAX_GRAVITY, MOVE_RATE, PayloadEstimator};

impl PayloadEstimator {
    /// cos of the links' absolute angles (θ_1, θ_1 + θ_2) from the pots: the shape of gravity's
    /// bending moment at the gauge (zero without gravity regressors).
    pub(super) fn gravity(&self, y: &[f64]) -> [f64; MAX_GRAVITY] {
        let mut out = [0.0; MAX_GRAVITY];
        let mut angle = 0.0;
        for k in 0..self.ng {
            angle += y[self.pots[k]];
            out[k] = angle.cos();
        }
        out
    }

    /// Whether every joint is slower than [`MOVE_RATE`] × rate_ref.
    pub(super) fn joints_slow(&self, y: &[f64]) -> bool {
        self.drives[..self.nr]
            .iter()
            .all(|&k| y[k].abs() < MOVE_RATE * self.rate_ref)
    }

    /// The centripetal drives of an elbow, normalised: sin θ_b2·Ω² and sin θ_b2·θ̇_1², rates by
    /// rate_ref (zero without an elbow).
    pub(super) fn centripetal(&self, y: &[f64]) -> [f64; CONVECTIVE] {
        if !self.convective {
            return [0.0; CONVECTIVE];
        }
        let w1 = y[self.drives[0]] / self.rate_ref;
        let w = w1 + y[self.drives[1]] / self.rate_ref;
        let sin = y[self.theta_measurement].sin();
        [sin * w * w, sin * w1 * w1]
    }

    /// Ω²/ω_ref², Ω = Σ θ̇_j the outer link's absolute rate: the arm's centrifugal softening.
    pub(super) fn softening(&self, y: &[f64]) -> f64 {
        let w: f64 = self.drives[..self.nr].iter().map(|&k| y[k]).sum();
        w * w / self.omega2_ref
    }

    /// Drive j, normalised: a joint rate (by rate_ref) or a base strain (by strain_ref).
    pub(super) fn drive(&self, y: &[f64], j: usize) -> f64 {
        let scale = if j < self.nr {
            self.rate_ref
        } else {
            self.strain_ref
        };
        y[self.drives[j]] / scale
    }
}
