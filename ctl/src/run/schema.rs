//! The columns of a run file and what each one means.

use super::RunError;
use crate::Signal;

/// What a column holds; the index is into the matching group of [`RunSchema`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Time,
    Ref(usize),
    /// The reference of a joint before the range/rate shaper (simulated runs).
    Unshaped(usize),
    Measurement(usize),
    Input(usize),
    State(usize),
    Controlled(usize),
    /// The plant's true value of a signal the controller only estimates (simulated runs).
    Truth(usize),
    Sched(usize),
    Fault,
    PayloadEst,
    PayloadConf,
}

/// One column of the file: its full header name (with prefix), its unit and its role.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub name: String,
    pub unit: String,
    pub role: Role,
}

/// The groups of signals a run carries; the header is derived from it (see the module docs).
///
/// Names here are without prefix: a joint `theta1` gives the column `ref_theta1 [rad]`, an input
/// `motor1` gives `u_motor1 [V]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunSchema {
    pub joints: Vec<String>,
    pub measurements: Vec<Signal>,
    pub inputs: Vec<Signal>,
    pub states: Vec<Signal>,
    pub controlled: Vec<Signal>,
    pub sched: Vec<Signal>,
    /// Joints whose unshaped reference the run carries (`unshaped_<joint> [rad]`): empty, or
    /// every joint (a simulated run; the daemon does not publish it).
    pub unshaped: Vec<String>,
    /// What only a simulated plant knows (`true_<name> [unit]`): the true tip angle of every
    /// joint (`true_tip1 [rad]`, the controlled output's definition), then the plant's flexible
    /// coordinates (`true_q1_1 [1]` …). Empty in a run of the rig.
    pub truth: Vec<Signal>,
}

pub(crate) const PREFIX_REF: &str = "ref_";
pub(crate) const PREFIX_UNSHAPED: &str = "unshaped_";
pub(crate) const PREFIX_TRUTH: &str = "true_";
pub(crate) const PREFIX_INPUT: &str = "u_";
pub(crate) const PREFIX_STATE: &str = "xhat_";
pub(crate) const PREFIX_CONTROLLED: &str = "yc_";
pub(crate) const PREFIX_SCHED: &str = "sched_";

/// The unit of an estimated state: the arm's coordinates and rates by their names
/// ([`model::arm::state_unit`]), an input disturbance `d_<input>` in the input's unit, anything
/// else (a user's own model) dimensionless.
fn state_unit(name: &str, inputs: &[Signal]) -> String {
    if let Some(u) = model::arm::state_unit(name) {
        return u;
    }
    name.strip_prefix("d_")
        .and_then(|i| inputs.iter().find(|s| s.name == i))
        .map_or_else(|| "1".into(), |s| s.unit.clone())
}

impl RunSchema {
    /// How many values each group of a row holds, in [`super::RunRow::groups`]' order.
    pub fn row_group_lens(&self) -> [usize; 8] {
        [
            self.joints.len(),
            self.unshaped.len(),
            self.measurements.len(),
            self.inputs.len(),
            self.states.len(),
            self.controlled.len(),
            self.truth.len(),
            self.sched.len(),
        ]
    }

    /// The schema of a controller artifact: joints are named after the controlled positions
    /// (the first half of `controlled`), the scheduling point after the schedule axes.
    pub fn from_artifact(a: &crate::Artifact) -> Self {
        let joints = a.controlled.len() / 2;
        RunSchema {
            joints: a.controlled[..joints]
                .iter()
                .map(|s| s.name.clone())
                .collect(),
            measurements: a.measurements.clone(),
            inputs: a.inputs.clone(),
            states: a
                .states
                .iter()
                .map(|s| Signal {
                    name: s.clone(),
                    unit: state_unit(s, &a.inputs),
                })
                .collect(),
            controlled: a.controlled.clone(),
            sched: a
                .axes
                .iter()
                .map(|ax| Signal {
                    name: ax.var.name().into(),
                    unit: match ax.var {
                        crate::AxisVar::Payload => "kg".into(),
                        _ => "rad".into(),
                    },
                })
                .collect(),
            unshaped: Vec::new(),
            truth: Vec::new(),
        }
    }

    /// Every column in file order.
    pub fn columns(&self) -> Vec<Column> {
        let mut cols = vec![col("t", "s", Role::Time)];
        for (i, j) in self.joints.iter().enumerate() {
            cols.push(col(&format!("{PREFIX_REF}{j}"), "rad", Role::Ref(i)));
        }
        for (i, j) in self.unshaped.iter().enumerate() {
            cols.push(col(
                &format!("{PREFIX_UNSHAPED}{j}"),
                "rad",
                Role::Unshaped(i),
            ));
        }
        let groups: [Group<'_>; 6] = [
            (&self.measurements, "", Role::Measurement),
            (&self.inputs, PREFIX_INPUT, Role::Input),
            (&self.states, PREFIX_STATE, Role::State),
            (&self.controlled, PREFIX_CONTROLLED, Role::Controlled),
            (&self.truth, PREFIX_TRUTH, Role::Truth),
            (&self.sched, PREFIX_SCHED, Role::Sched),
        ];
        for (sigs, prefix, role) in groups {
            for (i, s) in sigs.iter().enumerate() {
                cols.push(col(&format!("{prefix}{}", s.name), &s.unit, role(i)));
            }
        }
        cols.push(col("fault", "1", Role::Fault));
        cols.push(col("payload_est", "kg", Role::PayloadEst));
        cols.push(col("payload_conf", "1", Role::PayloadConf));
        cols
    }

    /// The header row: `t [s],ref_theta1 [rad],…`.
    pub fn header(&self) -> String {
        self.columns()
            .iter()
            .map(|c| format!("{} [{}]", c.name, c.unit))
            .collect::<Vec<_>>()
            .join(",")
    }

    /// Classify header cells `(name, unit)` into a schema, returning it and the role of every
    /// cell in file order. Names without a known prefix are measurements.
    pub fn classify(cells: &[(String, String)], path: &str) -> Result<(Self, Vec<Role>), RunError> {
        let mut s = RunSchema::default();
        let mut roles = Vec::with_capacity(cells.len());
        let sig = |name: &str, unit: &str| Signal {
            name: name.into(),
            unit: unit.into(),
        };
        for (name, unit) in cells {
            let role = if name == "t" {
                expect_unit(path, name, unit, "s")?;
                Role::Time
            } else if name == "fault" {
                Role::Fault
            } else if name == "payload_est" {
                expect_unit(path, name, unit, "kg")?;
                Role::PayloadEst
            } else if name == "payload_conf" {
                Role::PayloadConf
            } else if let Some(j) = name.strip_prefix(PREFIX_REF) {
                expect_unit(path, name, unit, "rad")?;
                s.joints.push(j.into());
                Role::Ref(s.joints.len() - 1)
            } else if let Some(j) = name.strip_prefix(PREFIX_UNSHAPED) {
                expect_unit(path, name, unit, "rad")?;
                s.unshaped.push(j.into());
                Role::Unshaped(s.unshaped.len() - 1)
            } else if let Some(n) = name.strip_prefix(PREFIX_TRUTH) {
                s.truth.push(sig(n, unit));
                Role::Truth(s.truth.len() - 1)
            } else if let Some(n) = name.strip_prefix(PREFIX_INPUT) {
                s.inputs.push(sig(n, unit));
                Role::Input(s.inputs.len() - 1)
            } else if let Some(n) = name.strip_prefix(PREFIX_STATE) {
                s.states.push(sig(n, unit));
                Role::State(s.states.len() - 1)
            } else if let Some(n) = name.strip_prefix(PREFIX_CONTROLLED) {
                s.controlled.push(sig(n, unit));
                Role::Controlled(s.controlled.len() - 1)
            } else if let Some(n) = name.strip_prefix(PREFIX_SCHED) {
                s.sched.push(sig(n, unit));
                Role::Sched(s.sched.len() - 1)
            } else {
                s.measurements.push(sig(name, unit));
                Role::Measurement(s.measurements.len() - 1)
            };
            roles.push(role);
        }
        for (required, role) in [
            ("t", Role::Time),
            ("fault", Role::Fault),
            ("payload_est", Role::PayloadEst),
            ("payload_conf", Role::PayloadConf),
        ] {
            if !roles.contains(&role) {
                return Err(RunError::MissingColumn {
                    path: path.into(),
                    name: required.into(),
                    hint: String::new(),
                });
            }
        }
        if s.joints.is_empty() {
            return Err(RunError::MissingColumn {
                path: path.into(),
                name: "ref_<joint>".into(),
                hint: " (at least one reference column is required)".into(),
            });
        }
        Ok((s, roles))
    }
}

/// A group of signals, its column prefix and its role constructor.
type Group<'a> = (&'a [Signal], &'static str, fn(usize) -> Role);

fn col(name: &str, unit: &str, role: Role) -> Column {
    Column {
        name: name.into(),
        unit: unit.into(),
        role,
    }
}

fn expect_unit(path: &str, name: &str, unit: &str, expected: &str) -> Result<(), RunError> {
    if unit == expected {
        Ok(())
    } else {
        Err(RunError::WrongUnit {
            path: path.into(),
            name: name.into(),
            found: unit.into(),
            expected: expected.into(),
        })
    }
}
