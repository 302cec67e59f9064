//! The spec grammar of the excitation shapes, and the envelope they must fit before they run.
//!
//! An excitation is refused, naming the limit, when its peak rate exceeds the joint's
//! `rate_max`, its peak acceleration the rig's `safety.accel_max` (when the context has one), or
//! when a PRBS's level changes would be rounded off by the shaper's rate limit (the change of
//! 2·AMP at `rate_max` must take at most a quarter of a bit). The range is the runner's to
//! check (the excursion start ± AMP must lie inside the reference range, `Runner`).

use super::excitation::{self, MULTISINE_MAX, prbs_orders};
use super::shape::Shape;
use super::spec::P;
use crate::error::CtlError;

/// Grid of the peak-rate check: points per period of the highest frequency.
const POINTS_PER_PERIOD: f64 = 200.0;

/// Default order of a PRBS: 127 bits a period.
pub const PRBS_DEFAULT_ORDER: u8 = 7;

/// Default number of multisine components.
pub const MULTISINE_DEFAULT_N: u8 = 20;

fn count(
    p: &P,
    name: &str,
    args: &[&str],
    lo: usize,
    hi: usize,
    usage: &str,
) -> Result<(), CtlError> {
    if (lo..=hi).contains(&args.len()) {
        Ok(())
    } else {
        Err(p.err(format!(
            "{name} takes {lo} to {hi} arguments, got {} (usage: {usage})",
            args.len()
        )))
    }
}

/// The rate and acceleration check shared by the smooth excitations.
/// An amplitude rounded down to 0.1 mrad, so that the one a message offers fits.
fn floor4(a: f64) -> f64 {
    (a * 1e4).floor() / 1e4
}

fn fits(
    p: &P,
    what: &str,
    (v, a): (f64, f64),
    vmax: f64,
    amax: Option<f64>,
    amp: f64,
) -> Result<(), CtlError> {
    if v > vmax * (1.0 + 1e-9) {
        return Err(p.err(format!(
            "{what} peaks at {v:.3} rad/s, over the joint's rate limit rate_max = {vmax} rad/s \
             (an amplitude of at most {:.4} rad fits)",
            floor4(amp * vmax / v)
        )));
    }
    if let Some(amax) = amax
        && a > amax * (1.0 + 1e-9)
    {
        return Err(p.err(format!(
            "{what} peaks at {a:.3} rad/s², over the rig's acceleration limit \
             safety.accel_max = {amax} rad/s² (an amplitude of at most {:.4} rad fits)",
            floor4(amp * amax / a)
        )));
    }
    Ok(())
}

/// Parse `name:args` of an excitation shape (`name` is one of chirp, prbs, multisine, triangle).
pub(super) fn parse(
    p: &P,
    name: &str,
    args: &[&str],
    vmax: f64,
    amax: Option<f64>,
) -> Result<Shape, CtlError> {
    match name {
        "chirp" => {
            count(p, name, args, 4, 4, "chirp:AMP,F0_HZ,F1_HZ,DURATION")?;
            let amp = p.positive("chirp amplitude", args[0])?;
            let f0 = p.positive("chirp start frequency", args[1])?;
            let f1 = p.positive("chirp end frequency", args[2])?;
            let duration = p.positive("chirp duration", args[3])?;
            if f1 <= f0 {
                return Err(p.err(format!(
                    "chirp end frequency {f1} Hz must be above its start frequency {f0} Hz"
                )));
            }
            if duration * f0 < 1.0 {
                return Err(p.err(format!(
                    "a chirp from {f0} Hz lasting {duration} s is less than one period long"
                )));
            }
            let dt = 1.0 / (POINTS_PER_PERIOD * f1);
            let pk = excitation::peaks(
                |t| excitation::chirp(amp, f0, f1, duration, t),
                duration,
                dt,
            );
            fits(p, &format!("the chirp up to {f1} Hz"), pk, vmax, amax, amp)?;
            Ok(Shape::Chirp {
                amp,
                f0,
                f1,
                duration,
            })
        }
        "prbs" => {
            count(p, name, args, 2, 3, "prbs:AMP,BIT_S[,ORDER]")?;
            let amp = p.positive("prbs amplitude", args[0])?;
            let bit = p.positive("prbs bit time", args[1])?;
            let order = match args.get(2) {
                None => PRBS_DEFAULT_ORDER,
                Some(a) => {
                    let o = p.num("prbs order", a)?;
                    match prbs_orders().find(|&n| f64::from(n) == o) {
                        Some(n) => n,
                        None => {
                            let known: Vec<String> = prbs_orders().map(|n| n.to_string()).collect();
                            return Err(p.err(format!(
                                "prbs order {o}: expected one of {} (a register of that many bits)",
                                known.join(", ")
                            )));
                        }
                    }
                }
            };
            let change = 2.0 * amp / vmax;
            if change > 0.25 * bit {
                return Err(p.err(format!(
                    "prbs of ±{amp} rad: a level change takes {change:.4} s at the joint's rate \
                     limit rate_max = {vmax} rad/s, over a quarter of the {bit} s bit (at most \
                     ±{:.4} rad fits, or bits of at least {:.4} s)",
                    floor4(0.125 * bit * vmax),
                    4.0 * change
                )));
            }
            Ok(Shape::Prbs { amp, bit, order })
        }
        "multisine" => {
            count(p, name, args, 4, 5, "multisine:AMP,F0_HZ,F1_HZ,PERIOD[,N]")?;
            let amp = p.positive("multisine amplitude", args[0])?;
            let f0 = p.positive("multisine lowest frequency", args[1])?;
            let f1 = p.positive("multisine highest frequency", args[2])?;
            let period = p.positive("multisine period", args[3])?;
            let n = match args.get(4) {
                None => MULTISINE_DEFAULT_N,
                Some(a) => {
                    let n = p.num("multisine components", a)?;
                    if !(n.fract() == 0.0 && (1.0..=MULTISINE_MAX as f64).contains(&n)) {
                        return Err(p.err(format!(
                            "multisine components {n}: expected a whole number from 1 to {MULTISINE_MAX}"
                        )));
                    }
                    n as u8
                }
            };
            if f1 <= f0 {
                return Err(p.err(format!(
                    "multisine highest frequency {f1} Hz must be above its lowest {f0} Hz"
                )));
            }
            let (h0, h1) = excitation::multisine_band(f0, f1, period);
            if h1 - h0 + 1.0 < f64::from(n) {
                return Err(p.err(format!(
                    "multisine: {n} components do not fit between {f0} and {f1} Hz at a spacing \
                     of 1/{period} s (at most {}): lengthen the period",
                    (h1 - h0 + 1.0).max(0.0)
                )));
            }
            let peak = excitation::multisine_peak(f0, f1, period, usize::from(n));
            let scale = amp / peak;
            let dt = 1.0 / (POINTS_PER_PERIOD * f1);
            let pk = excitation::peaks(
                |t| scale * excitation::multisine_unit(f0, f1, period, usize::from(n), t),
                period,
                dt,
            );
            fits(
                p,
                &format!("the multisine up to {f1} Hz"),
                pk,
                vmax,
                amax,
                amp,
            )?;
            Ok(Shape::Multisine {
                amp,
                scale,
                f0,
                f1,
                period,
                n,
            })
        }
        _ => {
            count(p, name, args, 2, 2, "triangle:AMP,RATE")?;
            let amp = p.positive("triangle amplitude", args[0])?;
            let rate = p.positive("triangle rate", args[1])?;
            // The corners reverse the velocity at once, as a step jumps: only the rate is checked.
            if rate > vmax {
                return Err(p.err(format!(
                    "triangle rate {rate} rad/s is over the joint's rate limit rate_max = {vmax} rad/s"
                )));
            }
            Ok(Shape::Triangle { amp, rate })
        }
    }
}
