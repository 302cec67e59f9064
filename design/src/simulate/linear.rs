//! The closed loop on the controller's own linear model at one grid point, without noise,
//! quantisation or saturation of the plant: the case whose trajectory the linear closed-loop
//! matrix A_cl ([`crate::lti::closed_loop::closed_loop_matrix`]) predicts exactly.
//!
//! ```text
//! plant       x_{k+1} = x0 + a_d·(x_k − x0) + b_d·(u_k − u0),   y_k = y0 + c_m·(x_k − x0)
//! controller  ctl::Controller::step(y_k, r) with r = c_p·x0 held constant
//! ```
//!
//! The controller is started with [`ctl::Controller::init_state`] at a given prediction and
//! integral state, so the whole state [x − x0; x̂ − x0; z] starts where the caller says.

use super::SimError;
use ctl::{Artifact, Controller, GridPoint};

/// The trajectory of a linear closed-loop run: one row per sample k = 0…N (before the step of
/// sample k), each [x − x0; x̂(k|k−1) − x0; z] (2n + c_z).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSim {
    pub states: Vec<Vec<f64>>,
    /// The voltages the controller applied, one row per sample.
    pub u: Vec<Vec<f64>>,
}

fn matvec(m: &ctl::Mat, x: &[f64]) -> Vec<f64> {
    (0..m.rows)
        .map(|r| (0..m.cols).map(|c| m.get(r, c) * x[c]).sum())
        .collect()
}

/// Runs `steps` samples of the linear plant of grid point `point` under the controller of `art`
/// scheduled at that point (payload axes set to the point's value; θ axes follow the measured
/// joint angle, so for an exact match use a payload-only schedule or stay at a θ grid value).
///
/// `dx0`: initial plant deviation x − x0 (n); `dxhat0`: initial prediction deviation (n);
/// `z0`: initial integral state (c_z).
pub fn simulate_linear(
    art: &Artifact,
    point: usize,
    dx0: &[f64],
    dxhat0: &[f64],
    z0: &[f64],
    steps: usize,
) -> Result<LinearSim, SimError> {
    let bad = |what: String| SimError::Mismatch {
        rig: art.provenance.rig.clone(),
        what,
    };
    let pt: &GridPoint = art
        .points
        .get(point)
        .ok_or_else(|| bad(format!("grid point {point} of {}", art.points.len())))?;
    let n = pt.a_d.rows;
    if dx0.len() != n || dxhat0.len() != n {
        return Err(bad(format!(
            "initial states of length {} and {}, expected {n}",
            dx0.len(),
            dxhat0.len()
        )));
    }
    let mut ctl = Controller::new(art)?;
    for (ax, &v) in art.axes.iter().zip(&pt.at) {
        if ax.var == ctl::AxisVar::Payload {
            ctl.set_payload(v).map_err(|f| bad(format!("{f:?}")))?;
        }
    }
    let xhat: Vec<f64> = pt.x0.iter().zip(dxhat0).map(|(a, b)| a + b).collect();
    ctl.init_state(&xhat, z0)
        .map_err(|f| bad(format!("{f:?}")))?;
    let c = art.joint_angle_measurement.len();
    let r: Vec<f64> = (0..c)
        .map(|j| (0..n).map(|k| pt.c_c.get(j, k) * pt.x0[k]).sum())
        .collect();

    let mut dx = dx0.to_vec();
    let mut y = vec![0.0; pt.c_m.rows];
    let mut u = vec![0.0; pt.b_d.cols];
    let mut out = LinearSim {
        states: Vec::with_capacity(steps + 1),
        u: Vec::with_capacity(steps),
    };
    for k in 0..=steps {
        let row: Vec<f64> = dx
            .iter()
            .copied()
            .chain(ctl.prediction().iter().zip(&pt.x0).map(|(a, b)| a - b))
            .chain(ctl.integral_next().iter().copied())
            .collect();
        out.states.push(row);
        if k == steps {
            break;
        }
        for (yi, (y0, cx)) in y.iter_mut().zip(pt.y0.iter().zip(matvec(&pt.c_m, &dx))) {
            *yi = y0 + cx;
        }
        ctl.step(&y, &r, &mut u)
            .map_err(|f| bad(format!("controller fault at sample {k}: {f:?}")))?;
        let du: Vec<f64> = u.iter().zip(&pt.u0).map(|(a, b)| a - b).collect();
        let ax = matvec(&pt.a_d, &dx);
        let bu = matvec(&pt.b_d, &du);
        for (d, (a, b)) in dx.iter_mut().zip(ax.iter().zip(&bu)) {
            *d = a + b;
        }
        out.u.push(u.clone());
    }
    Ok(out)
}
