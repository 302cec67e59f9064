//! Errors of evaluation.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum EvalError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// The design file is not valid TOML or `[goals]` has an unknown key or a non-number.
    #[error("{path}: {message}")]
    Toml { path: String, message: String },
    #[error("{path}: no [goals] table (keys: {})", super::goals::GOAL_NAMES.join(", "))]
    NoGoals { path: String },
    #[error("{path}: [goals] {key} = {value}: expected a finite number ≥ 0")]
    BadGoal {
        path: String,
        key: &'static str,
        value: f64,
    },
    #[error("{path}: {samples} samples, at least 3 are needed to evaluate a run")]
    TooShort { path: String, samples: usize },
    /// A joint has a reference but no controlled tip angle.
    #[error("{path}: missing column: joint {index} (`{joint}`) has no tip angle `yc_<name> [rad]`")]
    NoTip {
        path: String,
        joint: String,
        index: usize,
    },
}
