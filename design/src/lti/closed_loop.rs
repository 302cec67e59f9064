//! The closed loop of plant, stationary Kalman filter, state feedback and integrator, exactly as
//! the runtime (`ctl`) executes it, in deviation coordinates around the operating point and with
//! a constant reference (which only shifts the equilibrium, not the dynamics):
//!
//! ```text
//! plant:       x⁺ = A x + B u,                 y = C_m x
//! data update: x̂f = x̂ + L (y − Ĉ_m x̂)         (L = k_est)
//! feedback:    u  = −K_c x̂f − K_z z
//! integrator:  z⁺ = z − Ĉ_p x̂f
//! time update: x̂⁺ = Â x̂f + B̂ u
//! ```
//!
//! (A, B, C_m) is the plant at the point (n states); the hatted matrices and the gains are the
//! controller's (n̂ states, n̂ ≥ n with a disturbance model, see [`super::disturbance`]), which
//! between grid points the runtime interpolates. With F = I − L Ĉ_m (n̂×n̂) the state
//! [x; x̂; z] (n + n̂ + c_z) evolves by
//!
//! ```text
//! [ A − B K_c L C_m        −B K_c F           −B K_z      ]
//! [ (Â − B̂ K_c) L C_m      (Â − B̂ K_c) F      −B̂ K_z      ]
//! [ −Ĉ_p L C_m             −Ĉ_p F              I          ]
//! ```

use super::{LtiError, check};
use nalgebra::DMatrix;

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
/// The plant's n and the controller's n̂ (rows of `k.a_d`) may differ; inputs and
/// measurements must agree.
pub fn closed_loop_matrix(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c_m: &DMatrix<f64>,
    k: &ControllerMatrices,
) -> Result<DMatrix<f64>, LtiError> {
    let (n, m, p) = (a.nrows(), b.ncols(), c_m.nrows());
    let nh = k.a_d.nrows();
    let cz = k.k_z.ncols();
    check(a, "plant A", n, n)?;
    check(b, "plant B", n, m)?;
    check(c_m, "plant C_m", p, n)?;
    check(&k.a_d, "controller a_d", nh, nh)?;
    check(&k.b_d, "controller b_d", nh, m)?;
    check(&k.c_m, "controller c_m", p, nh)?;
    check(&k.k_est, "k_est", nh, p)?;
    check(&k.k_c, "k_c", m, nh)?;
    check(&k.k_z, "k_z", m, cz)?;
    if cz > 0 {
        check(&k.c_p, "controller c_p", cz, nh)?;
    }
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
    Ok(cl)
}
