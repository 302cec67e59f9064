//! Excitation signals for identification: a linear chirp over a band, a maximum-length PRBS, a
//! Schroeder-phased multisine and a triangle of slow constant-rate ramps.
//!
//! They are references of the closed loop: the controller stays on (the rig is flexible and its
//! joints drift open loop), the excitation moves the joint through the band of the modes, and the
//! logged input and outputs are what `design identify` fits. Each is bounded by its amplitude
//! around the value it starts from, and its peak rate and acceleration are computed at parse time
//! ([`peaks`]) so that the parser refuses one the rig's limits would distort.
//!
//! Every evaluation is allocation-free and bounded in time (the PRBS bit k comes from x^k mod
//! p(x) over GF(2) by square-and-multiply, not by running the register k times).

use std::f64::consts::PI;

/// Orders of the PRBS register and the primitive polynomial of each (bit i of the mask is the
/// coefficient of x^i, the leading x^n implied): period 2^n − 1 bits.
const PRBS_TAPS: [(u8, u32); 8] = [
    (4, 0b0011),           // x⁴ + x + 1
    (5, 0b0_0101),         // x⁵ + x² + 1
    (6, 0b00_0011),        // x⁶ + x + 1
    (7, 0b000_0011),       // x⁷ + x + 1
    (8, 0b0001_1101),      // x⁸ + x⁴ + x³ + x² + 1
    (9, 0b0_0001_0001),    // x⁹ + x⁴ + 1
    (10, 0b00_0000_1001),  // x¹⁰ + x³ + 1
    (11, 0b000_0000_0101), // x¹¹ + x² + 1
];

/// The PRBS orders [`prbs_bit`] knows.
pub fn prbs_orders() -> impl Iterator<Item = u8> {
    PRBS_TAPS.iter().map(|&(n, _)| n)
}

/// Period in bits of the PRBS of `order` (2^order − 1).
pub fn prbs_period(order: u8) -> u64 {
    (1u64 << order) - 1
}

/// a·b mod p(x) over GF(2), polynomials of degree < n as bit masks; `taps` is p(x) − x^n.
fn mulmod(a: u32, b: u32, n: u8, taps: u32) -> u32 {
    let (mut acc, mut a) = (0u32, a);
    let top = 1u32 << n;
    for i in 0..n {
        if b >> i & 1 == 1 {
            acc ^= a;
        }
        a <<= 1;
        if a & top != 0 {
            a ^= top | taps;
        }
    }
    acc
}

/// Bit k (0 or 1) of the maximum-length sequence s with s_{k+n} = Σ c_i s_{k+i} (the
/// coefficients of p(x)) and s_0 … s_{n−1} = 1, 0, …, 0: s_k is the constant coefficient of
/// x^k mod p(x). None for an order not in the table.
pub fn prbs_bit(order: u8, k: u64) -> Option<bool> {
    let &(n, taps) = PRBS_TAPS.iter().find(|&&(n, _)| n == order)?;
    let k = k % prbs_period(n);
    let (mut result, mut base, mut e) = (1u32, 0b10u32, k);
    while e > 0 {
        if e & 1 == 1 {
            result = mulmod(result, base, n, taps);
        }
        base = mulmod(base, base, n, taps);
        e >>= 1;
    }
    Some(result & 1 == 1)
}

/// Fraction of the chirp's length over which its amplitude fades in and out (a raised cosine),
/// so that the reference starts and ends at rest instead of with a jump in velocity.
pub const CHIRP_TAPER: f64 = 0.05;

/// start + amp·w(τ)·sin(2π(f0·t + (f1 − f0)t²/(2T))), τ = t/T, w the [`CHIRP_TAPER`] window;
/// 0 (the start value) outside [0, T].
pub fn chirp(amp: f64, f0: f64, f1: f64, duration: f64, t: f64) -> f64 {
    if !(0.0..duration).contains(&t) {
        return 0.0;
    }
    let tau = t / duration;
    let edge = tau.min(1.0 - tau) / CHIRP_TAPER;
    let w = if edge >= 1.0 {
        1.0
    } else {
        0.5 * (1.0 - (PI * edge).cos())
    };
    let phase = 2.0 * PI * (f0 * t + 0.5 * (f1 - f0) * t * t / duration);
    amp * w * phase.sin()
}

/// The harmonic index of component k of n after `prev` (component k − 1's): log-spaced between
/// h0 and h1, at least one above the one before, so no frequency repeats.
fn next_harmonic(k: usize, n: usize, h0: f64, h1: f64, prev: f64) -> f64 {
    let x = if n > 1 {
        k as f64 / (n - 1) as f64
    } else {
        0.0
    };
    let want = (h0 * (h1 / h0).powf(x)).round();
    if k == 0 { want } else { want.max(prev + 1.0) }
}

/// The lowest and highest harmonic of 1/`period` in the band [f0, f1].
pub fn multisine_band(f0: f64, f1: f64, period: f64) -> (f64, f64) {
    ((f0 * period).round().max(1.0), (f1 * period).round())
}

/// Most components of a multisine.
pub const MULTISINE_MAX: usize = 64;

/// The frequencies (Hz) of a multisine's components: `n` harmonics of 1/`period`, log-spaced
/// from `f0` to `f1`, into `out` (the first `n` entries); returns how many were written.
pub fn multisine_frequencies(f0: f64, f1: f64, period: f64, n: usize, out: &mut [f64]) -> usize {
    let (h0, h1) = multisine_band(f0, f1, period);
    let n = n.min(out.len());
    let mut h = 0.0;
    for (k, o) in out.iter_mut().enumerate().take(n) {
        h = next_harmonic(k, n, h0, h1, h);
        *o = h / period;
    }
    n
}

/// The unscaled multisine Σ_k sin(2π f_k t + φ_k), Schroeder phases φ_k = −πk(k+1)/n (a low
/// crest factor); components as [`multisine_frequencies`]. Allocation-free.
pub fn multisine_unit(f0: f64, f1: f64, period: f64, n: usize, t: f64) -> f64 {
    let (h0, h1) = multisine_band(f0, f1, period);
    let n = n.min(MULTISINE_MAX);
    // The phase of t within the period keeps the argument small over a long run.
    let tp = t.rem_euclid(period);
    let (mut h, mut sum) = (0.0, 0.0);
    for k in 0..n {
        h = next_harmonic(k, n, h0, h1, h);
        let phi = -PI * (k * (k + 1)) as f64 / n as f64;
        sum += (2.0 * PI * h * tp / period + phi).sin();
    }
    sum
}

/// The peak of |[`multisine_unit`]| over one period, on a grid of 40 points per period of the
/// highest component: the scale that makes a multisine's peak its amplitude.
pub fn multisine_peak(f0: f64, f1: f64, period: f64, n: usize) -> f64 {
    let mut top = [0.0; MULTISINE_MAX];
    let m = multisine_frequencies(f0, f1, period, n.min(MULTISINE_MAX), &mut top);
    let fmax = top[..m].iter().copied().fold(0.0, f64::max);
    let points = ((40.0 * fmax * period).ceil() as usize).clamp(100, 2_000_000);
    (0..points)
        .map(|i| multisine_unit(f0, f1, period, n, period * i as f64 / points as f64).abs())
        .fold(0.0, f64::max)
}

/// A triangle around the start: up at `rate` to +amp, down to −amp, back, … (starting upwards
/// from 0; a period of 4·amp/rate).
pub fn triangle(amp: f64, rate: f64, t: f64) -> f64 {
    let quarter = amp / rate;
    let p = (t / quarter).rem_euclid(4.0);
    let v = if p < 1.0 {
        p
    } else if p < 3.0 {
        2.0 - p
    } else {
        p - 4.0
    };
    amp * v
}

/// The peak |r′| and |r″| of an excitation r(t) over [0, duration], by central differences on a
/// grid of `dt` s: what the parser checks against the rig's rate and acceleration limits.
pub fn peaks(r: impl Fn(f64) -> f64, duration: f64, dt: f64) -> (f64, f64) {
    let steps = ((duration / dt).ceil() as usize).min(4_000_000);
    let (mut v, mut a) = (0.0f64, 0.0f64);
    for i in 1..steps {
        let t = i as f64 * dt;
        let (rm, r0, rp) = (r(t - dt), r(t), r(t + dt));
        v = v.max(((rp - rm) / (2.0 * dt)).abs());
        a = a.max(((rp - 2.0 * r0 + rm) / (dt * dt)).abs());
    }
    (v, a)
}
