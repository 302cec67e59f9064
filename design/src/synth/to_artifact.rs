//! From a certified schedule to `ctl::Artifact`.

use super::{Design, Schedule};
use ctl::{Artifact, GridPoint, Limits, Mat, Provenance, Signal};
use nalgebra::{DMatrix, DVector};

/// What the artifact says it was designed for.
#[derive(Debug, Clone, PartialEq)]
pub struct Meta {
    pub rig: String,
    pub digest: String,
    /// `model::Rig::physics_digest` of the rig; empty for a user's model.
    pub rig_digest: String,
    pub states: Vec<String>,
    pub inputs: Vec<Signal>,
    pub measurements: Vec<Signal>,
    /// Tip angles then their rates.
    pub controlled: Vec<Signal>,
    pub joint_angle_measurement: Vec<usize>,
}

/// FNV-1a 64 over the texts (each followed by a 0 byte), hex.
pub fn digest(texts: &[&str]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for t in texts {
        for &b in t.as_bytes().iter().chain(&[0u8]) {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

fn mat(m: &DMatrix<f64>) -> Mat {
    Mat {
        rows: m.nrows(),
        cols: m.ncols(),
        data: (0..m.nrows())
            .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
            .collect(),
    }
}

fn vec(v: &DVector<f64>) -> Vec<f64> {
    v.iter().copied().collect()
}

/// The controller's state names: the plant's, then `d_<input>` for each input disturbance
/// (volts at the input) when the estimator has them.
pub fn state_names(meta: &Meta, n_d: usize) -> Vec<String> {
    let mut states = meta.states.clone();
    if n_d > 0 {
        states.extend(meta.inputs.iter().map(|i| format!("d_{}", i.name)));
    }
    states
}

/// Fills every field of the artifact from the schedule.
pub fn to_artifact(meta: &Meta, design: &Design, s: &Schedule, limits: Limits) -> Artifact {
    let points = s
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            // Row-major position of point i.
            let mut rem = i;
            let mut at = vec![0.0; s.axes.len()];
            for k in (0..s.axes.len()).rev() {
                let len = s.axes[k].grid.len();
                at[k] = s.axes[k].grid[rem % len];
                rem /= len;
            }
            // The controller's model: the plant with its disturbance states, if any.
            let model = p.model();
            let mut c_c = DMatrix::zeros(2 * model.c_p.nrows(), model.c_p.ncols());
            c_c.rows_mut(0, model.c_p.nrows()).copy_from(&model.c_p);
            c_c.rows_mut(model.c_p.nrows(), model.c_v.nrows())
                .copy_from(&model.c_v);
            GridPoint {
                at,
                a_d: mat(&model.a_d),
                b_d: mat(&model.b_d),
                c_m: mat(&model.c_m),
                c_c: mat(&c_c),
                k_est: mat(&p.k_est),
                k_c: mat(&p.k_c),
                k_z: mat(&p.k_z),
                x0: vec(&model.x0),
                u0: vec(&model.u0),
                y0: vec(&model.y0),
                n_x: mat(&p.n_x),
                n_u: mat(&p.n_u),
                ff_x: mat(&p.ff_x),
                ff_u: mat(&p.ff_u),
                rho: p.rho,
            }
        })
        .collect();
    Artifact {
        provenance: Provenance {
            rig: meta.rig.clone(),
            config_digest: meta.digest.clone(),
            rig_digest: meta.rig_digest.clone(),
            tool_version: env!("CARGO_PKG_VERSION").into(),
        },
        ts: design.ts,
        states: state_names(meta, s.points.first().map_or(0, |p| p.n_d)),
        inputs: meta.inputs.clone(),
        measurements: meta.measurements.clone(),
        controlled: meta.controlled.clone(),
        joint_angle_measurement: meta.joint_angle_measurement.clone(),
        disturbance_states: s.points.first().map_or(0, |p| p.n_d),
        integral: design.integral,
        axes: s.axes.clone(),
        points,
        limits,
        worst_rho: s.certificate.worst_rho,
        payload_estimator: None,
    }
}
