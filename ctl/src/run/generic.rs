//! The group sizes of a run, and the numbered schema for a run whose signal names are unknown
//! (`rtd-log` when no daemon publishes its header).

use super::RunSchema;
use crate::Signal;

/// How many columns each group of a [`RunSchema`] has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counts {
    pub joints: usize,
    pub measurements: usize,
    pub inputs: usize,
    pub states: usize,
    pub controlled: usize,
    pub sched: usize,
}

/// The unit of a generic column whose unit nobody told us.
const UNKNOWN_UNIT: &str = "?";

impl RunSchema {
    /// The group sizes of this schema.
    pub fn counts(&self) -> Counts {
        Counts {
            joints: self.joints.len(),
            measurements: self.measurements.len(),
            inputs: self.inputs.len(),
            states: self.states.len(),
            controlled: self.controlled.len(),
            sched: self.sched.len(),
        }
    }

    /// A schema of these sizes with numbered names, counting from 1: joints `j1…`
    /// (`ref_j1 [rad]`), measurements `y1… [?]`, inputs `u_1… [V]`, states `xhat_1… [1]`,
    /// scheduling point `sched_1… [?]`. Controlled outputs follow the artifact's convention
    /// when there are two per joint (positions `yc_j1 [rad]`, then velocities `yc_dj1 [rad/s]`),
    /// else they are `yc_1… [?]`. Units that a sample does not carry are written `?`.
    pub fn generic(n: Counts) -> Self {
        let numbered = |count: usize, prefix: &str, unit: &str| -> Vec<Signal> {
            (1..=count)
                .map(|i| Signal {
                    name: format!("{prefix}{i}"),
                    unit: unit.into(),
                })
                .collect()
        };
        let controlled = if n.controlled == 2 * n.joints {
            let mut c = numbered(n.joints, "j", "rad");
            c.extend(numbered(n.joints, "dj", "rad/s"));
            c
        } else {
            numbered(n.controlled, "", UNKNOWN_UNIT)
        };
        RunSchema {
            joints: (1..=n.joints).map(|i| format!("j{i}")).collect(),
            measurements: numbered(n.measurements, "y", UNKNOWN_UNIT),
            inputs: numbered(n.inputs, "", "V"),
            states: numbered(n.states, "", "1"),
            controlled,
            sched: numbered(n.sched, "", UNKNOWN_UNIT),
            unshaped: Vec::new(),
            truth: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::{Role, Run};

    #[test]
    fn generic_schema_has_the_counts_and_reads_back_as_itself() {
        for (joints, controlled) in [(1, 2), (2, 4), (2, 3)] {
            let n = Counts {
                joints,
                measurements: 4,
                inputs: joints,
                states: 7,
                controlled,
                sched: 2,
            };
            let s = RunSchema::generic(n);
            assert_eq!(s.counts(), n);
            let back = RunSchema::from_header(&s.header(), "generic").unwrap();
            assert_eq!(back, s);
        }
    }

    #[test]
    fn generic_columns_are_classified_into_their_groups() {
        let n = Counts {
            joints: 2,
            measurements: 3,
            inputs: 2,
            states: 4,
            controlled: 4,
            sched: 1,
        };
        let header = RunSchema::generic(n).header();
        assert!(
            header.starts_with("t [s],ref_j1 [rad],ref_j2 [rad],y1 [?],y2 [?],y3 [?],u_1 [V]"),
            "{header}"
        );
        assert!(header.contains("yc_j2 [rad],yc_dj1 [rad/s]"), "{header}");
        let run = Run::parse(&header, "generic").unwrap();
        assert_eq!(run.columns.len(), 1 + 2 + 3 + 2 + 4 + 4 + 1 + 3);
        assert_eq!(run.columns[3].role, Role::Measurement(0));
        assert_eq!(run.columns[6].role, Role::Input(0));
    }
}
