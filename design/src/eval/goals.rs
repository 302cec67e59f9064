//! Design goals (`[goals]` of a design TOML) and the pass/fail table of a run against them.
//!
//! ```toml
//! [goals]
//! settling_time_s = 1.5      # 2 % settling time of every joint
//! overshoot_pct = 10.0       # overshoot of every joint
//! residual_strain = 2e-5     # RMS strain vibration after settling, every gauge
//! rms_tip_error_rad = 0.1    # RMS tip error over the run, every joint
//! peak_u_v = 9.5             # peak |u| of every input
//! rise_time_s = 0.8          # 10–90 % rise time of every joint
//! ```
//! Every key is optional; each present key gives one row per channel. The step goals (rise time,
//! overshoot, settling time) apply to the worst step of the run (every step must meet them). A
//! metric that is undefined (never settled, no 90 % crossing, a reference without any step)
//! fails its goal, and the table says why.

use super::{EvalError, Metrics};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The goals a design states; `None` keys are not checked.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Goals {
    pub settling_time_s: Option<f64>,
    pub overshoot_pct: Option<f64>,
    pub residual_strain: Option<f64>,
    pub rms_tip_error_rad: Option<f64>,
    pub peak_u_v: Option<f64>,
    pub rise_time_s: Option<f64>,
}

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

    /// The goals that are set, as `(key, bound)`.
    pub fn entries(&self) -> Vec<(&'static str, f64)> {
        [
            ("rise_time_s", self.rise_time_s),
            ("overshoot_pct", self.overshoot_pct),
            ("settling_time_s", self.settling_time_s),
            ("residual_strain", self.residual_strain),
            ("rms_tip_error_rad", self.rms_tip_error_rad),
            ("peak_u_v", self.peak_u_v),
        ]
        .into_iter()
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
    /// Why `value` is undefined: "no step" when the reference makes none, "undefined" otherwise;
    /// empty when defined.
    pub note: &'static str,
    pub bound: f64,
    pub pass: bool,
}

/// Check every stated goal on every channel it applies to: value ≤ bound passes.
pub fn check(metrics: &Metrics, goals: &Goals) -> Vec<GoalRow> {
    let mut rows = Vec::new();
    let mut push = |goal: &'static str, channel: &str, value: Option<f64>, stepless, bound| {
        rows.push(GoalRow {
            goal,
            channel: channel.into(),
            value,
            note: match (value, stepless) {
                (Some(_), _) => "",
                (None, true) => "no step",
                (None, false) => "undefined",
            },
            bound,
            pass: value.is_some_and(|v| v <= bound),
        })
    };
    for (key, bound) in goals.entries() {
        match key {
            "rise_time_s" | "overshoot_pct" | "settling_time_s" | "rms_tip_error_rad" => {
                for j in &metrics.joints {
                    let s = j.worst.as_ref();
                    let v = match key {
                        "rise_time_s" => s.and_then(|s| s.rise_time),
                        "overshoot_pct" => s.map(|s| s.overshoot_pct),
                        "settling_time_s" => s.and_then(|s| s.settling_time),
                        _ => Some(j.rms_tip_error_rad),
                    };
                    push(key, &j.joint, v, s.is_none(), bound);
                }
            }
            "residual_strain" => {
                for s in &metrics.strains {
                    push(key, &s.name, s.rms, false, bound);
                }
            }
            _ => {
                for u in &metrics.inputs {
                    push(key, &u.name, Some(u.peak_abs_v), false, bound);
                }
            }
        }
    }
    rows
}

/// The table as aligned text, one row per goal and channel, and a final verdict line.
pub fn format_table(rows: &[GoalRow]) -> String {
    let mut s = format!(
        "{:<18} {:<16} {:>12} {:>12}  {}\n",
        "goal", "channel", "value", "bound", "result"
    );
    for r in rows {
        let value = r.value.map_or(r.note.to_string(), |v| format!("{v:.4e}"));
        s += &format!(
            "{:<18} {:<16} {:>12} {:>12.4e}  {}\n",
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
