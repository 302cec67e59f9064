//! Which signals of a sample the scope shows, named as `rtd-log`'s run CSV names its columns
//! (the daemon's `schema` header, [`ctl::run::RunSchema`]): the references, the tip angles
//! (the controlled outputs' positions), the measurements (joint sensors and strain gauges)
//! and the inputs.

use crate::telemetry::Sample;
use crate::telemetry::logger::counts_of;
use ctl::run::{Counts, RunSchema};

/// One trace of a [`super::ScopeFrame`].
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct TraceMeta {
    /// The run CSV's column name (`ref_tip1`, `yc_tip1`, `pot1`, `u_u1`).
    pub name: String,
    pub unit: String,
    /// `reference`, `tip`, `joint`, `strain` or `input`.
    pub group: String,
}

/// The traces of one run and how to read them from its samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Traces {
    pub meta: Vec<TraceMeta>,
    counts: Counts,
}

fn trace(name: String, unit: &str, group: &str) -> TraceMeta {
    TraceMeta {
        name,
        unit: unit.to_string(),
        group: group.to_string(),
    }
}

/// A measurement's group: joint sensors read angles and rates, everything else on a flexible
/// arm is a strain gauge.
fn measurement_group(unit: &str) -> &'static str {
    match unit {
        "rad" | "rad/s" => "joint",
        _ => "strain",
    }
}

impl Traces {
    /// The traces of `schema`, `None` when it does not describe samples of `counts` (then
    /// [`Traces::generic`]).
    pub fn from_schema(schema: &RunSchema, counts: Counts) -> Option<Self> {
        if schema.counts() != counts {
            return None;
        }
        let n_j = counts.joints;
        let cols = schema.columns();
        let name_of = |role| {
            cols.iter()
                .find(|c| c.role == role)
                .map(|c| c.name.clone())
                .unwrap_or_default()
        };
        use ctl::run::Role;
        let mut meta = Vec::new();
        for j in 0..n_j {
            meta.push(trace(name_of(Role::Ref(j)), "rad", "reference"));
        }
        for (j, s) in schema.controlled.iter().take(n_j).enumerate() {
            meta.push(trace(name_of(Role::Controlled(j)), &s.unit, "tip"));
        }
        for (k, s) in schema.measurements.iter().enumerate() {
            let g = measurement_group(&s.unit);
            meta.push(trace(name_of(Role::Measurement(k)), &s.unit, g));
        }
        for (k, s) in schema.inputs.iter().enumerate() {
            meta.push(trace(name_of(Role::Input(k)), &s.unit, "input"));
        }
        Some(Traces { meta, counts })
    }

    /// Numbered traces for samples of `counts` (no header published).
    pub fn generic(counts: Counts) -> Self {
        Self::from_schema(&RunSchema::generic(counts), counts)
            .unwrap_or_else(|| unreachable!("a generic schema has its own counts"))
    }

    /// Whether samples of `s` are read by these traces.
    pub fn fits(&self, s: &Sample) -> bool {
        counts_of(s) == Some(self.counts)
    }

    /// `s`'s values in [`Traces::meta`] order into `out` (cleared first).
    pub fn values(&self, s: &Sample, out: &mut Vec<f64>) {
        let n_j = self.counts.joints;
        out.clear();
        out.extend_from_slice(&s.reference[..n_j]);
        out.extend_from_slice(&s.y_c[..n_j]);
        out.extend_from_slice(&s.y[..self.counts.measurements]);
        out.extend_from_slice(&s.u[..self.counts.inputs]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ctl::Signal;

    fn sig(n: &str, u: &str) -> Signal {
        Signal {
            name: n.into(),
            unit: u.into(),
        }
    }

    #[test]
    fn traces_carry_the_run_csv_names_and_the_sample_values_in_order() {
        let schema = RunSchema {
            joints: vec!["tip1".into()],
            measurements: vec![
                sig("pot1", "rad"),
                sig("tacho1", "rad/s"),
                sig("sg1_1", "µstrain"),
            ],
            inputs: vec![sig("u1", "V")],
            states: vec![sig("q1", "1"), sig("q2", "1")],
            controlled: vec![sig("tip1", "rad"), sig("dtip1", "rad/s")],
            sched: vec![sig("payload", "kg")],
            ..RunSchema::default()
        };
        let mut s = Sample::zeroed();
        (s.n_j, s.n_y, s.n_u, s.n_x, s.n_s) = (1, 3, 1, 2, 1);
        s.reference[0] = 0.5;
        s.y_c = [0.4, 9.0, 0.0, 0.0];
        s.y[..3].copy_from_slice(&[0.41, 1.5, 12.0]);
        s.u[0] = -2.0;
        let counts = counts_of(&s).unwrap();
        let t = Traces::from_schema(&schema, counts).unwrap();
        let names: Vec<_> = t
            .meta
            .iter()
            .map(|m| (m.name.as_str(), m.group.as_str()))
            .collect();
        assert_eq!(
            names,
            [
                ("ref_tip1", "reference"),
                ("yc_tip1", "tip"),
                ("pot1", "joint"),
                ("tacho1", "joint"),
                ("sg1_1", "strain"),
                ("u_u1", "input")
            ]
        );
        // The names are the header's own columns.
        let header = schema.header();
        assert!(
            t.meta
                .iter()
                .all(|m| header.contains(&format!("{} [{}]", m.name, m.unit)))
        );
        let mut v = Vec::new();
        t.values(&s, &mut v);
        assert_eq!(v, [0.5, 0.4, 0.41, 1.5, 12.0, -2.0]);
        assert!(t.fits(&s));
        // Another controller's samples do not fit; a generic set does.
        s.n_y = 4;
        assert!(!t.fits(&s));
        assert!(Traces::from_schema(&schema, counts_of(&s).unwrap()).is_none());
        let g = Traces::generic(counts_of(&s).unwrap());
        assert!(g.fits(&s));
        assert_eq!(g.meta.len(), 1 + 1 + 4 + 1);
    }
}
