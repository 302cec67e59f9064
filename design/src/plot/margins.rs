//! Stability margins of a discrete SISO loop L closed by unit negative feedback (1 + L).
//!
//! An LQG loop with integral action has two poles at z = 1 (the hub integrates the rate, the
//! controller integrates the tip error): its phase starts at −180°, and reading "the" phase
//! crossover off an unwrapped phase curve picks a low-frequency crossing where |L| ≫ 1 and
//! reports a meaningless negative gain margin. The margins here are therefore defined on the
//! Nyquist curve L(e^{jωT}), 0 ≤ ω ≤ π/T, not on a phase branch:
//!
//! - **Gain margins.** The closed loop of k·L changes stability only where k·L(e^{jωT}) = −1,
//!   i.e. where the curve crosses the negative real axis at −x (Im L = 0, Re L = −x < 0), at
//!   the gain k = 1/x (Nyquist: the encirclements of −1/k change only there). With the nominal
//!   loop stable, the stable gains form the interval (k_low, k_up) around 1 between the nearest
//!   crossings: the (upper) gain margin is k_up = min{1/x > 1}, the lower gain margin k_low =
//!   max{1/x < 1} (none when the gain can be lowered to 0, as with a double integrator whose
//!   curve comes in from −∞). No phase unwrapping is involved.
//! - **Phase margin.** At each gain crossover (|L| = 1) the phase change that puts L on −1 is
//!   PM = 180° + ∠L wrapped to (−180°, 180°]; the margin is the one of smallest |PM| (positive:
//!   that much extra lag destabilises; negative: that much lead).
//! - **Disk margin** (balanced, σ = 0; Seiler, Packard, Gahinet 2020): the largest α with
//!   stability for every simultaneous gain and phase perturbation f in the disk
//!   {(1 + δ/2)/(1 − δ/2) : |δ| < α}; α = 2 / max_ω |(1 − L)/(1 + L)|. It bounds both margins at
//!   once: gains in [(2 − α)/(2 + α), (2 + α)/(2 − α)] and phases within ±2·atan(α/2).
//!
//! Whether the nominal closed loop is stable is read from the eigenvalues of A − b(1 + d)⁻¹c
//! (exact, from the state space), not inferred by counting encirclements on a grid; margins of
//! an unstable loop are reported as computed but flagged. Crossings are bracketed on the
//! frequency grid, which is refined wherever the response turns by more than 15° or changes
//! by more than a factor 1.5 between two points (lightly damped modes), then found by
//! bisection on the exact response.

use super::freq::{BodeData, DiscreteLoop, wrap_deg};
use super::poles::poles;
use nalgebra::Complex;
use serde::Serialize;

/// Stability margins (see the module docs); `None` where there is no such crossing.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Margins {
    /// The nominal closed loop is stable (every eigenvalue strictly inside the unit circle).
    pub closed_loop_stable: bool,
    pub gain_crossover_rad_s: Option<f64>,
    pub phase_margin_deg: Option<f64>,
    /// Where the gain margin is attained (crossing of the negative real axis), rad/s.
    pub phase_crossover_rad_s: Option<f64>,
    /// Upper gain margin as a factor (> 1 for a stable loop) and in dB.
    pub gain_margin: Option<f64>,
    pub gain_margin_db: Option<f64>,
    /// Lower gain margin (a factor < 1: the gain may drop that far), where it is attained.
    pub lower_phase_crossover_rad_s: Option<f64>,
    pub lower_gain_margin: Option<f64>,
    pub lower_gain_margin_db: Option<f64>,
    /// Balanced disk margin α and the frequency of the worst point; `None` if the loop is
    /// unstable.
    pub disk_margin: Option<f64>,
    pub disk_margin_rad_s: Option<f64>,
    /// The gain and phase variations the disk guarantees: ±dB (`None` when α ≥ 2, unbounded)
    /// and ±degrees.
    pub disk_gain_margin_db: Option<f64>,
    pub disk_phase_margin_deg: Option<f64>,
}

/// Bisection of a sign change of `f` on [lo, hi] (f(lo)·f(hi) ≤ 0), in log frequency.
fn bisect(mut lo: f64, mut hi: f64, f: &dyn Fn(f64) -> f64) -> f64 {
    let flo = f(lo);
    for _ in 0..100 {
        let mid = (lo * hi).sqrt();
        if mid <= lo || mid >= hi || (hi - lo) <= 1e-14 * hi {
            break;
        }
        if (f(mid) > 0.0) == (flo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

/// The response on the grid, with points added (halving, up to 2⁸ per interval) where it turns
/// by more than 15° or changes magnitude by more than 1.5×.
fn refined(l: &DiscreteLoop, omega: &[f64]) -> Vec<(f64, Complex<f64>)> {
    fn fill(
        l: &DiscreteLoop,
        a: (f64, Complex<f64>),
        b: (f64, Complex<f64>),
        depth: u32,
        out: &mut Vec<(f64, Complex<f64>)>,
    ) {
        let turn = wrap_deg((b.1.arg() - a.1.arg()).to_degrees()).abs();
        let ratio = (b.1.norm() / a.1.norm()).ln().abs();
        if depth < 8 && (turn > 15.0 || ratio > 1.5f64.ln()) && a.1.is_finite() && b.1.is_finite() {
            let wm = (a.0 * b.0).sqrt();
            let m = (wm, l.eval(wm));
            fill(l, a, m, depth + 1, out);
            fill(l, m, b, depth + 1, out);
        } else {
            out.push(b);
        }
    }
    let mut out = Vec::with_capacity(omega.len() * 2);
    let mut prev: Option<(f64, Complex<f64>)> = None;
    for &w in omega {
        let cur = (w, l.eval(w));
        match prev {
            None => out.push(cur),
            Some(p) => fill(l, p, cur, 0, &mut out),
        }
        prev = Some(cur);
    }
    out
}

/// Is the closed loop of `l` under unit negative feedback stable?
pub fn closed_loop_stable(l: &DiscreteLoop) -> bool {
    if (1.0 + l.d).abs() < 1e-300 {
        return false;
    }
    let acl = &l.a - &l.b * &l.c / (1.0 + l.d);
    poles(&acl).iter().all(|p| p.norm() < 1.0)
}

/// The margins of `l` (see the module docs), its response `b` giving the frequency grid.
pub fn margins(l: &DiscreteLoop, b: &BodeData) -> Margins {
    let pts = refined(l, &b.omega);
    let stable = closed_loop_stable(l);

    // Gain crossovers: the phase margin of smallest magnitude.
    let mut pm: Option<(f64, f64)> = None;
    // Crossings of the negative real axis as (ω, x = −Re L).
    let mut cross: Vec<(f64, f64)> = Vec::new();
    let dc = l.eval(0.0);
    if dc.is_finite() && dc.re < 0.0 {
        cross.push((0.0, -dc.re));
    }
    for w in pts.windows(2) {
        let ((wa, la), (wb, lb)) = (w[0], w[1]);
        if !(la.is_finite() && lb.is_finite()) {
            continue;
        }
        let (ga, gb) = (la.norm().ln(), lb.norm().ln());
        if (ga > 0.0) != (gb > 0.0) {
            let wc = bisect(wa, wb, &|om| l.eval(om).norm().ln());
            let p = wrap_deg(180.0 + l.eval(wc).arg().to_degrees());
            if pm.is_none_or(|(_, q)| p.abs() < q.abs()) {
                pm = Some((wc, p));
            }
        }
        if (la.im > 0.0) != (lb.im > 0.0) && (la.re < 0.0 || lb.re < 0.0) {
            let wp = bisect(wa, wb, &|om| l.eval(om).im);
            let lp = l.eval(wp);
            if lp.re < 0.0 && lp.im.abs() <= 1e-6 * lp.norm() {
                cross.push((wp, -lp.re));
            }
        }
    }
    let ny = l.eval(l.nyquist());
    if ny.is_finite() && ny.re < 0.0 {
        cross.push((l.nyquist(), -ny.re));
    }
    let mut upper: Option<(f64, f64)> = None;
    let mut lower: Option<(f64, f64)> = None;
    for &(w, x) in &cross {
        let k = 1.0 / x;
        if k >= 1.0 && upper.is_none_or(|(_, u)| k < u) {
            upper = Some((w, k));
        }
        if k < 1.0 && lower.is_none_or(|(_, u)| k > u) {
            lower = Some((w, k));
        }
    }

    // Disk margin: the peak of |(1 − L)/(1 + L)|, refined by golden section around the largest
    // sample.
    let f = |om: f64| {
        let v = l.eval(om);
        ((1.0 - v) / (1.0 + v)).norm()
    };
    let disk = stable
        .then(|| {
            let k = (0..pts.len()).max_by(|&i, &j| {
                let (a, b) = (f(pts[i].0), f(pts[j].0));
                a.total_cmp(&b)
            })?;
            let lo = pts[k.saturating_sub(1)].0;
            let hi = pts[(k + 1).min(pts.len() - 1)].0;
            let (w, peak) = golden_max(lo, hi, &f);
            let (w, peak) = if f(pts[k].0) > peak {
                (pts[k].0, f(pts[k].0))
            } else {
                (w, peak)
            };
            Some((w, 2.0 / peak))
        })
        .flatten();

    Margins {
        closed_loop_stable: stable,
        gain_crossover_rad_s: pm.map(|p| p.0),
        phase_margin_deg: pm.map(|p| p.1),
        phase_crossover_rad_s: upper.map(|g| g.0),
        gain_margin: upper.map(|g| g.1),
        gain_margin_db: upper.map(|g| 20.0 * g.1.log10()),
        lower_phase_crossover_rad_s: lower.map(|g| g.0),
        lower_gain_margin: lower.map(|g| g.1),
        lower_gain_margin_db: lower.map(|g| 20.0 * g.1.log10()),
        disk_margin: disk.map(|d| d.1),
        disk_margin_rad_s: disk.map(|d| d.0),
        disk_gain_margin_db: disk
            .and_then(|(_, a)| (a < 2.0).then(|| 20.0 * ((2.0 + a) / (2.0 - a)).log10())),
        disk_phase_margin_deg: disk.map(|(_, a)| 2.0 * (a / 2.0).atan().to_degrees()),
    }
}

/// Maximum of `f` on [lo, hi] by golden-section search in log frequency: (argmax, max).
fn golden_max(lo: f64, hi: f64, f: &dyn Fn(f64) -> f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo.max(1e-300).ln(), hi.ln());
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c.exp()), f(d.exp()));
    for _ in 0..80 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c.exp());
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d.exp());
        }
    }
    let w = (0.5 * (a + b)).exp();
    (w, f(w))
}
