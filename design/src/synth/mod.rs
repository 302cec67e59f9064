//! Synthesis of a gain-scheduled LQG controller and its artifact (`ctl.bin`).
//!
//! The design file ([`Design`]) gives the sampling period, the weights of §19.5, the noise, the
//! schedule axes and the limits; the plant comes from the rig model ([`synth_rig`]) or from a
//! user's state-space model ([`synth_model`]). At every grid point the plant is sampled (ZOH), the
//! LQR with integral action and the stationary Kalman filter are designed, and the reference
//! feed-forward computed; the certificate checks the closed loop at grid points and midpoints.
//! By default (`[estimator] disturbance_model = true`) the filter also estimates a constant
//! disturbance at each input ([`crate::lti::disturbance`]) and the feedback cancels it, which
//! makes the true tip offset-free; the artifact's state then ends with `d_<input>` entries.
//!
//! ```no_run
//! use design::synth::{Design, synth_rig};
//! let design = Design::load("configs/design-2dof.toml".as_ref()).unwrap();
//! let s = synth_rig("configs/rig2dof-horizontal.toml".as_ref(), &design).unwrap();
//! ctl::save("ctl.bin".as_ref(), &s.artifact).unwrap();
//! ```

pub mod design_file;
mod error;
pub mod payload;
pub mod point;
pub mod reduced;
pub mod rig;
pub mod sampling;
pub mod schedule;
pub mod source;
mod to_artifact;

pub use design_file::{Design, PerItem, ProcessNoise};
pub use error::SynthError;
pub use point::{
    FF_ORDER, FeedForward, PlantPoint, PointDesign, Settings, design_point, feed_forward,
};
pub use reduced::Reduction;
pub use rig::{synth_rig, synth_rig_reduced};
pub use schedule::{Certificate, Schedule, build_schedule, interpolate, label};
pub use source::UserModel;
pub use to_artifact::{Meta, digest, to_artifact};

use crate::lti::IntegralWeights;
use ctl::{Artifact, Axis, Limits};
use nalgebra::{Complex, DMatrix};
use std::time::{Duration, Instant};

/// A synthesised controller with the figures of its summary.
#[derive(Debug, Clone)]
pub struct Synthesis {
    pub artifact: Artifact,
    pub grid_size: usize,
    pub checked: usize,
    pub worst_at: String,
    pub worst_is_midpoint: bool,
    pub slowest_pole: Complex<f64>,
    /// Largest relative Riccati residual over the grid (LQR and Kalman).
    pub max_residual: f64,
    pub elapsed: Duration,
    /// Things the user should know (ignored settings, defaults taken).
    pub notes: Vec<String>,
}

/// Resolves the design's weights and noise to the plant's dimensions.
/// `r_v_default` is the rig's sensor noise (variances), if there is a rig.
pub fn settings(
    design: &Design,
    plant: &PlantPoint,
    r_v_default: Option<Vec<f64>>,
) -> Result<Settings, SynthError> {
    let path = design.path.as_str();
    let (n, m, p, c) = (
        plant.a_d.nrows(),
        plant.b_d.ncols(),
        plant.c_m.nrows(),
        plant.c_p.nrows(),
    );
    let weights = IntegralWeights {
        q_p: design.q_p.resolve(c, path, "weights.q_p", "joint")?,
        q_v: design.q_v.resolve(c, path, "weights.q_v", "joint")?,
        q_i: design.q_i.resolve(c, path, "weights.q_i", "joint")?,
        r: design.r.resolve(m, path, "weights.r", "input")?,
    };
    let (g, q_w) = match &design.q_w {
        ProcessNoise::Velocity(q) => {
            if n % 2 == 1 {
                return Err(SynthError::field(
                    path,
                    "noise.q_w",
                    q,
                    format!(
                        "a full {n}×{n} matrix: the model has an odd number of states, so there is no velocity half"
                    ),
                ));
            }
            let h = n / 2;
            let mut g = DMatrix::zeros(n, h);
            g.view_mut((h, 0), (h, h)).fill_with_identity();
            (g, DMatrix::identity(h, h) * *q)
        }
        ProcessNoise::Full(rows) => {
            if rows.len() != n {
                return Err(SynthError::field(
                    path,
                    "noise.q_w",
                    format!("a {}×{} matrix", rows.len(), rows.len()),
                    format!("{n}×{n} (one row per state)"),
                ));
            }
            (
                DMatrix::identity(n, n),
                DMatrix::from_fn(n, n, |i, j| rows[i][j]),
            )
        }
    };
    let r_v = match (&design.r_v, r_v_default) {
        (Some(r), _) => r.resolve(p, path, "noise.r_v", "measurement")?,
        (None, Some(v)) => v,
        (None, None) => {
            return Err(SynthError::field(
                path,
                "noise.r_v",
                "missing",
                "measurement noise variances (a scalar or one per measurement) for a user's model",
            ));
        }
    };
    let q_d = if design.disturbance_model {
        Some(design.q_d.resolve(m, path, "estimator.q_d", "input")?)
    } else {
        None
    };
    Ok(Settings {
        weights,
        integral: design.integral,
        g,
        q_w,
        r_v: DMatrix::from_diagonal(&nalgebra::DVector::from_vec(r_v)),
        q_d,
        ts: design.ts,
    })
}

/// The generic core: schedule over `axes` from `plant`, certificate, artifact.
pub fn synthesize<F>(
    design: &Design,
    meta: Meta,
    axes: Vec<Axis>,
    limits: Limits,
    r_v_default: Option<Vec<f64>>,
    plant: F,
) -> Result<Synthesis, SynthError>
where
    F: Fn(&[f64]) -> Result<PlantPoint, SynthError> + Sync,
{
    let first: Vec<f64> = axes.iter().map(|a| a.grid[0]).collect();
    let settings = settings(design, &plant(&first)?, r_v_default)?;
    synthesize_with(design, meta, axes, limits, settings, plant)
}

/// [`synthesize`] with the weights and noise already resolved (a reduced design model takes
/// them from the full one: [`reduced`]).
pub fn synthesize_with<F>(
    design: &Design,
    meta: Meta,
    axes: Vec<Axis>,
    limits: Limits,
    settings: Settings,
    plant: F,
) -> Result<Synthesis, SynthError>
where
    F: Fn(&[f64]) -> Result<PlantPoint, SynthError> + Sync,
{
    let start = Instant::now();
    let schedule = build_schedule(&axes, &settings, plant)?;
    let max_residual = schedule
        .points
        .iter()
        .map(|p| p.lqr_residual.max(p.kalman_residual))
        .fold(0.0, f64::max);
    let artifact = to_artifact(&meta, design, &schedule, limits);
    ctl::validate(&artifact)
        .map_err(|e| SynthError::Ctl(format!("the synthesised artifact does not validate: {e}")))?;
    let cert = &schedule.certificate;
    Ok(Synthesis {
        grid_size: schedule.points.len(),
        checked: cert.checked,
        worst_at: label(&axes, &cert.worst_at),
        worst_is_midpoint: cert.worst_is_midpoint,
        slowest_pole: cert.slowest_pole,
        max_residual,
        artifact,
        elapsed: start.elapsed(),
        notes: Vec::new(),
    })
}

/// Synthesis from a user's model (one grid point, no axes).
pub fn synth_model(model_path: &std::path::Path, design: &Design) -> Result<Synthesis, SynthError> {
    let model = UserModel::load(model_path)?;
    let path = model_path.display().to_string();
    let plant = model.plant(design.ts, &path)?;
    let c = plant.c_p.nrows();
    let m = plant.b_d.ncols();
    let p = plant.c_m.nrows();
    let mut notes = Vec::new();
    if model.continuous {
        notes.extend(sampling::unresolved_modes(&model.a, design.ts, &path));
    }
    if design.axes.is_some() {
        notes.push(format!(
            "{}: [schedule] ignored: a --model design has one grid point",
            design.path
        ));
    }
    let limits = rig::limits(design, m, c, p, None)?;
    if design.limits.y_min.is_none() || design.limits.y_max.is_none() {
        notes.push(format!(
            "{}: no limits.y_min/y_max: measurements are range-checked at ±{:e} only",
            design.path,
            rig::NO_Y_LIMIT
        ));
    }
    let mut controlled: Vec<ctl::Signal> = (1..=c)
        .map(|j| ctl::Signal {
            name: format!("tip{j}"),
            unit: "rad".into(),
        })
        .collect();
    controlled.extend((1..=c).map(|j| ctl::Signal {
        name: format!("dtip{j}"),
        unit: "rad/s".into(),
    }));
    let meta = Meta {
        rig: model.name.clone(),
        digest: digest(&[&model.text, &design.text]),
        rig_digest: String::new(),
        states: model.states.clone(),
        inputs: model.inputs.clone(),
        measurements: model.measurements.clone(),
        controlled,
        joint_angle_measurement: model.joint_angle_measurement.clone(),
    };
    let mut s = synthesize(
        design,
        meta,
        Vec::new(),
        limits,
        None,
        |_| Ok(plant.clone()),
    )?;
    ctl::verify::recertify(&s.artifact).map_err(|e| {
        SynthError::Ctl(format!(
            "the synthesised artifact would be refused by rtd: {e}"
        ))
    })?;
    s.notes = notes;
    Ok(s)
}
