//! Whether the sampling period can see the model's modes. A lightly damped mode whose frequency
//! is at or above the Nyquist frequency π/ts aliases: the sampled design model folds it onto a
//! lower frequency, so the estimator, the feedback and every run sampled at ts see the alias, not
//! the mode, and a run can look still while the arm rings between its samples.

use nalgebra::DMatrix;
use std::f64::consts::PI;

/// Modes damped less than this are the ones a sampled run would miss (a heavily damped pole
/// decays within its own period and has nothing to alias).
const RINGING_DAMPING: f64 = 0.7;

/// One note per lightly damped mode of the continuous model `a` that the period `ts` cannot
/// resolve, naming its frequency, the Nyquist frequency and the alias a sampled run shows.
/// `source` names the model (the rig file or the model file).
pub fn unresolved_modes(a: &DMatrix<f64>, ts: f64, source: &str) -> Vec<String> {
    let Ok(poles) = crate::analysis::poles(a) else {
        return Vec::new();
    };
    let nyquist = PI / ts;
    let mut notes = Vec::new();
    for p in poles.iter().filter(|p| p.im > 0.0) {
        let zeta = -p.re / p.norm();
        if zeta >= RINGING_DAMPING || p.im < nyquist {
            continue;
        }
        let f = p.im / (2.0 * PI);
        let fs = 1.0 / ts;
        let alias = (f - fs * (f / fs).round()).abs();
        notes.push(format!(
            "{source}: a mode at {f:.3} Hz (ζ = {zeta:.4}) is above the Nyquist frequency \
             {:.3} Hz of ts = {ts} s: the sampled model, the estimator and every run sampled at \
             this rate see it as {alias:.3} Hz; choose ts ≤ {:.2e} s (10 samples a period) or a \
             model without the mode",
            fs / 2.0,
            1.0 / (10.0 * f)
        ));
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mass–spring–damper ẍ + 2ζω ẋ + ω² x = 0.
    fn oscillator(f_hz: f64, zeta: f64) -> DMatrix<f64> {
        let w = 2.0 * PI * f_hz;
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * zeta * w])
    }

    #[test]
    fn a_mode_above_nyquist_is_named_with_its_alias() {
        // 32 Hz sampled at 10 Hz: ω_d = 32·√(1 − 0.01²) Hz, seen at |32 − 30| = 2 Hz.
        let notes = unresolved_modes(&oscillator(32.0, 0.01), 0.1, "rig.toml");
        assert_eq!(notes.len(), 1, "{notes:?}");
        let n = &notes[0];
        assert!(n.starts_with("rig.toml: a mode at 31.998 Hz"), "{n}");
        assert!(n.contains("Nyquist frequency 5.000 Hz"), "{n}");
        assert!(n.contains("see it as 1.998 Hz"), "{n}");
    }

    #[test]
    fn modes_below_nyquist_and_damped_poles_pass() {
        assert!(unresolved_modes(&oscillator(4.9, 0.01), 0.1, "m").is_empty());
        assert!(unresolved_modes(&oscillator(32.0, 0.01), 0.001, "m").is_empty());
        // ζ = 0.9: decays within its own period, nothing to alias.
        assert!(unresolved_modes(&oscillator(32.0, 0.9), 0.1, "m").is_empty());
    }
}
