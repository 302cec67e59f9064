//! The non-parametric view beside the fit: the measured frequency response from an input to a
//! measurement, by the H1 estimate over Hann-windowed, half-overlapping segments (Welch):
//! H1(jω) = Σ conj(U)·Y / Σ |U|², and its coherence γ² = |Σ conj(U)·Y|² / (Σ|U|² Σ|Y|²)
//! (1 where the output is all the input's doing, near 0 where noise or other inputs dominate).
//! Compared with the model's G(jω) (the linearisation, [`crate::analysis::response`]).

use nalgebra::Complex;
use std::f64::consts::PI;

/// The H1 estimate at one frequency.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FrfPoint {
    /// rad/s.
    pub omega: f64,
    pub re: f64,
    pub im: f64,
    pub coherence: f64,
}

impl FrfPoint {
    pub fn value(&self) -> Complex<f64> {
        Complex::new(self.re, self.im)
    }
}

/// H1 from `u` to `y` (sampled every `ts` s) on segments of `seg` samples, at the bins from
/// `f_lo` to `f_hi` Hz (bin spacing 1/(seg·ts)).
pub fn h1(u: &[f64], y: &[f64], ts: f64, seg: usize, f_lo: f64, f_hi: f64) -> Vec<FrfPoint> {
    let n = u.len().min(y.len());
    if seg < 8 || n < seg {
        return Vec::new();
    }
    let df = 1.0 / (seg as f64 * ts);
    let (k_lo, k_hi) = (
        (f_lo / df).ceil().max(1.0) as usize,
        (f_hi / df).floor() as usize,
    );
    let window: Vec<f64> = (0..seg)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / seg as f64).cos())
        .collect();
    let starts: Vec<usize> = (0..=(n - seg)).step_by(seg / 2).collect();
    (k_lo..=k_hi.min(seg / 2))
        .map(|k| {
            let (mut suy, mut suu, mut syy) = (Complex::new(0.0, 0.0), 0.0, 0.0);
            let w = 2.0 * PI * k as f64 / seg as f64;
            // The windowed phasor of the bin, the same for every segment.
            let ew: Vec<Complex<f64>> = window
                .iter()
                .enumerate()
                .map(|(i, &h)| Complex::from_polar(h, -w * i as f64))
                .collect();
            for &s in &starts {
                let mean_u = u[s..s + seg].iter().sum::<f64>() / seg as f64;
                let mean_y = y[s..s + seg].iter().sum::<f64>() / seg as f64;
                let (mut fu, mut fy) = (Complex::new(0.0, 0.0), Complex::new(0.0, 0.0));
                for (i, e) in ew.iter().enumerate() {
                    fu += e * (u[s + i] - mean_u);
                    fy += e * (y[s + i] - mean_y);
                }
                suy += fu.conj() * fy;
                suu += fu.norm_sqr();
                syy += fy.norm_sqr();
            }
            let h = suy / suu.max(1e-300);
            FrfPoint {
                omega: 2.0 * PI * k as f64 * df,
                re: h.re,
                im: h.im,
                coherence: suy.norm_sqr() / (suu * syy).max(1e-300),
            }
        })
        .collect()
}

/// G(jω) of `rig`'s continuous linearisation at θ = 0 from input `input` to measurement
/// `output` (indices in the rig's order), on `omega` (rad/s).
pub fn model_response(
    rig: &model::Rig,
    input: usize,
    output: usize,
    omega: &[f64],
) -> Result<Vec<Complex<f64>>, model::ModelError> {
    let op = model::OperatingPoint {
        theta: vec![0.0; rig.n_joints()],
        payload: rig.payload,
    };
    let lin = model::linearize(rig, &op)?;
    let ss = crate::analysis::Ss {
        d: nalgebra::DMatrix::zeros(lin.c_m.nrows(), lin.b.ncols()),
        a: lin.a,
        b: lin.b,
        c: lin.c_m,
    };
    Ok(crate::analysis::response::siso(&ss, input, output, omega))
}

/// Coherence above which an H1 bin is trusted (the table, the error measure, the figure's line).
pub const TRUSTED_COHERENCE: f64 = 0.9;

/// The measured response and the two models' at the same frequencies, for one input/output pair.
#[derive(Debug, Clone)]
pub struct FrfComparison {
    pub measured: Vec<FrfPoint>,
    pub catalogue: Vec<Complex<f64>>,
    pub fitted: Vec<Complex<f64>>,
}

impl FrfComparison {
    /// H1 from u[`input`] to y[`output`] of `e` (segments of `seg` samples, `f_lo`–`f_hi` Hz) and
    /// both rigs' G(jω) at its bins.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        catalogue: &model::Rig,
        fitted: &model::Rig,
        e: &super::Experiment,
        input: usize,
        output: usize,
        seg: usize,
        (f_lo, f_hi): (f64, f64),
    ) -> Result<Self, model::ModelError> {
        let u: Vec<f64> = e.u.iter().map(|u| u[input]).collect();
        let measured = h1(&u, &e.y[output], e.ts, seg, f_lo, f_hi);
        let omega = self::omega(&measured);
        Ok(FrfComparison {
            catalogue: model_response(catalogue, input, output, &omega)?,
            fitted: model_response(fitted, input, output, &omega)?,
            measured,
        })
    }

    /// The bins' frequencies, rad/s.
    pub fn omega(&self) -> Vec<f64> {
        omega(&self.measured)
    }

    /// Mean |20 log₁₀ |G_model / H1|| in dB over the bins of coherence ≥ [`TRUSTED_COHERENCE`]
    /// (`None` when there is none): how far a model's magnitude is from the measurement
    /// where the measurement can be believed.
    pub fn mean_db_error(&self, model: &[Complex<f64>]) -> Option<f64> {
        let errs: Vec<f64> = self
            .measured
            .iter()
            .zip(model)
            .filter(|(p, _)| p.coherence >= TRUSTED_COHERENCE)
            .map(|(p, g)| (20.0 * (g.norm() / p.value().norm()).log10()).abs())
            .collect();
        (!errs.is_empty()).then(|| errs.iter().sum::<f64>() / errs.len() as f64)
    }
}

fn omega(pts: &[FrfPoint]) -> Vec<f64> {
    pts.iter().map(|p| p.omega).collect()
}
