//! The frequency response of the continuous plant, G(jω) = C (jωI − A)⁻¹ B + D, by a direct
//! complex solve at each frequency (no eigenvector basis: exact for defective or
//! ill-conditioned A as well).

use super::Ss;
use nalgebra::{Complex, DMatrix};

/// G(s) at one complex frequency; `None` at a pole (sI − A singular).
pub fn eval(ss: &Ss, s: Complex<f64>) -> Option<DMatrix<Complex<f64>>> {
    let n = ss.states();
    let m = DMatrix::from_fn(n, n, |i, j| {
        let a = Complex::new(-ss.a[(i, j)], 0.0);
        if i == j { a + s } else { a }
    });
    let rhs = ss.b.map(|v| Complex::new(v, 0.0));
    let x = m.lu().solve(&rhs)?;
    Some(ss.c.map(|v| Complex::new(v, 0.0)) * x + ss.d.map(|v| Complex::new(v, 0.0)))
}

/// The SISO response of channel (input `i`, output `o`) on `omega` (rad/s); ∞ at a pole.
pub fn siso(ss: &Ss, i: usize, o: usize, omega: &[f64]) -> Vec<Complex<f64>> {
    let ch = ss.channel(i, o);
    omega
        .iter()
        .map(|&w| {
            eval(&ch, Complex::new(0.0, w)).map_or(Complex::new(f64::INFINITY, 0.0), |g| g[(0, 0)])
        })
        .collect()
}

/// A log-spaced grid of `n` frequencies over [lo, hi] with every lightly damped pole's natural
/// frequency |λ| inside it added (so that no resonance peak falls between two points), sorted.
pub fn grid(ss: &Ss, lo: Option<f64>, hi: Option<f64>, n: usize) -> Vec<f64> {
    let poles = crate::analysis::poles(&ss.a).unwrap_or_default();
    let mags: Vec<f64> = poles
        .iter()
        .map(|p| p.norm())
        .filter(|v| *v > 1e-9)
        .collect();
    let min = mags.iter().copied().fold(f64::INFINITY, f64::min);
    let max = mags.iter().copied().fold(0.0, f64::max);
    let lo = lo.unwrap_or(if min.is_finite() { 0.1 * min } else { 0.1 });
    let hi = hi.unwrap_or(if max > 0.0 {
        (10.0 * max).min(1e5)
    } else {
        100.0
    });
    let n = n.max(2);
    let mut w: Vec<f64> = (0..n)
        .map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64))
        .collect();
    for p in &poles {
        let wn = p.norm();
        if p.im > 0.0 && -p.re < 0.5 * wn && wn > lo && wn < hi {
            // The peak of a lightly damped pair sits at ω ≈ Im λ; sample it and its flanks.
            for f in [1.0 - 0.5 * (-p.re / wn), 1.0, 1.0 + 0.5 * (-p.re / wn)] {
                w.push(p.im * f);
            }
        }
    }
    w.retain(|v| v.is_finite() && *v > 0.0);
    w.sort_by(f64::total_cmp);
    w.dedup();
    w
}
