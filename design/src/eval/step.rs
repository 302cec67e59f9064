//! Step-response metrics of one sampled signal.
//!
//! With the step starting at sample `ks` (the first sample carrying the final reference r₁) and
//! the response normalised as e(t) = (y(t) − y(t_s)) / (r₁ − y(t_s)):
//!
//! - rise time: the time from e = 0.1 to e = 0.9 (first crossings, linearly interpolated);
//! - overshoot: 100·max(0, max e − 1) %, the peak refined by a parabola through three samples;
//! - settling time: from t_s to the last exit of |e − 1| ≤ band (interpolated); `None` when the
//!   response is still outside the band at the last sample.
//!
//! A run whose reference moves several times (out and back, a `seq:` of steps, a square wave) is
//! cut into its steps by [`step_segments`] first: every constant-reference plateau that follows a
//! change of the reference is one step response, measured from the start of that change to the
//! end of the plateau (see [`step_responses`]).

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

    let settling_time = settle_instant(t, &|k| e(k) - 1.0, band).map(|ts| ts - t0);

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

/// The instant from which |dev| ≤ band to the end of the record: the last exit from the band,
/// interpolated linearly, or `t[0]` when dev never leaves it; `None` when it is still outside
/// at the last sample.
pub(super) fn settle_instant(t: &[f64], dev: &dyn Fn(usize) -> f64, band: f64) -> Option<f64> {
    let outside = (0..t.len()).rev().find(|&k| dev(k).abs() > band);
    match outside {
        None => t.first().copied(),
        Some(k) if k + 1 == t.len() => None,
        Some(k) => {
            let level = dev(k).signum() * band;
            let (fa, fb) = (dev(k) - level, dev(k + 1) - level);
            let frac = if fa != fb {
                (fa / (fa - fb)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            Some(t[k] + frac * (t[k + 1] - t[k]))
        }
    }
}

/// Vertex of the parabola through samples k−1, k, k+1 (uniform spacing assumed locally);
/// the sample itself at either end of the record.
pub(super) fn refine_peak(t: &[f64], e: &dyn Fn(usize) -> f64, k: usize) -> (f64, f64) {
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

/// One step of a reference: the samples `[start, end)` of one step response. `start` is the last
/// sample before the reference leaves the previous plateau (0 for the first plateau of a run),
/// `plateau` the first sample of the new constant value, `end` one past its last sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct StepSegment {
    pub start: usize,
    pub plateau: usize,
    pub end: usize,
}

/// Fewest samples of constant reference that count as a plateau (a step response needs three).
pub const MIN_PLATEAU: usize = 3;

/// A step smaller than this fraction of the largest step of the run is not a step (sensor noise
/// at the start of a `hold`, a ripple of a clamped reference).
pub const MIN_STEP_FRACTION: f64 = 0.01;

/// The first plateau of a run is a step from the initial position only when that offset is at
/// least this fraction of the largest later change of the reference (or there is none).
pub const START_STEP_FRACTION: f64 = 0.2;

/// Cut the reference `r` into its steps. `y_start` is the response at the first sample: a run
/// whose reference is constant from the start is one step from `y_start` to that value.
///
/// A plateau is a maximal run of at least [`MIN_PLATEAU`] samples over which r changes by no
/// more than 1e-12·max(1, |r|) per sample. Every plateau after a change of the reference is a
/// step from the previous plateau's value (the first plateau: from `y_start`) to its own; steps
/// smaller than [`MIN_STEP_FRACTION`] of the largest (or than 1e-9·max(|r|, 1e-3)) are dropped,
/// and so is a first plateau from sample 0 whose offset from `y_start` is below
/// [`START_STEP_FRACTION`] of the largest later change.
/// A reference that never rests (ramp, sine) has no step.
pub fn step_segments(r: &[f64], y_start: f64) -> Vec<StepSegment> {
    let n = r.len();
    let constant = |k: usize| (r[k + 1] - r[k]).abs() <= 1e-12 * r[k].abs().max(1.0);
    // Plateaus as [first, end) sample ranges.
    let mut plateaus: Vec<(usize, usize)> = Vec::new();
    let mut k = 0;
    while k < n {
        let mut e = k + 1;
        while e < n && constant(e - 1) {
            e += 1;
        }
        if e - k >= MIN_PLATEAU {
            plateaus.push((k, e));
        }
        k = e;
    }
    let mut steps: Vec<(StepSegment, f64)> = Vec::new();
    let mut before = y_start;
    let mut prev_end = 0;
    for &(first, end) in &plateaus {
        let start = if first == 0 { 0 } else { prev_end.max(1) - 1 };
        let size = (r[first] - before).abs();
        if size.is_finite() {
            steps.push((
                StepSegment {
                    start,
                    plateau: first,
                    end,
                },
                size,
            ));
        }
        before = r[first];
        prev_end = end;
    }
    let scale = r.iter().fold(1e-3_f64, |m, v| m.max(v.abs()));
    let largest = steps.iter().fold(0.0_f64, |m, s| m.max(s.1));
    let min = (MIN_STEP_FRACTION * largest).max(1e-9 * scale);
    // The first plateau of a run whose reference changes later is a step only if it is a
    // real one; a smaller offset between the arm at rest and the reference (a vertical arm's
    // static sag under a `hold`) is the start-up transient.
    let largest_change = steps
        .iter()
        .filter(|s| s.0.start > 0 || s.0.plateau > 0)
        .fold(0.0_f64, |m, s| m.max(s.1));
    steps
        .into_iter()
        .filter(|s| s.1 > min)
        .filter(|s| s.0.plateau > 0 || s.1 >= START_STEP_FRACTION * largest_change)
        .map(|s| s.0)
        .collect()
}

/// The metrics of every step of `y` following `r` (see [`step_segments`]), in time order; empty
/// when the reference makes no step.
pub fn step_responses(t: &[f64], r: &[f64], y: &[f64], band: f64) -> Vec<StepMetrics> {
    let n = t.len().min(r.len()).min(y.len());
    if n < MIN_PLATEAU {
        return Vec::new();
    }
    step_segments(&r[..n], y[0])
        .into_iter()
        .filter_map(|s| {
            let seg = s.start..s.end;
            step_metrics(&t[seg.clone()], &r[seg.clone()], &y[seg], band)
        })
        .collect()
}

/// The worst of several step responses, metric by metric (the largest rise time, overshoot and
/// settling time; a metric undefined in any step is undefined here).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorstStep {
    /// Number of steps it summarises (≥ 1).
    pub steps: usize,
    pub rise_time: Option<f64>,
    pub overshoot_pct: f64,
    pub settling_time: Option<f64>,
}

/// The worst of `steps`; `None` when there is no step.
pub fn worst_step(steps: &[StepMetrics]) -> Option<WorstStep> {
    let worst = |f: &dyn Fn(&StepMetrics) -> Option<f64>| {
        steps
            .iter()
            .map(f)
            .try_fold(f64::NEG_INFINITY, |m, v| v.map(|v| m.max(v)))
    };
    (!steps.is_empty()).then(|| WorstStep {
        steps: steps.len(),
        rise_time: worst(&|s| s.rise_time),
        overshoot_pct: steps.iter().fold(0.0, |m, s| m.max(s.overshoot_pct)),
        settling_time: worst(&|s| s.settling_time),
    })
}
