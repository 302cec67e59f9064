//! Grey-box identification of a rig: the physical parameters of `model`'s nonlinear plant
//! fitted to excitation runs by output error ([`predict`]: the logged inputs drive the plant,
//! its measurements are compared with the logged ones, weighted by each sensor's noise σ),
//! minimised by Levenberg–Marquardt ([`lm`]), with 95 % confidence intervals from the Jacobian
//! (the Fisher information), the residual, and the modal frequencies that follow.
//!
//! A fit that cannot be trusted is refused before anything is written ([`trust`]): an input at
//! the DAC limit, a measurement at the end of its ADC range (a clipped gauge), or a parameter the
//! runs do not determine (too little excitation: its confidence interval wider than
//! [`MAX_CI_PCT`]).
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use design::identify::{Experiment, IdentifyOptions, identify, params};
//! let rig = model::load_rig("configs/rig1dof-horizontal.toml".as_ref())?.with_modes(3);
//! let run = design::run::Run::read("run.csv".as_ref())?;
//! let exp = Experiment::from_run(&run, &rig)?;
//! let opts = IdentifyOptions::new(params::default_set(&rig, 2));
//! let fit = identify(&rig, &[exp], &opts)?;
//! println!("{}", fit.report());
//! # Ok(()) }
//! ```

pub mod frf;
pub mod lm;
pub mod params;
pub mod predict;
pub mod report;
pub mod trust;

pub use params::Param;
pub use predict::{Experiment, predict};

use model::Rig;

/// The widest 95 % confidence interval (half width, per cent of the value; µstrain for a gauge
/// offset: [`MAX_CI_OFFSET`]) a trusted fit may leave on any fitted parameter.
pub const MAX_CI_PCT: f64 = 10.0;
/// The same for a gauge offset, µstrain.
pub const MAX_CI_OFFSET: f64 = 2.0;

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    #[error(transparent)]
    Model(#[from] model::ModelError),
    #[error(transparent)]
    Run(#[from] crate::run::RunError),
    /// A run that does not fit the rig or is unusable.
    #[error("{path}: {message}")]
    RunData { path: String, message: String },
    /// The plant diverged for a candidate at the start (no fit possible).
    #[error("the plant diverged when simulated with the starting parameters")]
    Diverged,
    /// The data cannot support a fit (saturation, clipping, too little excitation): no overrides.
    #[error("the fit cannot be trusted: {0}")]
    Untrusted(String),
}

/// How to fit.
#[derive(Debug, Clone)]
pub struct IdentifyOptions {
    pub params: Vec<Param>,
    /// Most Jacobians (LM iterations).
    pub max_iter: usize,
}

impl IdentifyOptions {
    pub fn new(params: Vec<Param>) -> Self {
        IdentifyOptions {
            params,
            max_iter: 25,
        }
    }
}

/// One fitted parameter.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Estimate {
    pub name: String,
    /// The catalogue (starting) value.
    pub start: f64,
    pub value: f64,
    /// 95 % interval [lo, hi].
    pub ci95: [f64; 2],
    /// Half width of the interval, per cent of the value (µstrain for an offset).
    pub half_width: f64,
    /// Whether `half_width` is in per cent (else in the parameter's unit).
    pub relative: bool,
}

/// The fit of one measurement channel over one run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ChannelFit {
    pub run: String,
    pub channel: String,
    /// RMS of measured − predicted, in the channel's unit.
    pub rms: f64,
    /// The same over the sensor's noise σ (≈ 1: fitted down to the noise).
    pub rms_sigma: f64,
    /// 100·(1 − ‖y − ŷ‖/‖y − ȳ‖), per cent.
    pub fit_pct: f64,
}

/// A derived quantity (a modal frequency) with its 95 % interval by the delta method.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Derived {
    pub name: String,
    pub start: f64,
    pub value: f64,
    pub half_width: f64,
}

/// The result of [`identify`].
#[derive(Debug, Clone)]
pub struct Fit {
    /// The rig with the fitted values.
    pub rig: Rig,
    pub params: Vec<Param>,
    pub estimates: Vec<Estimate>,
    pub channels: Vec<ChannelFit>,
    pub derived: Vec<Derived>,
    /// s² = ‖r‖²/(N − p) (≈ 1 when the model fits down to the noise).
    pub s2: f64,
    /// Weighted cost ‖r‖² at the start and at the end.
    pub cost: [f64; 2],
    pub iterations: usize,
    /// Problems found, each a sentence; empty for a trusted fit.
    pub untrusted: Vec<String>,
}

/// The noise σ of each measurement channel of `rig`: the sensor's noise and its ADC's
/// quantisation (q/√12), in the measurement's unit.
pub fn channel_sigma(rig: &Rig) -> Vec<f64> {
    model::sensors::measurement_sensors(rig)
        .iter()
        .map(|s| {
            let q = (s.adc_range[1] - s.adc_range[0]) / (2f64.powi(s.adc_bits as i32) * s.gain);
            (s.noise_std * s.noise_std + q * q / 12.0).sqrt().max(1e-12)
        })
        .collect()
}

/// The rig with parameters `params` at fit coordinates `theta` about `start`.
pub fn rig_at(start: &Rig, params: &[Param], theta: &[f64]) -> Rig {
    let mut r = start.clone();
    for (p, &t) in params.iter().zip(theta) {
        p.set(&mut r, p.from_theta(t, p.get(start)));
    }
    r
}

/// The weighted residuals (measured − predicted)/σ of every run, run after run; `start[r]`
/// offsets run r's starting joint angles.
fn residuals(
    rig: &Rig,
    runs: &[Experiment],
    start: &[f64],
    sigma: &[f64],
    h: f64,
) -> Result<Vec<f64>, IdentifyError> {
    let mut r = Vec::new();
    let nj = rig.n_joints();
    for (i, e) in runs.iter().enumerate() {
        let theta0: Vec<f64> = e
            .theta0
            .iter()
            .zip(&start[i * nj..(i + 1) * nj])
            .map(|(a, b)| a + b)
            .collect();
        let y = predict::predict_from(rig, e, h, &theta0)?;
        for (c, (meas, pred)) in e.y.iter().zip(&y).enumerate() {
            r.extend(meas.iter().zip(pred).map(|(m, p)| (m - p) / sigma[c]));
        }
    }
    Ok(r)
}

/// Per-channel fit of `rig` on each run.
pub fn channel_fits(rig: &Rig, runs: &[Experiment]) -> Result<Vec<ChannelFit>, IdentifyError> {
    let sigma = channel_sigma(rig);
    let h = predict::substep(rig)?;
    let names = model::sensors::measurement_signals(rig);
    let mut out = Vec::new();
    for e in runs {
        let y = predict(rig, e, h)?;
        for (c, (meas, pred)) in e.y.iter().zip(&y).enumerate() {
            let n = meas.len() as f64;
            let mean = meas.iter().sum::<f64>() / n;
            let err: f64 = meas.iter().zip(pred).map(|(m, p)| (m - p).powi(2)).sum();
            let var: f64 = meas.iter().map(|m| (m - mean).powi(2)).sum();
            let rms = (err / n).sqrt();
            out.push(ChannelFit {
                run: e.path.clone(),
                channel: names[c].name.clone(),
                rms,
                rms_sigma: rms / sigma[c],
                fit_pct: 100.0 * (1.0 - (err / var.max(1e-300)).sqrt()),
            });
        }
    }
    Ok(out)
}

/// Fit `opts.params` of `rig` (the catalogue values are the start) to the runs.
pub fn identify(
    rig: &Rig,
    runs: &[Experiment],
    opts: &IdentifyOptions,
) -> Result<Fit, IdentifyError> {
    let mut untrusted = Vec::new();
    for e in runs {
        untrusted.extend(trust::check_data(rig, e));
    }
    if !untrusted.is_empty() {
        return Err(IdentifyError::Untrusted(untrusted.join("; ")));
    }
    let params = &opts.params;
    let sigma = channel_sigma(rig);
    let h = predict::substep(rig)?;
    // The physical parameters, then each run's starting joint angles (nuisance, rad).
    let np = params.len();
    let nuisance = runs.len() * rig.n_joints();
    let steps: Vec<f64> = params
        .iter()
        .map(|p| if p.logarithmic() { 1e-4 } else { 1e-2 })
        .chain(std::iter::repeat_n(1e-5, nuisance))
        .collect();
    let f = |theta: &[f64]| {
        let (tp, t0) = theta.split_at(np);
        residuals(&rig_at(rig, params, tp), runs, t0, &sigma, h)
    };
    let theta0 = vec![0.0; np + nuisance];
    let mut fit = lm::levenberg_marquardt(f, &theta0, &steps, opts.max_iter)?;
    let cov_all = fit.covariance();
    let cov = cov_all.view((0, 0), (np, np)).into_owned();
    fit.theta.truncate(np);
    let fitted = rig_at(rig, params, &fit.theta);
    let estimates: Vec<Estimate> = params
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let sd = cov[(i, i)].max(0.0).sqrt();
            let (t, v0) = (fit.theta[i], p.get(rig));
            let value = p.from_theta(t, v0);
            let ci = [
                p.from_theta(t - 1.96 * sd, v0),
                p.from_theta(t + 1.96 * sd, v0),
            ];
            let (half_width, relative) = if p.logarithmic() {
                (100.0 * ((1.96 * sd).exp() - 1.0), true)
            } else {
                (1.96 * sd, false)
            };
            Estimate {
                name: p.name(),
                start: v0,
                value,
                ci95: ci,
                half_width,
                relative,
            }
        })
        .collect();
    untrusted.extend(trust::check_fit(&estimates));
    let derived = report::modal_frequencies(rig, params, &fit.theta, &cov)?;
    Ok(Fit {
        channels: channel_fits(&fitted, runs)?,
        rig: fitted,
        params: params.clone(),
        estimates,
        derived,
        s2: fit.s2(),
        cost: [fit.cost0, fit.cost],
        iterations: fit.iterations,
        untrusted,
    })
}
