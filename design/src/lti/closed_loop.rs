//! The closed loop of plant, stationary Kalman filter, state feedback and integrator, exactly as
//! the runtime (`ctl`) executes it: the assembly is `ctl::verify::closed_loop` (one
//! implementation for the design's certificate and the daemon's re-certification); this adds the
//! dimension checks with the design tool's error type.

use super::{LtiError, check};
pub use ctl::verify::ControllerMatrices;
use nalgebra::DMatrix;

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
    Ok(ctl::verify::closed_loop::assemble(a, b, c_m, k))
}
