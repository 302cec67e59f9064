//! Design goals (`[goals]` of a design TOML) and the pass/fail table of a run against them.
//!
//! ```toml
//! [goals]
//! # Against the planned trajectory (the logged reference), every joint that moves, worst move:
//! peak_tracking_error_rad = 0.01     # max |r − tip| during the move
//! rms_tracking_error_rad = 0.005     # RMS of r − tip during the move
//! arrival_error_rad = 0.01           # |tip − target| at the planned arrival
//! overshoot_pct = 1.0                # % of the travel beyond the target
//! settle_1pct_after_arrival_s = 0.1  # inside ±1 % of the travel from then on
//! # Every joint told to hold (its reference does not move):
//! hold_excursion_rad = 0.005         # max |tip − tip when another joint starts|
//! # Every strain gauge:
//! residual_strain_sigma = 2.0        # RMS after the planned arrival / the gauge's noise σ
//! residual_strain = 2e-5             # RMS strain vibration after 2 % settling
//! # Every joint that moves, worst step (against the unshaped step where the run has it):
//! settling_time_s = 1.5              # 2 % settling time
//! rise_time_s = 0.8                  # 10–90 % rise time
//! # Every joint / every input:
//! rms_tip_error_rad = 0.1            # RMS tip error over the whole run
//! peak_u_v = 9.5                     # peak |u|
//! ```
//! Every key is optional and an unknown key is refused with its name; each present key gives one
//! row per channel it applies to (a joint told to hold gets no step or move rows, a moving joint
//! no hold row). A metric that is undefined (never settled, no 90 % crossing, a reference
//! without any step or move, no noise σ without the rig) fails its goal, and the table says why.

use super::{EvalError, Metrics};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The goals a design states; `None` keys are not checked.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Goals {
    pub peak_tracking_error_rad: Option<f64>,
    pub rms_tracking_error_rad: Option<f64>,
    pub arrival_error_rad: Option<f64>,
    pub overshoot_pct: Option<f64>,
    pub settle_1pct_after_arrival_s: Option<f64>,
    pub hold_excursion_rad: Option<f64>,
    pub residual_strain_sigma: Option<f64>,
    pub settling_time_s: Option<f64>,
    pub residual_strain: Option<f64>,
    pub rms_tip_error_rad: Option<f64>,
    pub peak_u_v: Option<f64>,
    pub rise_time_s: Option<f64>,
}

/// Every goal name, in the table's order.
pub const GOAL_NAMES: [&str; 12] = [
    "peak_tracking_error_rad",
    "rms_tracking_error_rad",
    "arrival_error_rad",
    "overshoot_pct",
    "settle_1pct_after_arrival_s",
    "hold_excursion_rad",
    "rise_time_s",
    "settling_time_s",
    "residual_strain_sigma",
    "residual_strain",
    "rms_tip_error_rad",
    "peak_u_v",
];

#[derive(Deserialize)]
struct DesignFile {
    goals: Option<Goals>,
}

impl Goals {
    /// Read `[goals]` from a design TOML (other tables are ignored).
    pub fn read(path: &Path) -> Result<Goals, EvalError> {
        let p = path.display().to_string();
        let text =
            model::files::read_bounded_string(path, model::files::MAX_CONFIG_BYTES, "design file")
                .map_err(|e| EvalError::Io {
                    path: p.clone(),
                    source: std::io::Error::other(e.detail()),
                })?;
        Goals::parse(&text, &p)
    }

    /// Parse `[goals]` from the text of a design TOML; `path` is used in messages.
    pub fn parse(text: &str, path: &str) -> Result<Goals, EvalError> {
        let file: DesignFile = toml::from_str(text).map_err(|e| EvalError::Toml {
            path: path.into(),
            message: model::files::toml_error(&e, text),
        })?;
        let goals = file
            .goals
            .ok_or_else(|| EvalError::NoGoals { path: path.into() })?;
        for (key, v) in goals.entries() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EvalError::BadGoal {
                    path: path.into(),
                    key,
                    value: v,
                });
            }
        }
        Ok(goals)
    }

    /// The goals that are set, as `(key, bound)`, in [`GOAL_NAMES`]' order.
    pub fn entries(&self) -> Vec<(&'static str, f64)> {
        let values = [
            self.peak_tracking_error_rad,
            self.rms_tracking_error_rad,
            self.arrival_error_rad,
            self.overshoot_pct,
            self.settle_1pct_after_arrival_s,
            self.hold_excursion_rad,
            self.rise_time_s,
            self.settling_time_s,
            self.residual_strain_sigma,
            self.residual_strain,
            self.rms_tip_error_rad,
            self.peak_u_v,
        ];
        GOAL_NAMES
            .into_iter()
            .zip(values)
            .filter_map(|(k, v)| v.map(|v| (k, v)))
            .collect()
    }
}

/// One row of the table: a goal on one channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalRow {
    pub goal: &'static str,
    pub channel: String,
    /// `None`: undefined (not settled, no step, …), which fails.
    pub value: Option<f64>,
    /// Why `value` is undefined ("no step", "no move", "not settled", "no σ (--rig)", …);
    /// empty when defined.
    pub note: &'static str,
    pub bound: f64,
    pub pass: bool,
}

/// Check every stated goal on every channel it applies to: value ≤ bound passes.
pub fn check(metrics: &Metrics, goals: &Goals) -> Vec<GoalRow> {
    let mut rows = Vec::new();
    let mut push = |goal: &'static str, channel: &str, value: Option<f64>, why, bound| {
        rows.push(GoalRow {
            goal,
            channel: channel.into(),
            value,
            note: if value.is_some() { "" } else { why },
            bound,
            pass: value.is_some_and(|v| v <= bound),
        })
    };
    let moving = || metrics.joints.iter().filter(|j| j.hold.is_none());
    for (key, bound) in goals.entries() {
        match key {
            "peak_tracking_error_rad"
            | "rms_tracking_error_rad"
            | "arrival_error_rad"
            | "overshoot_pct"
            | "settle_1pct_after_arrival_s" => {
                for j in moving() {
                    let v = j
                        .worst_move
                        .as_ref()
                        .and_then(|w| w.worst.named().into_iter().find(|(n, _)| *n == key)?.1);
                    let why = if j.worst_move.is_none() {
                        "no move"
                    } else {
                        "not settled"
                    };
                    push(key, &j.joint, v, why, bound);
                }
            }
            "rise_time_s" | "settling_time_s" => {
                for j in moving() {
                    let s = j.worst.as_ref();
                    let v = match key {
                        "rise_time_s" => s.and_then(|s| s.rise_time),
                        _ => s.and_then(|s| s.settling_time),
                    };
                    let why = if s.is_none() { "no step" } else { "undefined" };
                    push(key, &j.joint, v, why, bound);
                }
            }
            "hold_excursion_rad" => {
                for j in &metrics.joints {
                    if let Some(h) = &j.hold {
                        push(key, &j.joint, Some(h.excursion_rad), "", bound);
                    }
                }
            }
            "rms_tip_error_rad" => {
                for j in &metrics.joints {
                    push(key, &j.joint, Some(j.rms_tip_error_rad), "", bound);
                }
            }
            "residual_strain" => {
                for s in &metrics.strains {
                    push(key, &s.name, s.rms, "undefined", bound);
                }
            }
            "residual_strain_sigma" => {
                for s in &metrics.strains {
                    let why = match (s.noise_sigma, s.after_arrival_rms) {
                        (None, _) => "no σ (--rig)",
                        (Some(_), None) => "no arrival",
                        _ => "σ = 0",
                    };
                    push(key, &s.name, s.residual_sigma, why, bound);
                }
            }
            _ => {
                for u in &metrics.inputs {
                    push(key, &u.name, Some(u.peak_abs_v), "", bound);
                }
            }
        }
    }
    rows
}

/// The table as aligned text, one row per goal and channel, and a final verdict line.
pub fn format_table(rows: &[GoalRow]) -> String {
    let mut s = format!(
        "{:<28} {:<16} {:>12} {:>12}  {}\n",
        "goal", "channel", "value", "bound", "result"
    );
    for r in rows {
        let value = r.value.map_or(r.note.to_string(), |v| format!("{v:.4e}"));
        s += &format!(
            "{:<28} {:<16} {:>12} {:>12.4e}  {}\n",
            r.goal,
            r.channel,
            value,
            r.bound,
            if r.pass { "pass" } else { "FAIL" }
        );
    }
    let failed = rows.iter().filter(|r| !r.pass).count();
    s += &if failed == 0 {
        format!("all {} goals met\n", rows.len())
    } else {
        format!("{failed} of {} goals FAILED\n", rows.len())
    };
    s
}
