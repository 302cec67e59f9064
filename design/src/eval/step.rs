//! Step-response metrics of one sampled signal.
//!
//! With the step starting at sample `ks` (the first sample carrying the final reference r₁) and
//! the response normalised as e(t) = (y(t) − y(t_s)) / (r₁ − y(t_s)):
//!
//! - rise time: the time from e = 0.1 to e = 0.9 (first crossings, linearly interpolated);
//! - overshoot: 100·max(0, max e − 1) %, the peak refined by a parabola through three samples;
//! - settling time: from t_s to the last exit of |e − 1| ≤ band (interpolated); `None` when the
//!   response is still outside the band at the last sample.

use serde::Serialize;

/// The metrics of one step response. Times are relative to the step instant `t_step`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMetrics {
    /// Time of the step, s (absolute).
    pub t_step: f64,
    /// Response when the step was applied and the final reference.
    pub y_start: f64,
    pub r_final: f64,
    /// 10–90 % rise time, s; `None` if 90 % is never reached.
    pub rise_time: Option<f64>,
    /// Overshoot, % of the step size (0 when the response never exceeds the final reference).
    pub overshoot_pct: f64,
    /// Time of the largest excursion past the final reference, s; `None` without overshoot.
    pub peak_time: Option<f64>,
    /// Settling time into the band, s; `None` if not settled by the end of the run.
    pub settling_time: Option<f64>,
}

/// Step metrics of `y` following the reference `r`, both sampled at times `t`; `band` is the
/// settling band as a fraction of the step (0.02 for 2 %). `None` when there is no step: fewer
/// than three samples, or a step smaller than 1e-9 (relative to |r₁|, at least 1e-12 absolute).
pub fn step_metrics(t: &[f64], r: &[f64], y: &[f64], band: f64) -> Option<StepMetrics> {
    let n = t.len().min(r.len()).min(y.len());
    if n < 3 {
        return None;
    }
    let r1 = r[n - 1];
    let tol = 1e-9 * r1.abs().max(r[0].abs()).max(1e-3);
    let ks = r[..n]
        .iter()
        .position(|&v| (v - r[0]).abs() > tol)
        .unwrap_or(0);
    let y0 = y[ks];
    let amp = r1 - y0;
    // Also rejects a NaN amplitude.
    if amp.abs().partial_cmp(&(1e-9 * r1.abs().max(1e-3))) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let t0 = t[ks];
    let (t, y) = (&t[ks..n], &y[ks..n]);
    let e = |k: usize| (y[k] - y0) / amp;

    let crossing = |level: f64| -> Option<f64> {
        let k = (0..t.len()).find(|&k| e(k) >= level)?;
        if k == 0 {
            return Some(t[0]);
        }
        let (ea, eb) = (e(k - 1), e(k));
        Some(t[k - 1] + (t[k] - t[k - 1]) * (level - ea) / (eb - ea))
    };
    let rise_time = match (crossing(0.1), crossing(0.9)) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };

    let (kmax, emax) = (0..t.len())
        .map(|k| (k, e(k)))
        .fold(
            (0, f64::NEG_INFINITY),
            |acc, x| if x.1 > acc.1 { x } else { acc },
        );
    let (overshoot_pct, peak_time) = if emax > 1.0 {
        let (tp, ep) = refine_peak(t, &|k| e(k), kmax);
        (100.0 * (ep.max(emax) - 1.0), Some(tp - t0))
    } else {
        (0.0, None)
    };

    let outside = (0..t.len()).rev().find(|&k| (e(k) - 1.0).abs() > band);
    let settling_time = match outside {
        None => Some(0.0),
        Some(k) if k + 1 == t.len() => None,
        Some(k) => {
            let level = (e(k) - 1.0).signum() * band;
            let (fa, fb) = (e(k) - 1.0 - level, e(k + 1) - 1.0 - level);
            let frac = if fa != fb {
                (fa / (fa - fb)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            Some(t[k] + frac * (t[k + 1] - t[k]) - t0)
        }
    };

    Some(StepMetrics {
        t_step: t0,
        y_start: y0,
        r_final: r1,
        rise_time,
        overshoot_pct,
        peak_time,
        settling_time,
    })
}

/// Vertex of the parabola through samples k−1, k, k+1 (uniform spacing assumed locally);
/// the sample itself at either end of the record.
fn refine_peak(t: &[f64], e: &dyn Fn(usize) -> f64, k: usize) -> (f64, f64) {
    if k == 0 || k + 1 >= t.len() {
        return (t[k], e(k));
    }
    let (a, b, c) = (e(k - 1), e(k), e(k + 1));
    let denom = a - 2.0 * b + c;
    if denom >= 0.0 {
        return (t[k], b);
    }
    let d = 0.5 * (a - c) / denom; // offset in samples, |d| ≤ 1/2
    let h = 0.5 * (t[k + 1] - t[k - 1]);
    (t[k] + d * h, b - 0.25 * (a - c) * d)
}
