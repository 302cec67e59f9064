//! comedilib's conversion functions, transcribed from its source (lib/range.c, lib/calib.c) so
//! that the double converts exactly as the real library does. `rtd`'s tests compare the two.

use crate::abi::{comedi_polynomial_t, comedi_range};

/// `comedi_to_phys`: x = min + (max − min)·data/maxdata; NaN at data = 0 or maxdata (comedilib's
/// default out-of-range behaviour, `COMEDI_OOR_NAN`).
pub fn to_phys(data: u32, rng: Option<&comedi_range>, maxdata: u32) -> f64 {
    let Some(rng) = rng else { return f64::NAN };
    if maxdata == 0 || data == 0 || data == maxdata {
        return f64::NAN;
    }
    // The operation order of lib/range.c, so that results agree to the last bit.
    f64::from(data) / f64::from(maxdata) * (rng.max - rng.min) + rng.min
}

/// `comedi_from_phys`: s = (x − min)/(max − min)·maxdata, clamped to [0, maxdata], rounded
/// half up.
pub fn from_phys(data: f64, rng: Option<&comedi_range>, maxdata: u32) -> u32 {
    let Some(rng) = rng else { return 0 };
    if maxdata == 0 {
        return 0;
    }
    let s = (data - rng.min) / (rng.max - rng.min) * f64::from(maxdata);
    if s.is_nan() || s < 0.0 {
        return 0;
    }
    if s > f64::from(maxdata) {
        return maxdata;
    }
    (s + 0.5).floor() as u32
}

/// Σₖ cₖ·(x − x₀)ᵏ for k = 0..=order, the polynomial of `comedi_to_physical` and
/// `comedi_from_physical`; NaN when the order is past the coefficient array.
pub fn poly(x: f64, p: &comedi_polynomial_t) -> f64 {
    if p.order as usize >= p.coefficients.len() {
        return f64::NAN;
    }
    let mut value = 0.0;
    let mut term = 1.0;
    for c in &p.coefficients[..=p.order as usize] {
        value += c * term;
        term *= x - p.expansion_origin;
    }
    value
}

/// `comedi_from_physical`: the polynomial rounded to nearest, ties to even (`nearbyint`), and
/// converted to `lsampl_t` WITHOUT clamping, as comedilib 0.11 does: a value below 0 wraps to a
/// code near 2³² (x86 semantics of the C cast). Callers must clamp the physical value first.
pub fn from_physical(data: f64, p: &comedi_polynomial_t) -> u32 {
    let value = poly(data, p);
    if value.is_nan() {
        return 0;
    }
    (value.round_ties_even() as i64) as u32
}
