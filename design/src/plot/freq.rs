//! Frequency response and stability margins of a discrete SISO loop.
//!
//! L(z) = c (zI − A)⁻¹ b + d evaluated on the unit circle z = e^{jωT}, 0 < ω ≤ π/T. With the
//! loop closed by negative feedback (1 + L):
//! - a gain crossover ω_gc has |L(e^{jω_gc T})| = 1; the phase margin is 180° + ∠L there
//!   (wrapped to (−180°, 180°]), the smallest over all crossovers;
//! - a phase crossover ω_pc has ∠L = −180° (mod 360°); the gain margin is 1/|L| there, the
//!   smallest over all crossovers.
//!
//! Crossovers are bracketed on the frequency grid and refined by bisection on the exact response.

use super::PlotError;
use nalgebra::{Complex, DMatrix};
use serde::Serialize;
use std::f64::consts::PI;

/// A discrete single-input single-output loop transfer function in state-space form.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteLoop {
    pub a: DMatrix<f64>,
    /// n×1.
    pub b: DMatrix<f64>,
    /// 1×n.
    pub c: DMatrix<f64>,
    pub d: f64,
    /// Sampling period, s.
    pub ts: f64,
}

impl DiscreteLoop {
    /// Check the dimensions (A n×n, b n×1, c 1×n) and that T > 0 and every entry is finite.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: f64,
        ts: f64,
    ) -> Result<Self, PlotError> {
        let n = a.nrows();
        if a.ncols() != n || b.shape() != (n, 1) || c.shape() != (1, n) {
            return Err(PlotError::Loop(format!(
                "A is {:?}, b {:?}, c {:?}: expected n×n, n×1, 1×n",
                a.shape(),
                b.shape(),
                c.shape()
            )));
        }
        if !(ts > 0.0 && ts.is_finite()) {
            return Err(PlotError::Loop(format!(
                "sampling period {ts} s, expected > 0"
            )));
        }
        if !(a
            .iter()
            .chain(b.iter())
            .chain(c.iter())
            .all(|v| v.is_finite())
            && d.is_finite())
        {
            return Err(PlotError::Loop("non-finite entry in A, b, c or d".into()));
        }
        Ok(DiscreteLoop { a, b, c, d, ts })
    }

    /// L(e^{jωT}).
    pub fn eval(&self, omega: f64) -> Complex<f64> {
        let n = self.a.nrows();
        let z = Complex::from_polar(1.0, omega * self.ts);
        let m = DMatrix::from_fn(n, n, |i, j| {
            let a = Complex::new(-self.a[(i, j)], 0.0);
            if i == j { a + z } else { a }
        });
        let rhs = DMatrix::from_fn(n, 1, |i, _| Complex::new(self.b[(i, 0)], 0.0));
        let x = m.lu().solve(&rhs);
        let d = Complex::new(self.d, 0.0);
        match x {
            Some(x) => (0..n).fold(d, |acc, i| acc + x[(i, 0)] * self.c[(0, i)]),
            // A pole on the unit circle at exactly this frequency.
            None => Complex::new(f64::INFINITY, 0.0),
        }
    }

    /// Nyquist frequency π/T, rad/s.
    pub fn nyquist(&self) -> f64 {
        PI / self.ts
    }
}

/// `n` log-spaced frequencies from 10⁻⁴·π/T to π/T inclusive, rad/s.
pub fn log_grid(ts: f64, n: usize) -> Vec<f64> {
    let hi = PI / ts;
    let lo = hi * 1e-4;
    let n = n.max(2);
    (0..n)
        .map(|k| {
            if k + 1 == n {
                hi
            } else {
                lo * (hi / lo).powf(k as f64 / (n - 1) as f64)
            }
        })
        .collect()
}

/// The frequency response on a grid: magnitude (ratio and dB) and unwrapped phase (degrees,
/// starting in (−360°, 0°]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodeData {
    pub omega: Vec<f64>,
    pub mag: Vec<f64>,
    pub mag_db: Vec<f64>,
    pub phase_deg: Vec<f64>,
}

fn wrap_deg(p: f64) -> f64 {
    let w = (p + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 { 180.0 } else { w }
}

pub fn bode_data(l: &DiscreteLoop, omega: &[f64]) -> BodeData {
    let resp: Vec<Complex<f64>> = omega.iter().map(|&w| l.eval(w)).collect();
    let mut phase_deg = Vec::with_capacity(resp.len());
    for (k, r) in resp.iter().enumerate() {
        let p = r.arg().to_degrees();
        phase_deg.push(match k {
            0 if p > 0.0 => p - 360.0,
            0 => p,
            _ => phase_deg[k - 1] + wrap_deg(p - phase_deg[k - 1]),
        });
    }
    let mag: Vec<f64> = resp.iter().map(|r| r.norm()).collect();
    BodeData {
        omega: omega.to_vec(),
        mag_db: mag.iter().map(|m| 20.0 * m.log10()).collect(),
        mag,
        phase_deg,
    }
}

/// Stability margins (see the module docs); `None` where there is no crossover in (0, π/T].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Margins {
    pub gain_crossover_rad_s: Option<f64>,
    pub phase_margin_deg: Option<f64>,
    pub phase_crossover_rad_s: Option<f64>,
    /// As a factor (1/|L| at the phase crossover) and in dB.
    pub gain_margin: Option<f64>,
    pub gain_margin_db: Option<f64>,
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

/// Gain and phase margins of `l` from its response `b` on a grid (see [`bode_data`]).
pub fn margins(l: &DiscreteLoop, b: &BodeData) -> Margins {
    let w = &b.omega;
    let mut best_pm: Option<(f64, f64)> = None;
    let mut best_gm: Option<(f64, f64)> = None;
    // Phase unwrapped relative to the grid point below, valid within one grid interval.
    let phase_near = |k: usize, omega: f64| {
        let p = l.eval(omega).arg().to_degrees();
        b.phase_deg[k] + wrap_deg(p - b.phase_deg[k])
    };
    for k in 0..w.len().saturating_sub(1) {
        let (ga, gb) = (b.mag[k].ln(), b.mag[k + 1].ln());
        if ga.is_finite() && gb.is_finite() && (ga > 0.0) != (gb > 0.0) {
            let wc = bisect(w[k], w[k + 1], &|om| l.eval(om).norm().ln());
            let pm = wrap_deg(180.0 + l.eval(wc).arg().to_degrees());
            if best_pm.is_none_or(|(_, p)| pm < p) {
                best_pm = Some((wc, pm));
            }
        }
        // Phase crossovers: −180° + 360°·m for the m whose value lies in the interval.
        let (pa, pb) = (b.phase_deg[k], b.phase_deg[k + 1]);
        let (lo, hi) = (pa.min(pb), pa.max(pb));
        let m_lo = ((lo + 180.0) / 360.0).ceil() as i64;
        let m_hi = ((hi + 180.0) / 360.0).floor() as i64;
        for m in m_lo..=m_hi {
            let target = -180.0 + 360.0 * m as f64;
            if target == pa && k > 0 {
                continue; // counted at the interval below
            }
            let wp = if target == pb || (pb - target).abs() < 1e-9 {
                w[k + 1]
            } else if target == pa {
                w[k]
            } else {
                bisect(w[k], w[k + 1], &|om| phase_near(k, om) - target)
            };
            let gm = 1.0 / l.eval(wp).norm();
            if best_gm.is_none_or(|(_, g)| gm < g) {
                best_gm = Some((wp, gm));
            }
        }
    }
    Margins {
        gain_crossover_rad_s: best_pm.map(|p| p.0),
        phase_margin_deg: best_pm.map(|p| p.1),
        phase_crossover_rad_s: best_gm.map(|g| g.0),
        gain_margin: best_gm.map(|g| g.1),
        gain_margin_db: best_gm.map(|g| 20.0 * g.1.log10()),
    }
}

fn mat(m: &ctl::Mat) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

/// The LQG loop of one grid point broken at plant input `input`, the other inputs closed.
///
/// Plant x⁺ = A x + B v, y = C_m x; controller as in `ctl`'s runtime (operating point and
/// reference at zero): x̂ = F x̂⁻ + G x with F = I − K_est C_m, G = K_est C_m;
/// u = −K_c x̂ − K_z z; x̂⁻⁺ = A x̂ + B u; z⁺ = z − C_p x̂ (C_p the first c_z rows of c_c; no z
/// when k_z has no columns). In the state s = [x; x̂⁻; z] the map v → u is s⁺ = A_s s + B_s v,
/// u = C_s s with
///
/// A_s = [[A, 0, 0], [(A − B K_c) G, (A − B K_c) F, −B K_z], [−C_p G, −C_p F, I]],
/// B_s = [B; 0; 0], C_s = [−K_c G, −K_c F, −K_z].
///
/// Closing every input but `input` (v_j = u_j) and with the negative-feedback sign convention,
/// L = −e_iᵀ C_s (zI − A_s − B_s P C_s)⁻¹ B_s e_i, P = I − e_i e_iᵀ.
pub fn lqg_loop(p: &ctl::GridPoint, ts: f64, input: usize) -> Result<DiscreteLoop, PlotError> {
    let (a, b, cm, cc) = (mat(&p.a_d), mat(&p.b_d), mat(&p.c_m), mat(&p.c_c));
    let (kest, kc, kz) = (mat(&p.k_est), mat(&p.k_c), mat(&p.k_z));
    let (n, m, cz) = (a.nrows(), b.ncols(), kz.ncols());
    let dims_ok = a.ncols() == n
        && b.nrows() == n
        && cm.ncols() == n
        && kest.shape() == (n, cm.nrows())
        && kc.shape() == (m, n)
        && kz.nrows() == m
        && cc.ncols() == n
        && cc.nrows() >= cz;
    if !dims_ok || input >= m {
        return Err(PlotError::Loop(format!(
            "grid point {:?}: inconsistent dimensions or input {input} of {m}",
            p.at
        )));
    }
    let cp = cc.rows(0, cz).into_owned();
    let abk = &a - &b * &kc;
    let g = &kest * &cm;
    let f = DMatrix::identity(n, n) - &g;
    let ns = 2 * n + cz;
    let mut as_ = DMatrix::zeros(ns, ns);
    as_.view_mut((0, 0), (n, n)).copy_from(&a);
    as_.view_mut((n, 0), (n, n)).copy_from(&(&abk * &g));
    as_.view_mut((n, n), (n, n)).copy_from(&(&abk * &f));
    as_.view_mut((n, 2 * n), (n, cz)).copy_from(&(-&b * &kz));
    as_.view_mut((2 * n, 0), (cz, n)).copy_from(&(-&cp * &g));
    as_.view_mut((2 * n, n), (cz, n)).copy_from(&(-&cp * &f));
    as_.view_mut((2 * n, 2 * n), (cz, cz)).fill_with_identity();
    let mut bs = DMatrix::zeros(ns, m);
    bs.view_mut((0, 0), (n, m)).copy_from(&b);
    let mut cs = DMatrix::zeros(m, ns);
    cs.view_mut((0, 0), (m, n)).copy_from(&(-&kc * &g));
    cs.view_mut((0, n), (m, n)).copy_from(&(-&kc * &f));
    cs.view_mut((0, 2 * n), (m, cz)).copy_from(&(-&kz));
    let mut pm = DMatrix::identity(m, m);
    pm[(input, input)] = 0.0;
    let acl = &as_ + &bs * &pm * &cs;
    let bi = DMatrix::from_iterator(ns, 1, bs.column(input).iter().copied());
    let ci = DMatrix::from_iterator(1, ns, cs.row(input).iter().map(|v| -v));
    DiscreteLoop::new(acl, bi, ci, 0.0, ts)
}
