//! Evaluation of runs: tracking of the planned moves, regulation of held joints, step metrics,
//! vibration, effort, goals and robustness statistics.
//!
//! ```
//! use design::eval::step_metrics;
//! // A sampled first-order step 1 − e^{−t/τ}: rise time τ·ln 9, 2 % settling τ·ln 50.
//! let tau = 0.2;
//! let t: Vec<f64> = (0..2000).map(|k| k as f64 * 1e-3).collect();
//! let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t / tau).exp()).collect();
//! let m = step_metrics(&t, &vec![1.0; t.len()], &y, 0.02).unwrap();
//! assert!((m.rise_time.unwrap() - tau * 9f64.ln()).abs() < 1e-5);
//! assert!((m.settling_time.unwrap() - tau * 50f64.ln()).abs() < 1e-5);
//! ```

mod error;
mod goals;
mod metrics;
mod moves;
pub mod report;
mod robust;
mod step;

pub use error::EvalError;
pub use goals::{GOAL_NAMES, GoalRow, Goals, check, format_table};
pub use metrics::{
    InputMetrics, JointMetrics, Metrics, SETTLING_BAND, SHAPED_FRACTION, StrainMetrics, TipSource,
    evaluate, evaluate_with, gauge_noise, is_strain, tip_columns,
};
pub use moves::{
    ARRIVAL_BAND, HOLD_OFFSET_RAD, HoldMetrics, MoveMetrics, Tracking, WorstMove, is_hold,
    move_metrics, worst_move,
};
pub use robust::{MetricStats, format_stats, percentile, stats_of, summarize};
pub use step::{
    MIN_PLATEAU, MIN_STEP_FRACTION, StepMetrics, StepSegment, WorstStep, step_metrics,
    step_responses, step_segments, worst_step,
};
