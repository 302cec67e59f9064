//! `design identify … --validate RUN --goals DESIGN --controller CTL --reference SPEC`: the
//! evaluate table of model against experiment. The validation run's reference is simulated
//! under its controller on the catalogue rig and on the calibrated one (`design simulate`'s
//! simulation), and the measured run and both simulations are judged on the same goals, side
//! by side: a calibrated model predicts the metrics the rig shows, a wrong one does not.

use super::Failure;
use crate::eval::{self, GoalRow, Goals};
use crate::run::Run;
use crate::simulate::{SimSpec, simulate_to_run};
use ctl::{Reference, ReferenceContext};
use std::path::Path;

/// What the validation's evaluation needs besides the runs.
pub struct Setup<'a> {
    pub goals: &'a Path,
    pub controller: &'a Path,
    pub reference: &'a str,
    /// The payload the controller was fixed on during the run, kg (`None`: its estimator).
    pub controller_payload: Option<f64>,
}

/// One goal on one channel: the measured run's row and the two models' values.
#[derive(Debug, serde::Serialize)]
pub struct SideBySide {
    pub goal: &'static str,
    pub channel: String,
    pub bound: f64,
    pub measured: Option<f64>,
    pub catalogue: Option<f64>,
    pub calibrated: Option<f64>,
}

/// The rows (in the measured run's order) and the table's text.
pub fn side_by_side(
    measured: &Run,
    catalogue: &model::Rig,
    calibrated: &model::Rig,
    setup: &Setup,
) -> Result<(Vec<SideBySide>, String), Failure> {
    let goals = Goals::read(setup.goals)?;
    let art = ctl::load(setup.controller)?;
    let mut spec = SimSpec::new(0.0, 1);
    spec.controller_payload = setup
        .controller_payload
        .map(|kg| crate::cmd::simulate::checked_controller_payload(&art, kg))
        .transpose()?;
    let t = measured.time();
    spec.duration = t[t.len() - 1] - t[0] + art.ts;
    let noise = eval::gauge_noise(catalogue);
    let judge = |run: &Run| -> Result<Vec<GoalRow>, Failure> {
        Ok(eval::check(&eval::evaluate_with(run, &noise)?, &goals))
    };
    let simulated = |rig: &model::Rig| -> Result<Vec<GoalRow>, Failure> {
        let reference = Reference::parse(
            setup.reference,
            &ReferenceContext::for_rig(&art, &rig.envelope()),
        )?;
        let (run, summary) = simulate_to_run(rig, &art, reference, &spec)?;
        if summary.faults != 0 {
            return Err(Failure::Bad(format!(
                "--reference {:?} under {}: the controller faulted on the model of {} \
                 (fault word {:#x})",
                setup.reference,
                setup.controller.display(),
                rig.name,
                summary.faults
            )));
        }
        judge(&run)
    };
    let m = judge(measured)?;
    let (a, b) = (simulated(catalogue)?, simulated(calibrated)?);
    // The same goals on the same joints in the same order; a channel's name may differ (a rig's
    // run is judged on the tip estimate, a simulation on the true tip), so rows pair by place.
    let value = |rows: &[GoalRow], k: usize, goal: &str| {
        rows.get(k).filter(|r| r.goal == goal).and_then(|r| r.value)
    };
    let rows: Vec<SideBySide> = m
        .iter()
        .enumerate()
        .map(|(k, r)| SideBySide {
            goal: r.goal,
            channel: r.channel.clone(),
            bound: r.bound,
            measured: r.value,
            catalogue: value(&a, k, r.goal),
            calibrated: value(&b, k, r.goal),
        })
        .collect();
    let text = format_rows(&rows, setup.goals);
    Ok((rows, text))
}

/// The table: each goal's bound, then the measured run's value and the models', a ✗ beside a
/// value past its bound.
fn format_rows(rows: &[SideBySide], goals: &Path) -> String {
    let cell = |v: Option<f64>, bound: f64| match v {
        Some(v) if v <= bound => format!("{v:>11.4e}  "),
        Some(v) => format!("{v:>11.4e} ✗"),
        None => format!("{:>11} ✗", "-"),
    };
    let mut s = format!(
        "\nevaluation of the validation run against the goals of {} (design evaluate), beside\n\
         its reference simulated under its controller on each model:\n\
         {:<28} {:<16} {:>12} {:>13} {:>13} {:>13}\n",
        goals.display(),
        "goal",
        "channel",
        "bound",
        "measured",
        "catalogue",
        "calibrated"
    );
    for r in rows {
        s += &format!(
            "{:<28} {:<16} {:>12.4e} {} {} {}\n",
            r.goal,
            r.channel,
            r.bound,
            cell(r.measured, r.bound),
            cell(r.catalogue, r.bound),
            cell(r.calibrated, r.bound)
        );
    }
    s
}
