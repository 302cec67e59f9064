//! The closed loop of plant, stationary Kalman filter, state feedback and integrator, exactly as
//! the runtime executes it, in deviation coordinates around the operating point and with a
//! constant reference (which only shifts the equilibrium, not the dynamics):
//!
//! ```text
//! plant:       x⁺ = A x + B u,                 y = C_m x
//! data update: x̂f = x̂ + L (y − Ĉ_m x̂)         (L = k_est)
//! feedback:    u  = −K_c x̂f − K_z z
//! integrator:  z⁺ = z − Ĉ_p x̂f
//! time update: x̂⁺ = Â x̂f + B̂ u
//! ```
//!
//! (A, B, C_m) is the plant (n states); the hatted matrices and the gains are the controller's
//! (n̂ ≥ n states with a disturbance model). With F = I − L Ĉ_m the state [x; x̂; z] evolves by
//!
//! ```text
//! [ A − B K_c L C_m        −B K_c F           −B K_z      ]
//! [ (Â − B̂ K_c) L C_m      (Â − B̂ K_c) F      −B̂ K_z      ]
//! [ −Ĉ_p L C_m             −Ĉ_p F              I          ]
//! ```
//!
//! `design` certifies its schedules with these functions and `rtd` re-certifies what it loads with
//! them: one implementation, so a declared ρ and a recomputed one agree to the last bit.

use nalgebra::{DMatrix, Schur};

/// What the runtime holds at one scheduling point.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerMatrices {
    pub a_d: DMatrix<f64>,
    pub b_d: DMatrix<f64>,
    pub c_m: DMatrix<f64>,
    /// Controlled positions (the first c rows of c_c).
    pub c_p: DMatrix<f64>,
    pub k_est: DMatrix<f64>,
    pub k_c: DMatrix<f64>,
    /// m×c_z; zero columns without integral action.
    pub k_z: DMatrix<f64>,
}

/// The (n + n̂ + c_z)-square closed-loop matrix of the plant (a, b, c_m) under controller `k`.
/// The dimensions must agree (callers check them: `design::lti::closed_loop_matrix`, or
/// `crate::validate` for an artifact).
pub fn assemble(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c_m: &DMatrix<f64>,
    k: &ControllerMatrices,
) -> DMatrix<f64> {
    let n = a.nrows();
    let nh = k.a_d.nrows();
    let cz = k.k_z.ncols();
    let f = DMatrix::<f64>::identity(nh, nh) - &k.k_est * &k.c_m;
    let lc = &k.k_est * c_m;
    let a_hat = &k.a_d - &k.b_d * &k.k_c;
    let mut cl = DMatrix::zeros(n + nh + cz, n + nh + cz);
    let bk = b * &k.k_c;
    cl.view_mut((0, 0), (n, n)).copy_from(&(a - &bk * &lc));
    cl.view_mut((0, n), (n, nh)).copy_from(&(-&bk * &f));
    cl.view_mut((n, 0), (nh, n)).copy_from(&(&a_hat * &lc));
    cl.view_mut((n, n), (nh, nh)).copy_from(&(&a_hat * &f));
    if cz > 0 {
        let z = n + nh;
        cl.view_mut((0, z), (n, cz)).copy_from(&(-(b * &k.k_z)));
        cl.view_mut((n, z), (nh, cz))
            .copy_from(&(-(&k.b_d * &k.k_z)));
        cl.view_mut((z, 0), (cz, n)).copy_from(&(-(&k.c_p * &lc)));
        cl.view_mut((z, n), (cz, nh)).copy_from(&(-(&k.c_p * &f)));
        cl.view_mut((z, z), (cz, cz)).fill_with_identity();
    }
    cl
}

/// The eigenvalues of a square matrix through nalgebra's real Schur form; None when the
/// iteration does not converge.
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<nalgebra::Complex<f64>>> {
    let n = m.nrows();
    if n == 0 {
        return Some(Vec::new());
    }
    let schur = Schur::try_new(m.clone(), f64::EPSILON, 200 * n.max(10))?;
    Some(schur.complex_eigenvalues().iter().copied().collect())
}

/// ρ(M) = max |λᵢ(M)|; None when the eigenvalues do not converge.
pub fn spectral_radius(m: &DMatrix<f64>) -> Option<f64> {
    Some(eigenvalues(m)?.iter().map(|p| p.norm()).fold(0.0, f64::max))
}
