//! Frequency response of a discrete SISO loop.
//!
//! L(z) = c (zI − A)⁻¹ b + d evaluated on the unit circle z = e^{jωT}, 0 < ω ≤ π/T. The phase
//! is unwrapped along the grid from a start on the branch of the low-frequency asymptote: a
//! loop with k poles at z = 1 (its magnitude falls at 20·k dB/decade there) starts near
//! −90°·k, so that an LQG loop with integral action (k = 2: the hub integrates the rate, the
//! controller integrates the tip error) starts at −180°, not at +180°. Margins are in
//! [`super::margins`].

use super::PlotError;
use nalgebra::{Complex, DMatrix};
use serde::Serialize;
use std::f64::consts::PI;

/// A discrete single-input single-output loop transfer function in state-space form.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteLoop {
    pub a: DMatrix<f64>,
    /// n×1.
    pub b: DMatrix<f64>,
    /// 1×n.
    pub c: DMatrix<f64>,
    pub d: f64,
    /// Sampling period, s.
    pub ts: f64,
}

impl DiscreteLoop {
    /// Check the dimensions (A n×n, b n×1, c 1×n) and that T > 0 and every entry is finite.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: f64,
        ts: f64,
    ) -> Result<Self, PlotError> {
        let n = a.nrows();
        if a.ncols() != n || b.shape() != (n, 1) || c.shape() != (1, n) {
            return Err(PlotError::Loop(format!(
                "A is {:?}, b {:?}, c {:?}: expected n×n, n×1, 1×n",
                a.shape(),
                b.shape(),
                c.shape()
            )));
        }
        if !(ts > 0.0 && ts.is_finite()) {
            return Err(PlotError::Loop(format!(
                "sampling period {ts} s, expected > 0"
            )));
        }
        if !(a
            .iter()
            .chain(b.iter())
            .chain(c.iter())
            .all(|v| v.is_finite())
            && d.is_finite())
        {
            return Err(PlotError::Loop("non-finite entry in A, b, c or d".into()));
        }
        Ok(DiscreteLoop { a, b, c, d, ts })
    }

    /// L(e^{jωT}).
    pub fn eval(&self, omega: f64) -> Complex<f64> {
        let n = self.a.nrows();
        let z = Complex::from_polar(1.0, omega * self.ts);
        let m = DMatrix::from_fn(n, n, |i, j| {
            let a = Complex::new(-self.a[(i, j)], 0.0);
            if i == j { a + z } else { a }
        });
        let rhs = DMatrix::from_fn(n, 1, |i, _| Complex::new(self.b[(i, 0)], 0.0));
        let x = m.lu().solve(&rhs);
        let d = Complex::new(self.d, 0.0);
        match x {
            Some(x) => (0..n).fold(d, |acc, i| acc + x[(i, 0)] * self.c[(0, i)]),
            // A pole on the unit circle at exactly this frequency.
            None => Complex::new(f64::INFINITY, 0.0),
        }
    }

    /// Nyquist frequency π/T, rad/s.
    pub fn nyquist(&self) -> f64 {
        PI / self.ts
    }
}

/// `n` log-spaced frequencies from 10⁻⁴·π/T to π/T inclusive, rad/s.
pub fn log_grid(ts: f64, n: usize) -> Vec<f64> {
    let hi = PI / ts;
    let lo = hi * 1e-4;
    let n = n.max(2);
    (0..n)
        .map(|k| {
            if k + 1 == n {
                hi
            } else {
                lo * (hi / lo).powf(k as f64 / (n - 1) as f64)
            }
        })
        .collect()
}

/// The frequency response on a grid: magnitude (ratio and dB) and unwrapped phase (degrees,
/// starting on the branch of the low-frequency asymptote, see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodeData {
    pub omega: Vec<f64>,
    pub mag: Vec<f64>,
    pub mag_db: Vec<f64>,
    pub phase_deg: Vec<f64>,
}

/// `p` wrapped to (−180°, 180°].
pub fn wrap_deg(p: f64) -> f64 {
    let w = (p + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 { 180.0 } else { w }
}

/// The number of poles at z = 1 the magnitude slope between two low frequencies shows:
/// round(−Δ log|L| / Δ log ω), at least 0.
fn low_frequency_type(w: &[f64], mag: &[f64]) -> i64 {
    if w.len() < 2 || !(mag[0] > 0.0 && mag[1] > 0.0) || !(mag[0].is_finite()) {
        return 0;
    }
    let slope = (mag[1].ln() - mag[0].ln()) / (w[1].ln() - w[0].ln());
    if slope.is_finite() {
        (-slope).round().max(0.0) as i64
    } else {
        0
    }
}

/// [`bode_from_response`] of the loop `l` on `omega`.
pub fn bode_data(l: &DiscreteLoop, omega: &[f64]) -> BodeData {
    let resp: Vec<Complex<f64>> = omega.iter().map(|&w| l.eval(w)).collect();
    bode_from_response(omega, &resp)
}

/// Magnitude and unwrapped phase of a frequency response `resp` sampled at `omega` (any
/// system, discrete or continuous: the phase starts on the low-frequency asymptote's branch).
pub fn bode_from_response(omega: &[f64], resp: &[Complex<f64>]) -> BodeData {
    let mag: Vec<f64> = resp.iter().map(|r| r.norm()).collect();
    let start = -90.0 * low_frequency_type(omega, &mag) as f64;
    let mut phase_deg: Vec<f64> = Vec::with_capacity(resp.len());
    for (k, r) in resp.iter().enumerate() {
        let p = r.arg().to_degrees();
        let prev = if k == 0 { start } else { phase_deg[k - 1] };
        phase_deg.push(prev + wrap_deg(p - prev));
    }
    BodeData {
        omega: omega.to_vec(),
        mag_db: mag.iter().map(|m| 20.0 * m.log10()).collect(),
        mag,
        phase_deg,
    }
}
