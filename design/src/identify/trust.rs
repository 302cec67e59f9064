//! Whether a run can support a fit, and whether a fit determined what it claims.
//!
//! Before the fit: an input at its DAC limit means the loop was saturated (on a rig the drive
//! was then at its supply or current limit too, where the model is least sure), a measurement at
//! the end of its ADC range a clipped gauge or pot, whose samples say only "at least this much".
//! After it: a parameter whose 95 % interval is wider than [`super::MAX_CI_PCT`] is not
//! determined by the runs (too little excitation, or a parameter the experiment cannot see).

use super::{Estimate, Experiment, MAX_CI_OFFSET, MAX_CI_PCT};
use model::Rig;

/// The share of a limit within which a sample counts as at it.
const AT_LIMIT: f64 = 1e-6;

/// Problems of one run's data, each a sentence naming the channel, the limit and the samples.
pub fn check_data(rig: &Rig, e: &Experiment) -> Vec<String> {
    let mut out = Vec::new();
    for (j, joint) in rig.joints.iter().enumerate() {
        let [lo, hi] = joint.dac.range;
        let tol = AT_LIMIT * (hi - lo);
        let n =
            e.u.iter()
                .filter(|u| u[j] >= hi - tol || u[j] <= lo + tol)
                .count();
        if n > 0 {
            out.push(format!(
                "{}: input u{} is at its DAC limit [{lo}, {hi}] V in {n} of {} samples \
                 (a saturated input: lower the excitation's amplitude)",
                e.path,
                j + 1,
                e.len()
            ));
        }
    }
    let names = model::sensors::measurement_signals(rig);
    for (c, s) in model::sensors::measurement_sensors(rig).iter().enumerate() {
        let (a, b) = (s.adc_range[0] / s.gain, s.adc_range[1] / s.gain);
        let (lo, hi) = (a.min(b), a.max(b));
        let tol = 1e-3 * (hi - lo);
        let n = e.y[c]
            .iter()
            .filter(|&&y| y >= hi - tol || y <= lo + tol)
            .count();
        if n > 0 {
            out.push(format!(
                "{}: {} reads the end of its range [{lo:.4}, {hi:.4}] {} in {n} of {} samples \
                 (clipped: lower the excitation's amplitude)",
                e.path,
                names[c].name,
                names[c].unit,
                e.len()
            ));
        }
    }
    out
}

/// Parameters the fit did not determine.
pub fn check_fit(estimates: &[Estimate]) -> Vec<String> {
    estimates
        .iter()
        .filter(|e| {
            let limit = if e.relative {
                MAX_CI_PCT
            } else {
                MAX_CI_OFFSET
            };
            // NaN (an unbounded interval) counts as too wide.
            e.half_width.is_nan() || e.half_width > limit
        })
        .map(|e| {
            let unit = if e.relative { " %" } else { " µstrain" };
            let limit = if e.relative {
                MAX_CI_PCT
            } else {
                MAX_CI_OFFSET
            };
            format!(
                "{} is not determined by these runs: its 95 % interval is ±{:.3}{unit} (at most \
                 ±{limit}{unit} trusted); excite more (a chirp over the modes' band, slow \
                 triangle ramps for friction) or leave it out of --fit",
                e.name, e.half_width
            )
        })
        .collect()
}
