//! Scalar reference shapes of one joint and the minimum-jerk move.

use super::excitation;
use std::f64::consts::PI;

/// One shape of a joint's reference; absolute angles in rad, rates in rad/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Keep the value the segment starts from.
    Hold,
    /// Jump to `target`.
    Step { target: f64 },
    /// Move at `rate` from the start value; with a target, at |rate| towards it, stopping there.
    Ramp { rate: f64, target: Option<f64> },
    /// start + amp·sin(2π·hz·(t − t0)).
    Sine { amp: f64, hz: f64 },
    /// start + amp for the first half period, start − amp for the second.
    Square { amp: f64, hz: f64 },
    /// Minimum-jerk move to `target` within the velocity and (optional) acceleration limits.
    Move {
        target: f64,
        vmax: f64,
        amax: Option<f64>,
    },
    /// Rest-to-rest move to `target` in exactly `duration` s along [`r2r_profile`]`(smooth)`:
    /// the first `smooth` derivatives (3 to 5) are zero at both ends.
    R2r {
        target: f64,
        duration: f64,
        smooth: u8,
    },
    /// Excitation ([`super::excitation`]): a linear sweep from `f0` to `f1` Hz over `duration`
    /// s, amplitude `amp` around the start (tapered in and out), then the start value.
    Chirp {
        amp: f64,
        f0: f64,
        f1: f64,
        duration: f64,
    },
    /// Excitation: start ± amp by the maximum-length sequence of `order`, one bit per `bit` s.
    Prbs { amp: f64, bit: f64, order: u8 },
    /// Excitation: `n` Schroeder-phased harmonics of 1/`period` log-spaced over [`f0`, `f1`] Hz,
    /// scaled by `scale` so that the peak is the amplitude asked for.
    Multisine {
        amp: f64,
        scale: f64,
        f0: f64,
        f1: f64,
        period: f64,
        n: u8,
    },
    /// Excitation: constant-rate ramps between start + amp and start − amp at `rate` rad/s.
    Triangle { amp: f64, rate: f64 },
}

/// A rest-to-rest profile s(τ), τ ∈ [0, 1], s(0) = 0, s(1) = 1, as polynomial coefficients of
/// τ⁰, τ¹, …
pub type Profile = [f64; 12];

/// The minimum-jerk quintic 10τ³ − 15τ⁴ + 6τ⁵ of `move:`.
pub const MIN_JERK: Profile = [
    0.0, 0.0, 0.0, 10.0, -15.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];

/// The septic 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷ of `r2r:` (smoothness 3, the default), zero up to the
/// third derivative at both ends, so that the model feedforward's velocity, acceleration and jerk
/// terms start and end without a jump. Peak velocity 35/16·D/T, peak acceleration
/// [`R2R_PEAK_ACCEL`]·D/T².
pub const R2R: Profile = [
    0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0, 0.0, 0.0, 0.0, 0.0,
];
/// Smoothness 4 (zero to the snap): 126τ⁵ − 420τ⁶ + 540τ⁷ − 315τ⁸ + 70τ⁹.
pub const R2R_4: Profile = [
    0.0, 0.0, 0.0, 0.0, 0.0, 126.0, -420.0, 540.0, -315.0, 70.0, 0.0, 0.0,
];
/// Smoothness 5 (zero to the fifth derivative): 462τ⁶ − 1980τ⁷ + 3465τ⁸ − 3080τ⁹ + 1386τ¹⁰ − 252τ¹¹.
pub const R2R_5: Profile = [
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 462.0, -1980.0, 3465.0, -3080.0, 1386.0, -252.0,
];

/// Peak of |s′(τ)| of [`R2R`] (at τ = ½).
pub const R2R_PEAK_VEL: f64 = 35.0 / 16.0;

/// Peak of |s″(τ)| of [`R2R`]: s″ = 420τ²(1−τ)²(1−2τ), largest at τ = ½ − √5/10.
pub const R2R_PEAK_ACCEL: f64 = 7.513_188_404_399_293;

/// The r2r profile that rests to its `smooth`-th derivative (3, 4 or 5; others: the septic).
pub fn r2r_profile(smooth: u8) -> &'static Profile {
    match smooth {
        4 => &R2R_4,
        5 => &R2R_5,
        _ => &R2R,
    }
}

/// Peaks of |s′| and |s″| of a profile over τ ∈ [0, 1] (the velocity peak at τ = ½ by symmetry,
/// the acceleration's found on a fine grid).
pub fn profile_peaks(p: &Profile) -> (f64, f64) {
    let v = profile_derivative(p, 1, 0.5).abs();
    let a = (0..=2000)
        .map(|i| profile_derivative(p, 2, f64::from(i) / 2000.0).abs())
        .fold(0.0, f64::max);
    (v, a)
}

/// The k-th derivative (k ≥ 0) of the profile `p` at τ.
pub fn profile_derivative(p: &Profile, k: usize, tau: f64) -> f64 {
    let mut acc = 0.0;
    for i in (k..p.len()).rev() {
        let mut f = 1.0;
        for j in 0..k {
            f *= (i - j) as f64;
        }
        acc = acc * tau + p[i] * f;
    }
    acc
}

/// A shape that starts at `t0` from the value `start`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub shape: Shape,
    pub t0: f64,
    pub start: f64,
    /// Duration of a move or a chirp (0 for the other shapes).
    pub duration: f64,
}

/// Duration of a minimum-jerk move over distance `d` so that the peak velocity 15d/(8T) ≤ vmax
/// and the peak acceleration 10d/(√3·T²) ≤ amax.
pub fn min_jerk_duration(d: f64, vmax: f64, amax: Option<f64>) -> f64 {
    let d = d.abs();
    let t_v = 15.0 * d / (8.0 * vmax);
    let t_a = amax.map_or(0.0, |a| (10.0 * d / (3f64.sqrt() * a)).sqrt());
    t_v.max(t_a)
}

/// Minimum-jerk position, velocity and acceleration at time τ·T into a move of length `d`:
/// s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (zero velocity and acceleration at both ends).
pub fn min_jerk(d: f64, duration: f64, t: f64) -> (f64, f64, f64) {
    if duration <= 0.0 || t >= duration {
        return (d, 0.0, 0.0);
    }
    if t <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let tau = t / duration;
    let (t2, t3) = (tau * tau, tau * tau * tau);
    let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
    let v = 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / duration;
    let a = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration * duration);
    (d * s, d * v, d * a)
}

impl Shape {
    /// How far an excitation moves from the value it starts from, either way (None for the
    /// other shapes): the runner refuses one whose excursion leaves the reference range.
    pub fn excursion(&self) -> Option<f64> {
        match *self {
            Shape::Chirp { amp, .. }
            | Shape::Prbs { amp, .. }
            | Shape::Multisine { amp, .. }
            | Shape::Triangle { amp, .. } => Some(amp),
            _ => None,
        }
    }
}

impl Segment {
    pub fn new(shape: Shape, t0: f64, start: f64) -> Segment {
        let duration = match shape {
            Shape::Move { target, vmax, amax } => min_jerk_duration(target - start, vmax, amax),
            Shape::R2r { duration, .. } | Shape::Chirp { duration, .. } => duration,
            _ => 0.0,
        };
        Segment {
            shape,
            t0,
            start,
            duration,
        }
    }

    /// The value at time t (t ≥ t0 expected; earlier times give the start value).
    pub fn value(&self, t: f64) -> f64 {
        let dt = (t - self.t0).max(0.0);
        let s = self.start;
        match self.shape {
            Shape::Hold => s,
            Shape::Step { target } => target,
            Shape::Ramp { rate, target: None } => s + rate * dt,
            Shape::Ramp {
                rate,
                target: Some(g),
            } => {
                let d = g - s;
                let run = rate.abs() * dt;
                if run >= d.abs() {
                    g
                } else {
                    s + run.copysign(d)
                }
            }
            Shape::Sine { amp, hz } => s + amp * (2.0 * PI * hz * dt).sin(),
            Shape::Square { amp, hz } => {
                let phase = (hz * dt).fract();
                if phase < 0.5 { s + amp } else { s - amp }
            }
            Shape::Move { target, .. } if dt >= self.duration => target,
            Shape::Move { target, .. } => s + min_jerk(target - s, self.duration, dt).0,
            Shape::R2r { target, .. } if dt >= self.duration => target,
            Shape::R2r {
                target,
                duration,
                smooth,
            } => s + (target - s) * profile_derivative(r2r_profile(smooth), 0, dt / duration),
            Shape::Chirp {
                amp,
                f0,
                f1,
                duration,
            } => s + excitation::chirp(amp, f0, f1, duration, dt),
            Shape::Prbs { amp, bit, order } => {
                let k = (dt / bit).floor() as u64;
                let one = excitation::prbs_bit(order, k).unwrap_or(false);
                if one { s + amp } else { s - amp }
            }
            Shape::Multisine {
                scale,
                f0,
                f1,
                period,
                n,
                ..
            } => s + scale * excitation::multisine_unit(f0, f1, period, usize::from(n), dt),
            Shape::Triangle { amp, rate } => s + excitation::triangle(amp, rate, dt),
        }
    }

    /// The derivatives r′, r″, … of the segment at time t into `out` (out[k − 1] is the k-th),
    /// one-sided at the ends of a move (zero before t0 and after the arrival), zero for a step
    /// or a square wave, whose jumps the model feedforward cannot follow.
    pub fn derivatives(&self, t: f64, out: &mut [f64]) {
        out.fill(0.0);
        let dt = t - self.t0;
        if dt < 0.0 {
            return;
        }
        let profile = |p: &Profile, d: f64, dur: f64, out: &mut [f64]| {
            if dt < dur {
                let tau = dt / dur;
                let mut scale = d;
                for (k, o) in out.iter_mut().enumerate() {
                    scale /= dur;
                    *o = scale * profile_derivative(p, k + 1, tau);
                }
            }
        };
        match self.shape {
            // Excitations are not planned motions: the feedback follows them (derivatives zero,
            // the static map alone), so the input is the closed loop's, which the fit uses.
            Shape::Hold
            | Shape::Step { .. }
            | Shape::Square { .. }
            | Shape::Chirp { .. }
            | Shape::Prbs { .. }
            | Shape::Multisine { .. }
            | Shape::Triangle { .. } => {}
            Shape::Ramp { rate, target } => {
                if let Some(o) = out.first_mut()
                    && dt < self.end_time() - self.t0
                {
                    *o = match target {
                        Some(g) => rate.abs().copysign(g - self.start),
                        None => rate,
                    };
                }
            }
            Shape::Sine { amp, hz } => {
                let w = 2.0 * PI * hz;
                let mut scale = amp;
                for (k, o) in out.iter_mut().enumerate() {
                    scale *= w;
                    *o = scale * (w * dt + (k + 1) as f64 * PI / 2.0).sin();
                }
            }
            Shape::Move { target, .. } => {
                profile(&MIN_JERK, target - self.start, self.duration, out)
            }
            Shape::R2r {
                target,
                duration,
                smooth,
            } => profile(r2r_profile(smooth), target - self.start, duration, out),
        }
    }

    /// When the segment stops changing (∞ for periodic or unbounded shapes).
    pub fn end_time(&self) -> f64 {
        match self.shape {
            Shape::Hold | Shape::Step { .. } => self.t0,
            Shape::Move { .. } | Shape::R2r { .. } | Shape::Chirp { .. } => self.t0 + self.duration,
            Shape::Ramp {
                rate,
                target: Some(g),
            } => {
                if rate == 0.0 {
                    f64::INFINITY
                } else {
                    self.t0 + (g - self.start).abs() / rate.abs()
                }
            }
            Shape::Ramp { .. }
            | Shape::Sine { .. }
            | Shape::Square { .. }
            | Shape::Prbs { .. }
            | Shape::Multisine { .. }
            | Shape::Triangle { .. } => f64::INFINITY,
        }
    }
}
