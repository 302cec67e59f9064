//! The columns only a simulated run carries: what the plant alone knows (its true tip angles and
//! flexible coordinates) and the reference before the shaper. A run of the rig has neither, so
//! [`run_schema`] adds them to [`RunSchema::from_artifact`]'s columns, which the daemon
//! publishes unchanged.

use super::SimError;
use crate::run::RunSchema;
use ctl::{Artifact, Signal};
use model::Rig;

/// The schema of a simulated run of `rig` under `art`: the artifact's columns, the unshaped
/// reference of every joint (`unshaped_tip1 [rad]`), and the plant's truth: the true tip angle
/// of every joint (`true_tip1 [rad]`, the controlled output's definition θ_bj + w_j(L_j)/L_j,
/// the tip seen from the joint) followed by the plant's flexible coordinates in the order of z
/// (`true_q1_1 [1]`, FEM nodes `true_w1_1 [m]`, `true_s1_1 [rad]`, …; a plant with more modes than the design model has more of them).
pub fn run_schema(rig: &Rig, art: &Artifact) -> Result<RunSchema, SimError> {
    let mut schema = RunSchema::from_artifact(art);
    let arm = model::arm::ArmModel::new(rig)?;
    let nj = arm.n_joints();
    if schema.joints.len() != nj {
        return Err(SimError::Mismatch {
            rig: rig.name.clone(),
            what: format!("{} joints, the rig has {nj}", schema.joints.len()),
        });
    }
    schema.unshaped = schema.joints.clone();
    schema.truth = schema
        .joints
        .iter()
        .map(|j| Signal {
            name: j.clone(),
            unit: "rad".into(),
        })
        .chain(arm.coordinate_names()[nj..].iter().map(|q| Signal {
            name: q.clone(),
            unit: model::arm::state_unit(q).unwrap_or_else(|| "1".into()),
        }))
        .collect();
    Ok(schema)
}
