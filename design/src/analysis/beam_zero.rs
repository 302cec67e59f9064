//! The non-minimum-phase zeros of a flexible link's tip angle in closed form (Euler–Bernoulli,
//! undamped): the reference the model's zeros converge to.
//!
//! Output y = (Lθ + w(L))/L = W(L)/L with W(x) = xθ + w(x) the total displacement, input the hub
//! torque. Zero dynamics: y ≡ 0 with the input free. The hub's moment equation only fixes the
//! input, so the beam satisfies W(0) = 0 (the hub does not translate) and, at the tip,
//! W(L) = 0, and — the tip body (a point mass, no rotary inertia) being at rest — no moment
//! W''(L) = 0 and no shear W'''(L) = m_t·s²W(L)/EI = 0. Hence neither the payload nor the hub
//! inertia move the zero. Along the real axis, EI W'''' = −ρA s² W with κ⁴ = ρA s²/EI has
//! the wavenumbers λ = a(±1 ± i), a = κ/√2, and W = Σ c_k Re/Im e^{λx}; the 4×4 determinant of
//! the four conditions vanishes at β = aL = β_k, and s_k = 2(β_k/L)²·√(EI/ρA) (with −s_k a
//! minimum-phase mirror image: the undamped zeros come in ± pairs).

/// The four conditions [W(0), W(L), W''(L), W'''(L)] on the basis
/// [e^{ax}cos ax, e^{ax}sin ax, e^{−ax}cos ax, e^{−ax}sin ax], x in units of L, the growing
/// columns scaled by e^{−β} (no overflow), as a function of β = aL.
fn det(beta: f64) -> f64 {
    use nalgebra::{Complex, Matrix4};
    let lam = [Complex::new(beta, beta), Complex::new(-beta, beta)];
    let scale = [(-beta).exp(), 1.0];
    let mut m = Matrix4::zeros();
    for (k, l) in lam.iter().enumerate() {
        // Column pair 2k, 2k+1: Re and Im of λ^p e^{λ·x}·scale.
        let at = |p: i32, x: f64| l.powi(p) * (l * x).exp() * scale[k];
        let rows = [at(0, 0.0), at(0, 1.0), at(2, 1.0), at(3, 1.0)];
        for (r, v) in rows.iter().enumerate() {
            // Derivatives of the real parts of e^{λx}: normalised by β^p so rows are O(1).
            let v = v / beta.powi(match r {
                2 => 2,
                3 => 3,
                _ => 0,
            });
            m[(r, 2 * k)] = v.re;
            m[(r, 2 * k + 1)] = v.im;
        }
    }
    m.determinant()
}

/// The first `k` real zeros s > 0 (rad/s) of the tip angle of a link of length `length` (m),
/// bending stiffness `ei` (N·m²) and mass per length `rho_a` (kg/m), ascending.
pub fn tip_zeros(length: f64, ei: f64, rho_a: f64, k: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(k);
    let step = 1e-3;
    let mut lo = 0.05;
    let mut flo = det(lo);
    while out.len() < k && lo < 60.0 {
        let hi = lo + step;
        let fhi = det(hi);
        if flo.signum() != fhi.signum() {
            let (mut a, mut b, mut fa) = (lo, hi, flo);
            for _ in 0..200 {
                let mid = 0.5 * (a + b);
                if mid <= a || mid >= b {
                    break;
                }
                let fm = det(mid);
                if fm.signum() == fa.signum() {
                    a = mid;
                    fa = fm;
                } else {
                    b = mid;
                }
            }
            let beta = 0.5 * (a + b);
            out.push(2.0 * (beta / length).powi(2) * (ei / rho_a).sqrt());
        }
        lo = hi;
        flo = fhi;
    }
    out
}
