//! Clamped-free Euler–Bernoulli modes, optionally with a tip body: mass m_t, static moment S_t = Σ m r
//! (its centre of mass S_t/m_t beyond the tip along the tip tangent) and rotary inertia J_t about the tip.
//!
//! φ(x) = A[cosh γx − cos γx] + B[sinh γx − sin γx] satisfies φ(0) = φ'(0) = 0. The body's kinetic
//! energy ½[m_t ẇ² + 2S_t ẇẇ' + J_t ẇ'²] at the tip gives the tip conditions
//! EI φ''(L) = ω²(S_t φ(L) + J_t φ'(L)) and EI φ'''(L) = −ω²(m_t φ(L) + S_t φ'(L)), with
//! ω² = EI γ⁴/(ρa): a 2×2 system whose determinant is the frequency equation; with no body it is
//! cosh(γL)·cos(γL) = −1 and with a point mass only the tip-mass equation
//! [`tip_mass_frequency_equation`].
//!
//! Stability for higher modes: writing B = −A(1 − δ), φ/A = e^{−γx} + δ sinh γx − cos γx + (1 − δ) sin γx
//! where δ = O(e^{−γL}) is computed without cancellation, so no cosh − sinh difference is ever formed.

use crate::ModelError;
use crate::config::Beam;

/// A body rigidly attached at a link's tip.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TipBody {
    /// kg.
    pub mass: f64,
    /// Rotary inertia about the tip, kg·m².
    pub inertia: f64,
    /// Static moment about the tip, Σ m r along the tip tangent, kg·m (a body reaching beyond the tip,
    /// such as link 2 locked straight on link 1).
    pub static_moment: f64,
}

/// 1 + cos β cosh β + r·β (cos β sinh β − sin β cosh β) = 0, β = γL, r = m_t/(ρaL): the frequency
/// equation of a clamped-free beam carrying a tip point mass.
pub fn tip_mass_frequency_equation(beta: f64, mass_ratio: f64) -> f64 {
    let (s, c, sh, ch) = (beta.sin(), beta.cos(), beta.sinh(), beta.cosh());
    1.0 + c * ch + mass_ratio * beta * (c * sh - s * ch)
}

/// The tip body in units of the beam: m_t/(ρaL), S_t/(ρaL²), J_t/(ρaL³).
#[derive(Debug, Clone, Copy)]
struct Ratios {
    m: f64,
    s: f64,
    j: f64,
}

/// Entries of the tip-condition matrix divided by cosh β (no overflow), in the order a11 a12 a21 a22.
fn scaled_matrix(beta: f64, r: Ratios) -> [f64; 4] {
    let lm = r.m * beta;
    let ls = r.s * beta * beta;
    let lj = r.j * beta.powi(3);
    let ch = 1.0;
    let sh = beta.tanh();
    let c = beta.cos() / beta.cosh();
    let s = beta.sin() / beta.cosh();
    [
        (ch + c) - lj * (sh + s) - ls * (ch - c),
        (sh + s) - lj * (ch - c) - ls * (sh - s),
        (sh - s) + lm * (ch - c) + ls * (sh + s),
        (ch + c) + lm * (sh - s) + ls * (ch - c),
    ]
}

fn scaled_det(beta: f64, r: Ratios) -> f64 {
    let a = scaled_matrix(beta, r);
    a[0] * a[3] - a[1] * a[2]
}

/// The first `n` roots β_i = γ_i L of the frequency equation with mass ratio rm = m_t/(ρaL) and
/// inertia ratio rj = J_t/(ρaL³) (no static moment), found by scanning for sign changes and bisecting
/// to machine precision.
pub fn frequency_roots(n: usize, rm: f64, rj: f64) -> Result<Vec<f64>, ModelError> {
    frequency_roots_with_moment(n, rm, 0.0, rj)
}

/// [`frequency_roots`] for a tip body with static moment ratio rs = S_t/(ρaL²) as well.
pub fn frequency_roots_with_moment(
    n: usize,
    rm: f64,
    rs: f64,
    rj: f64,
) -> Result<Vec<f64>, ModelError> {
    let r = Ratios {
        m: rm,
        s: rs,
        j: rj,
    };
    let mut roots = Vec::with_capacity(n);
    let step = 0.005;
    let mut lo = 1e-3;
    let mut flo = scaled_det(lo, r);
    while roots.len() < n {
        let hi = lo + step;
        if hi > 200.0 {
            return Err(ModelError::Numeric(format!(
                "frequency equation: found only {} of {n} roots below βL = 200",
                roots.len()
            )));
        }
        let fhi = scaled_det(hi, r);
        if flo == 0.0 || flo.signum() != fhi.signum() {
            let (mut a, mut b, mut fa) = (lo, hi, flo);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                let fm = scaled_det(m, r);
                if fm == 0.0 {
                    a = m;
                    b = m;
                    break;
                }
                if fm.signum() == fa.signum() {
                    a = m;
                    fa = fm;
                } else {
                    b = m;
                }
            }
            roots.push(0.5 * (a + b));
        }
        lo = hi;
        flo = fhi;
    }
    Ok(roots)
}

/// The exact modes of a clamped-free beam with a tip body, normalised to the modal mass
/// ∫ρaφ² dx + m_t φ(L)² + 2S_t φ(L)φ'(L) + J_t φ'(L)² = ρaL/4 (so that, without a tip body, φ_i(L) = 1 as in the seed's
/// μ = m_l/4), with φ_i(L) > 0.
#[derive(Debug, Clone, PartialEq)]
pub struct ClampedFree {
    pub length: f64,
    pub ei: f64,
    pub rho_a: f64,
    pub tip: TipBody,
    /// γ_i, 1/m.
    pub gamma: Vec<f64>,
    /// ω_i, rad/s.
    pub omega: Vec<f64>,
    delta: Vec<f64>,
    amp: Vec<f64>,
}

impl ClampedFree {
    /// The first `n` modes of `beam` carrying `tip`.
    pub fn new(beam: &Beam, tip: TipBody, n: usize) -> Result<ClampedFree, ModelError> {
        Self::from_params(beam.length, beam.ei(), beam.rho_a(), tip, n)
    }

    /// As [`ClampedFree::new`] from the raw parameters L, EI, ρa.
    pub fn from_params(
        length: f64,
        ei: f64,
        rho_a: f64,
        tip: TipBody,
        n: usize,
    ) -> Result<ClampedFree, ModelError> {
        let m_b = rho_a * length;
        let rm = tip.mass / m_b;
        let rj = tip.inertia / (m_b * length * length);
        let rs = tip.static_moment / (m_b * length);
        let betas = frequency_roots_with_moment(n, rm, rs, rj)?;
        let mut out = ClampedFree {
            length,
            ei,
            rho_a,
            tip,
            gamma: Vec::new(),
            omega: Vec::new(),
            delta: Vec::new(),
            amp: Vec::new(),
        };
        for &beta in &betas {
            let g = beta / length;
            let a = scaled_matrix(
                beta,
                Ratios {
                    m: rm,
                    s: rs,
                    j: rj,
                },
            );
            let (lm, ls, lj) = (rm * beta, rs * beta * beta, rj * beta.powi(3));
            let (s, c, em) = (beta.sin(), beta.cos(), (-beta).exp());
            // δ = 1 + B/A from whichever row is better conditioned; numerators free of cancellation.
            let delta = if a[1].abs() >= a[3].abs() {
                let a12 = beta.sinh() + s - lj * (beta.cosh() - c) - ls * (beta.sinh() - s);
                (-em + s - c + lj * (-em + s + c) + ls * (em + s - c)) / a12
            } else {
                let a22 = beta.cosh() + c + lm * (beta.sinh() - s) + ls * (beta.cosh() - c);
                (em + c + s + lm * (-em - s + c) + ls * (em - c - s)) / a22
            };
            out.gamma.push(g);
            out.omega.push((ei / rho_a).sqrt() * g * g);
            out.delta.push(delta);
            out.amp.push(1.0);
        }
        // Normalise: 64 Gauss segments integrate φ² (at most ~2.3 waves for mode 5) to ~1e-14.
        let pts = super::quad::composite_gauss4(length, 64);
        for i in 0..betas.len() {
            let mut mass = 0.0;
            for &(x, w) in &pts {
                mass += rho_a * w * out.eval(i, x)[0].powi(2);
            }
            let t = out.eval(i, length);
            mass += tip.mass * t[0] * t[0]
                + 2.0 * tip.static_moment * t[0] * t[1]
                + tip.inertia * t[1] * t[1];
            let sign = if t[0].abs() > 1e-9 * t[1].abs() * length {
                t[0].signum()
            } else {
                t[1].signum()
            };
            out.amp[i] = sign * (0.25 * m_b / mass).sqrt();
        }
        Ok(out)
    }

    /// Number of modes.
    pub fn n(&self) -> usize {
        self.gamma.len()
    }

    /// Natural frequencies f_i = ω_i/2π, Hz.
    pub fn hz(&self) -> Vec<f64> {
        self.omega
            .iter()
            .map(|w| w / std::f64::consts::TAU)
            .collect()
    }

    /// [φ_i, φ_i', φ_i'', φ_i'''] at x.
    pub fn eval(&self, i: usize, x: f64) -> [f64; 4] {
        let g = self.gamma[i];
        let d = self.delta[i];
        let a = self.amp[i];
        let u = g * x;
        let (e, sh, ch, s, c) = ((-u).exp(), u.sinh(), u.cosh(), u.sin(), u.cos());
        let f0 = e + d * sh - c + (1.0 - d) * s;
        let f1 = -e + d * ch + s + (1.0 - d) * c;
        let f2 = e + d * sh + c - (1.0 - d) * s;
        let f3 = -e + d * ch - s - (1.0 - d) * c;
        [a * f0, a * g * f1, a * g * g * f2, a * g * g * g * f3]
    }
}
