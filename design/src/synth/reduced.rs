//! Synthesis on a reduced design model (`design synth … --reduce balanced:N`): the controller's
//! Kalman filter and feedback run on N states instead of the full model's.
//!
//! One projection (V, W) — balanced or modal truncation of (A, B, [C_m; C_c]) at the rig's
//! nominal operating point (θ = 0, nominal payload), the marginally stable part kept exactly
//! ([`crate::analysis::reduce`]) — maps the linearisation at every grid point:
//! A_r = W A V, B_r = W B, C_r = C V, x0_r = W x0. One basis for the whole schedule keeps the
//! interpolation between grid points meaningful. The process noise enters through W·G (G of the
//! full model), the weights act on the reduced C_c. The certificate the artifact carries (and
//! `rtd` recomputes) is that of its own, reduced, matrices; besides, the closed loop of the
//! reduced controller with the full sampled plant is checked at every grid point here and
//! refused if unstable.

use super::point::PlantPoint;
use super::{Design, Meta, Settings, SynthError, Synthesis, settings, synthesize_with};
use crate::analysis::Ss;
use crate::analysis::reduce::{Method, reduce};
use ctl::{Axis, Limits};
use model::linear::LinearModel;
use model::{OperatingPoint, Rig};
use nalgebra::DMatrix;

/// `METHOD:N`, e.g. `balanced:6`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reduction {
    pub method: Method,
    pub order: usize,
}

impl std::str::FromStr for Reduction {
    type Err = String;
    fn from_str(s: &str) -> Result<Reduction, String> {
        let (m, n) = s
            .split_once(':')
            .ok_or_else(|| format!("`{s}`: expected METHOD:N, e.g. balanced:6 or modal:5"))?;
        let order = n
            .parse::<usize>()
            .map_err(|_| format!("`{s}`: the order `{n}` is not a whole number"))?;
        Ok(Reduction {
            method: m.parse()?,
            order,
        })
    }
}

fn plant_ss(lin: &LinearModel) -> Ss {
    let (p, c, n) = (lin.c_m.nrows(), lin.c_c.nrows(), lin.a.nrows());
    let mut cc = DMatrix::zeros(p + c, n);
    cc.rows_mut(0, p).copy_from(&lin.c_m);
    cc.rows_mut(p, c).copy_from(&lin.c_c);
    Ss {
        a: lin.a.clone(),
        b: lin.b.clone(),
        d: DMatrix::zeros(p + c, lin.b.ncols()),
        c: cc,
    }
}

fn op_at(rig: &Rig, axes: &[Axis], at: &[f64]) -> OperatingPoint {
    let mut op = OperatingPoint {
        theta: vec![0.0; rig.n_joints()],
        payload: rig.payload,
    };
    for (a, &v) in axes.iter().zip(at) {
        match a.var {
            ctl::AxisVar::Theta1 => op.theta[0] = v,
            ctl::AxisVar::Theta2 => op.theta[1] = v,
            ctl::AxisVar::Payload => op.payload = v,
        }
    }
    op
}

fn sampled(
    lin: &LinearModel,
    v: &DMatrix<f64>,
    w: &DMatrix<f64>,
    c: usize,
    ts: f64,
    at: &str,
) -> Result<PlantPoint, SynthError> {
    let cc = &lin.c_c * v;
    PlantPoint::sampled(
        &(w * &lin.a * v),
        &(w * &lin.b),
        &lin.c_m * v,
        cc.rows(0, c).into_owned(),
        cc.rows(c, c).into_owned(),
        w * &lin.x0,
        lin.u0.clone(),
        lin.y0.clone(),
        ts,
    )
    .map_err(|e| SynthError::Numerics {
        at: at.into(),
        stage: "c2d (reduced model)",
        source: e,
    })
}

/// The schedule on the reduced model, and its closed loops with the full plant.
#[allow(clippy::too_many_arguments)]
pub fn synthesize_reduced(
    rig: &Rig,
    design: &Design,
    mut meta: Meta,
    axes: Vec<Axis>,
    limits: Limits,
    r_v: Vec<f64>,
    red: &Reduction,
    nominal: &LinearModel,
) -> Result<Synthesis, SynthError> {
    let ts = design.ts;
    let c = rig.n_joints();
    let n = nominal.a.nrows();
    let r = reduce(&plant_ss(nominal), red.order, red.method)
        .map_err(|e| SynthError::Model(format!("--reduce: {e}")))?;
    let (v, w) = (r.v.clone(), r.w.clone());
    let lin_at = |at: &[f64]| {
        model::linearize(rig, &op_at(rig, &axes, at)).map_err(|e| {
            SynthError::Model(format!(
                "{}: linearising at {}: {e}",
                rig.file.display(),
                super::label(&axes, at)
            ))
        })
    };
    // Weights and noise resolved on the full model (its velocity half), the noise then projected.
    let first: Vec<f64> = axes.iter().map(|a| a.grid[0]).collect();
    let full_first = sampled(
        &lin_at(&first)?,
        &DMatrix::identity(n, n),
        &DMatrix::identity(n, n),
        c,
        ts,
        "first point",
    )?;
    let mut st: Settings = settings(design, &full_first, Some(r_v))?;
    st.g = &w * &st.g;
    meta.states = (1..=red.order).map(|k| format!("xr{k}")).collect();
    let mut s = synthesize_with(design, meta, axes.clone(), limits, st, |at| {
        sampled(&lin_at(at)?, &v, &w, c, ts, &super::label(&axes, at))
    })?;
    // The reduced controller on the full plant, at every grid point.
    let mut worst: (f64, String) = (0.0, String::new());
    let id = DMatrix::identity(n, n);
    for pt in &s.artifact.points {
        let full = sampled(&lin_at(&pt.at)?, &id, &id, c, ts, "grid point")?;
        let dm = |m: &ctl::Mat| DMatrix::from_row_slice(m.rows, m.cols, &m.data);
        let k = crate::lti::ControllerMatrices {
            a_d: dm(&pt.a_d),
            b_d: dm(&pt.b_d),
            c_m: dm(&pt.c_m),
            c_p: dm(&pt.c_c).rows(0, c).into_owned(),
            k_est: dm(&pt.k_est),
            k_c: dm(&pt.k_c),
            k_z: dm(&pt.k_z),
        };
        let label = super::label(&axes, &pt.at);
        let cl =
            crate::lti::closed_loop_matrix(&full.a_d, &full.b_d, &full.c_m, &k).map_err(|e| {
                SynthError::Numerics {
                    at: label.clone(),
                    stage: "closed loop with the full plant",
                    source: e,
                }
            })?;
        let rho = crate::lti::spectral_radius(&cl).map_err(|e| SynthError::Numerics {
            at: label.clone(),
            stage: "closed loop with the full plant",
            source: e,
        })?;
        if rho > worst.0 {
            worst = (rho, label);
        }
    }
    if worst.0 >= 1.0 {
        return Err(SynthError::FullPlant {
            reduction: format!("{}:{}", red.method, red.order),
            n,
            at: worst.1,
            rho: worst.0,
        });
    }
    s.notes.push(format!(
        "reduced design model: {} truncation to {} of {n} states ({} kept exactly){}; with the full plant the closed loop's worst ρ over the grid points is {:.6} at {}",
        red.method,
        red.order,
        r.n_unstable,
        r.bound
            .map(|b| format!(", H∞ bound {b:.3e} at the nominal point"))
            .unwrap_or_default(),
        worst.0,
        worst.1
    ));
    Ok(s)
}
