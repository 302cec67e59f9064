//! Tracking of a planned move, and regulation of a joint told to hold.
//!
//! A **move** of joint j is one segment of its planned reference r (the logged `ref_` column, the
//! shaped reference the controller followed), cut as [`step_segments`] cuts steps: from the
//! reference's first change (`t_move`, the last sample of the previous plateau) to its planned
//! arrival (`t_arrival`, the first sample of the new plateau: when it stops changing), then the
//! plateau until the next move. Its travel is target − from, with `from` the previous plateau
//! (the first plateau of a run: the tip at the first sample). With the tip y:
//!
//! - peak tracking error: max |r − y| over [t_move, t_arrival];
//! - RMS tracking error: √(Σ (r_k − y_k)²·Δt_k / (t_arrival − t_move)) over the samples of
//!   [t_move, t_arrival) (|r − y| at t_move when the move is a jump);
//! - arrival error: |y − target| at t_arrival;
//! - overshoot: 100·max(0, max sign(travel)·(y − target)) / |travel| %, over the whole segment,
//!   the peak refined by a parabola through three samples;
//! - time to stay within ±1 % of the travel after the planned arrival: the last exit of
//!   |y − target| ≤ 0.01·|travel| in the plateau minus t_arrival (0 when the tip is inside from
//!   the arrival on; `None` when it is outside at the plateau's last sample).
//!
//! A reference that never rests (ramp, sine) has no move.
//!
//! A joint whose reference does not move is told to **hold** and is judged on regulation: its
//! excursion max |y(t) − y(t_a)| for t ≥ t_a, where t_a is the first change of any other
//! joint's reference (the run's start when none moves). "Does not move": the reference is
//! constant over the whole run, and either the run carries the unshaped reference (a simulated
//! run: the controller starts its reference at the measured joint, so a constant one is a hold
//! whatever the tip's static sag) or it starts within [`HOLD_OFFSET_RAD`] of the tip. A constant
//! reference farther from the tip is a step from the tip's start (a synthetic run's way to write
//! a step at t = 0).

use super::step::{refine_peak, settle_instant, step_segments};
use serde::Serialize;

/// Band of the settling time after the planned arrival: ±1 % of the travel.
pub const ARRIVAL_BAND: f64 = 0.01;

/// A constant reference farther than this from the tip at the first sample is a step from
/// there, not a hold, in a run without the unshaped reference. A run of the rig starts its
/// reference at the measured joint, so its hold is off the tip by the tip's static sag only:
/// on the shipped vertical rigs at the start 39 mrad (1DOF) and 51 mrad (2DOF shoulder).
pub const HOLD_OFFSET_RAD: f64 = 0.1;

/// How the tip followed one planned move, or the worst over several (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tracking {
    pub peak_tracking_error_rad: f64,
    pub rms_tracking_error_rad: f64,
    pub arrival_error_rad: f64,
    pub overshoot_pct: f64,
    /// From the planned arrival, s; `None`: not inside ±1 % by the end of the plateau.
    pub settle_1pct_after_arrival_s: Option<f64>,
}

impl Tracking {
    /// Every metric under its goal's name, in the goals' order.
    pub fn named(&self) -> [(&'static str, Option<f64>); 5] {
        [
            (
                "peak_tracking_error_rad",
                Some(self.peak_tracking_error_rad),
            ),
            ("rms_tracking_error_rad", Some(self.rms_tracking_error_rad)),
            ("arrival_error_rad", Some(self.arrival_error_rad)),
            ("overshoot_pct", Some(self.overshoot_pct)),
            (
                "settle_1pct_after_arrival_s",
                self.settle_1pct_after_arrival_s,
            ),
        ]
    }
}

/// The metrics of one planned move. Times are absolute (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MoveMetrics {
    pub t_move: f64,
    pub t_arrival: f64,
    pub from: f64,
    pub target: f64,
    #[serde(flatten)]
    pub tracking: Tracking,
}

/// The worst of a joint's moves, metric by metric (a settling time undefined in any move is
/// undefined here).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorstMove {
    pub moves: usize,
    #[serde(flatten)]
    pub worst: Tracking,
}

/// The regulation of a joint told to hold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HoldMetrics {
    /// t_a: from when the excursion is measured, s.
    pub from_s: f64,
    /// max |y(t) − y(t_a)| for t ≥ t_a, rad.
    pub excursion_rad: f64,
}

/// Every move of `y` following the planned reference `r`, both sampled at `t`, in time order.
pub fn move_metrics(t: &[f64], r: &[f64], y: &[f64]) -> Vec<MoveMetrics> {
    let n = t.len().min(r.len()).min(y.len());
    if n < 2 {
        return Vec::new();
    }
    let (t, r, y) = (&t[..n], &r[..n], &y[..n]);
    step_segments(r, y[0])
        .into_iter()
        .filter_map(|s| {
            let from = if s.plateau == 0 { y[0] } else { r[s.start] };
            let target = r[s.plateau];
            let travel = target - from;
            if travel == 0.0 || travel.is_nan() {
                return None;
            }
            let err = |k: usize| (r[k] - y[k]).abs();
            let peak_tracking = (s.start..=s.plateau).map(err).fold(0.0, f64::max);
            let (t_move, t_arrival) = (t[s.start], t[s.plateau]);
            let rms_tracking = if s.plateau > s.start {
                let ise: f64 = (s.start..s.plateau)
                    .map(|k| err(k).powi(2) * (t[k + 1] - t[k]))
                    .sum();
                (ise / (t_arrival - t_move)).sqrt()
            } else {
                err(s.start)
            };
            let seg = s.start..s.end;
            let beyond = |k: usize| travel.signum() * (y[seg.start + k] - target);
            let ts = &t[seg.clone()];
            let (kmax, bmax) = (0..ts.len())
                .map(|k| (k, beyond(k)))
                .fold((0, f64::NEG_INFINITY), |a, x| if x.1 > a.1 { x } else { a });
            let overshoot = if bmax > 0.0 {
                100.0 * refine_peak(ts, &beyond, kmax).1.max(bmax) / travel.abs()
            } else {
                0.0
            };
            let plateau = &t[s.plateau..s.end];
            let dev = |k: usize| (y[s.plateau + k] - target) / travel.abs();
            let settle = settle_instant(plateau, &dev, ARRIVAL_BAND).map(|ts| ts - t_arrival);
            Some(MoveMetrics {
                t_move,
                t_arrival,
                from,
                target,
                tracking: Tracking {
                    peak_tracking_error_rad: peak_tracking,
                    rms_tracking_error_rad: rms_tracking,
                    arrival_error_rad: (y[s.plateau] - target).abs(),
                    overshoot_pct: overshoot,
                    settle_1pct_after_arrival_s: settle,
                },
            })
        })
        .collect()
}

/// The worst of `moves`; `None` without any.
pub fn worst_move(moves: &[MoveMetrics]) -> Option<WorstMove> {
    let max =
        |f: &dyn Fn(&Tracking) -> f64| moves.iter().map(|m| f(&m.tracking)).fold(0.0, f64::max);
    (!moves.is_empty()).then(|| WorstMove {
        moves: moves.len(),
        worst: Tracking {
            peak_tracking_error_rad: max(&|m| m.peak_tracking_error_rad),
            rms_tracking_error_rad: max(&|m| m.rms_tracking_error_rad),
            arrival_error_rad: max(&|m| m.arrival_error_rad),
            overshoot_pct: max(&|m| m.overshoot_pct),
            settle_1pct_after_arrival_s: moves
                .iter()
                .map(|m| m.tracking.settle_1pct_after_arrival_s)
                .try_fold(0.0_f64, |a, v| v.map(|v| a.max(v))),
        },
    })
}

/// Is `r` a hold for a tip that starts at `y0`? `unshaped`: the run carries the unshaped
/// reference (see the module docs).
pub fn is_hold(r: &[f64], y0: f64, unshaped: bool) -> bool {
    let Some(&r0) = r.first() else {
        return true;
    };
    r.iter()
        .all(|&v| (v - r0).abs() <= 1e-12 * r0.abs().max(1.0))
        && (unshaped || (r0 - y0).abs() <= HOLD_OFFSET_RAD)
}

/// The first sample where `r` leaves its first value (by more than the plateau tolerance).
pub fn first_change(r: &[f64]) -> Option<usize> {
    let r0 = *r.first()?;
    r.iter()
        .position(|&v| (v - r0).abs() > 1e-12 * r0.abs().max(1.0))
        .map(|k| k.saturating_sub(1))
}

/// The excursion of `y` from sample `from` on.
pub fn hold_metrics(t: &[f64], y: &[f64], from: usize) -> HoldMetrics {
    let from = from.min(y.len().saturating_sub(1));
    let y0 = y.get(from).copied().unwrap_or(0.0);
    HoldMetrics {
        from_s: t.get(from).copied().unwrap_or(0.0),
        excursion_rad: y[from..].iter().map(|v| (v - y0).abs()).fold(0.0, f64::max),
    }
}
