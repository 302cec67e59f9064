//! The payload estimate against the true payload (docs/payload.md's figure): the rig under a controller
//! with its online estimator, one 0.5 rad step at 0.5 s, for several true payloads unknown to the
//! controller, which starts from the rig's nominal payload.

use super::{SimError, SimSpec, simulate_to_run};
use crate::plot::style::{REF_PATTERN, pattern};
use crate::plot::{Panel, Trace};
use ctl::{Artifact, Reference, ReferenceContext};
use model::Rig;

/// One panel: the estimate (solid) and the truth (dashed) for each true payload in `truths`.
pub fn payload_panel(
    rig: &Rig,
    art: &Artifact,
    truths: &[f64],
    duration: f64,
    seed: u64,
) -> Result<Panel, SimError> {
    let nj = art.joint_angle_measurement.len();
    let spec = vec!["step:0.5@0.5"; nj].join("|");
    let ctx = ReferenceContext::from_artifact(art);
    let mut traces = Vec::new();
    for (i, &m) in truths.iter().enumerate() {
        let mut sim = SimSpec::new(duration, seed);
        sim.plant_payload = Some(m);
        let (run, _) = simulate_to_run(rig, art, Reference::parse(&spec, &ctx)?, &sim)?;
        let t = run.time();
        let est = run.column("payload_est").unwrap_or(&[]);
        traces.push(Trace {
            label: format!("estimate, true {m} kg"),
            run: i,
            pattern: pattern(0),
            points: t.iter().copied().zip(est.iter().copied()).collect(),
        });
        traces.push(Trace {
            label: format!("true {m} kg"),
            run: i,
            pattern: REF_PATTERN,
            points: vec![(t[0], m), (t[t.len() - 1], m)],
        });
    }
    Ok(Panel {
        title: "payload".into(),
        unit: "kg".into(),
        traces,
    })
}
