//! Scalar reference shapes of one joint and the minimum-jerk move.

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
}

/// A shape that starts at `t0` from the value `start`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub shape: Shape,
    pub t0: f64,
    pub start: f64,
    /// Duration of a move (0 for the other shapes).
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

impl Segment {
    pub fn new(shape: Shape, t0: f64, start: f64) -> Segment {
        let duration = match shape {
            Shape::Move { target, vmax, amax } => min_jerk_duration(target - start, vmax, amax),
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
        }
    }

    /// When the segment stops changing (∞ for periodic or unbounded shapes).
    pub fn end_time(&self) -> f64 {
        match self.shape {
            Shape::Hold | Shape::Step { .. } => self.t0,
            Shape::Move { .. } => self.t0 + self.duration,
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
            Shape::Ramp { .. } | Shape::Sine { .. } | Shape::Square { .. } => f64::INFINITY,
        }
    }
}
