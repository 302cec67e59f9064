//! Binding an artifact to the rig it runs on: identity (rig name and physics digest), signals,
//! and the envelope, which an artifact may only narrow.

use crate::artifact::{Artifact, AxisVar, Limits};
use crate::error::CtlError;
use model::config::{Envelope, Rig};

/// What the operator allows beyond a controller designed for this very rig.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Override {
    /// Run a controller designed for another rig or from a user's own model
    /// (`design synth --model`): the identity and signal names are not compared, the dimensions,
    /// joint-angle channels and the envelope still are. The daemon logs it.
    pub foreign_controller: bool,
}

fn refused(rig: &Rig, msg: String) -> CtlError {
    CtlError::Rig {
        rig: rig.name.clone(),
        message: msg,
    }
}

/// Checks `a` against `rig`; returns the notes an override produced (to be logged).
pub fn bind(a: &Artifact, rig: &Rig, ovr: Override) -> Result<Vec<String>, CtlError> {
    let mut notes = Vec::new();
    let digest = rig.physics_digest();
    let same_rig = a.provenance.rig == rig.name && a.provenance.rig_digest == digest;
    if !same_rig {
        let what = format!(
            "the controller was designed for rig {:?} (physics {}), this is rig {:?} (physics {digest})",
            a.provenance.rig,
            if a.provenance.rig_digest.is_empty() {
                "of a user's model"
            } else {
                &a.provenance.rig_digest
            },
            rig.name
        );
        if !ovr.foreign_controller {
            return Err(refused(
                rig,
                format!(
                    "{what}; design it for this rig, or run it under the operator override --foreign-controller"
                ),
            ));
        }
        notes.push(format!("operator override (--foreign-controller): {what}"));
    }
    check_signals(a, rig, same_rig)?;
    check_envelope(a, rig, &rig.envelope())?;
    Ok(notes)
}

fn check_signals(a: &Artifact, rig: &Rig, compare_names: bool) -> Result<(), CtlError> {
    let measured = model::sensors::measurement_signals(rig);
    let inputs = model::sensors::input_signals(rig);
    for (what, got, want) in [
        ("measurements", a.measurements.len(), measured.len()),
        ("inputs", a.inputs.len(), inputs.len()),
        ("joints", a.controlled.len() / 2, rig.n_joints()),
    ] {
        if got != want {
            return Err(refused(
                rig,
                format!("the controller has {got} {what}, the rig {want}"),
            ));
        }
    }
    if compare_names {
        let pairs = a
            .measurements
            .iter()
            .zip(&measured)
            .map(|(s, r)| (s, r, "measurement"));
        let pairs = pairs.chain(a.inputs.iter().zip(&inputs).map(|(s, r)| (s, r, "input")));
        for (k, (s, r, what)) in pairs.enumerate() {
            if s.name != r.name || s.unit != r.unit {
                return Err(refused(
                    rig,
                    format!(
                        "{what} {k} of the controller is {} [{}], the rig's is {} [{}]",
                        s.name, s.unit, r.name, r.unit
                    ),
                ));
            }
        }
    }
    // The joint limits and the schedule read the joint angles: they must be the pots (the first
    // measurements of every rig), never a strain gauge or a tacho.
    for (j, &k) in a.joint_angle_measurement.iter().enumerate() {
        if k != j {
            return Err(refused(
                rig,
                format!(
                    "joint_angle_measurement[{j}] = {k} ({}), but joint {}'s angle is measurement {j} ({})",
                    a.measurements.get(k).map_or("?", |s| s.name.as_str()),
                    j + 1,
                    measured[j].name
                ),
            ));
        }
    }
    Ok(())
}

/// A limit of an artifact (or a design) that the rig's envelope does not grant.
#[derive(Debug, Clone, PartialEq)]
pub struct Outside {
    /// `u_min[0] .. u_max[0]`, `rate_max[1]`, … (the `limits` field names).
    pub field: String,
    pub value: [f64; 2],
    pub envelope: [f64; 2],
    /// Where the rig file sets it.
    pub source: &'static str,
}

/// (name, the limits' lower and upper values, the envelope's lower and upper values, where the
/// rig sets it).
type RangePair<'a> = (
    &'a str,
    &'a [f64],
    &'a [f64],
    &'a [f64],
    &'a [f64],
    &'static str,
);

/// The first limit of `l` outside `env`, entry by entry: input, joint and measurement ranges
/// must lie inside the rig's, rates below the rig's.
pub fn limits_outside(l: &Limits, env: &Envelope) -> Option<Outside> {
    let zero = vec![0.0; env.rate_max.len()];
    let pairs: [RangePair; 4] = [
        (
            "u",
            &l.u_min,
            &l.u_max,
            &env.u_min,
            &env.u_max,
            "DAC range ∩ safety.u_max",
        ),
        (
            "joint",
            &l.joint_min,
            &l.joint_max,
            &env.joint_min,
            &env.joint_max,
            "joints[].range",
        ),
        (
            "y",
            &l.y_min,
            &l.y_max,
            &env.y_min,
            &env.y_max,
            "what each sensor measures",
        ),
        (
            "rate",
            &zero,
            &l.rate_max,
            &zero,
            &env.rate_max,
            "safety.rate_max",
        ),
    ];
    for (name, lo, hi, elo, ehi, source) in pairs {
        for k in 0..lo.len().min(elo.len()) {
            if !(lo[k] >= elo[k] && hi[k] <= ehi[k]) {
                return Some(Outside {
                    field: if name == "rate" {
                        format!("rate_max[{k}]")
                    } else {
                        format!("{name}_min[{k}] .. {name}_max[{k}]")
                    },
                    value: [lo[k], hi[k]],
                    envelope: [elo[k], ehi[k]],
                    source,
                });
            }
        }
    }
    None
}

fn check_envelope(a: &Artifact, rig: &Rig, env: &Envelope) -> Result<(), CtlError> {
    if let Some(o) = limits_outside(&a.limits, env) {
        return Err(refused(
            rig,
            format!(
                "limits.{} = [{}, {}] exceeds the rig's [{}, {}] ({}); a controller may only narrow the rig's envelope",
                o.field, o.value[0], o.value[1], o.envelope[0], o.envelope[1], o.source
            ),
        ));
    }
    for ax in &a.axes {
        let (lo, hi, source) = match ax.var {
            AxisVar::Payload => (0.0, env.payload_max, "payload.max"),
            AxisVar::Theta1 => (env.joint_min[0], env.joint_max[0], "joints[0].range"),
            AxisVar::Theta2 => match (env.joint_min.get(1), env.joint_max.get(1)) {
                (Some(&lo), Some(&hi)) => (lo, hi, "joints[1].range"),
                _ => return Err(refused(rig, "a θ_b2 axis on a 1DOF rig".into())),
            },
        };
        let (first, last) = (ax.grid[0], ax.grid[ax.grid.len() - 1]);
        if first < lo || last > hi {
            return Err(refused(
                rig,
                format!(
                    "schedule axis {} spans [{first}, {last}], outside the rig's [{lo}, {hi}] ({source})",
                    ax.var.name()
                ),
            ));
        }
    }
    if let Some(e) = &a.payload_estimator {
        let (first, last) = (
            e.table_payload[0],
            e.table_payload[e.table_payload.len() - 1],
        );
        if first < 0.0 || last > env.payload_max || e.start < 0.0 || e.start > env.payload_max {
            return Err(refused(
                rig,
                format!(
                    "payload estimator spans [{first}, {last}] kg from {} kg, outside the rig's [0, {}] (payload.max)",
                    e.start, env.payload_max
                ),
            ));
        }
    }
    Ok(())
}
