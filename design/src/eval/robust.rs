//! Statistics of metrics over Monte-Carlo trials: worst case and percentiles.
//!
//! Percentiles interpolate linearly between order statistics: with the n defined values sorted,
//! p_q = v[i] + f·(v[i+1] − v[i]) where i + f = q·(n − 1). Every metric is "larger is worse",
//! so the worst is the maximum; trials where a metric is undefined (never settled) are counted
//! apart and make the worst `None`.

use super::Metrics;
use serde::Serialize;

/// Statistics of one metric over the trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricStats {
    pub metric: String,
    /// Trials where the metric was defined / undefined.
    pub defined: usize,
    pub undefined: usize,
    /// Largest value, `None` if some trial left it undefined (or none defined it).
    pub worst: Option<f64>,
    pub mean: Option<f64>,
    pub p50: Option<f64>,
    pub p90: Option<f64>,
    pub p95: Option<f64>,
    pub p99: Option<f64>,
}

/// The q-quantile (0 ≤ q ≤ 1) of sorted values by linear interpolation.
pub fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let x = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let i = x.floor() as usize;
    let f = x - i as f64;
    let next = sorted.get(i + 1).copied().unwrap_or(sorted[i]);
    Some(sorted[i] + f * (next - sorted[i]))
}

/// Statistics of one metric from its per-trial values.
pub fn stats_of(metric: &str, values: &[Option<f64>]) -> MetricStats {
    let mut v: Vec<f64> = values
        .iter()
        .flatten()
        .copied()
        .filter(|x| !x.is_nan())
        .collect();
    v.sort_by(f64::total_cmp);
    let undefined = values.len() - v.len();
    MetricStats {
        metric: metric.into(),
        defined: v.len(),
        undefined,
        worst: if undefined == 0 {
            v.last().copied()
        } else {
            None
        },
        mean: (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64),
        p50: percentile(&v, 0.5),
        p90: percentile(&v, 0.9),
        p95: percentile(&v, 0.95),
        p99: percentile(&v, 0.99),
    }
}

/// Statistics of every scalar metric over the trials, in the order of the first trial; a metric
/// missing from a trial counts as undefined there.
pub fn summarize(trials: &[Metrics]) -> Vec<MetricStats> {
    let per_trial: Vec<Vec<(String, Option<f64>)>> = trials.iter().map(Metrics::scalars).collect();
    let Some(first) = per_trial.first() else {
        return Vec::new();
    };
    first
        .iter()
        .map(|(name, _)| {
            let values: Vec<Option<f64>> = per_trial
                .iter()
                .map(|s| s.iter().find(|(n, _)| n == name).and_then(|(_, v)| *v))
                .collect();
            stats_of(name, &values)
        })
        .collect()
}

/// The statistics as an aligned text table.
pub fn format_stats(stats: &[MetricStats]) -> String {
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4e}"));
    let mut s = format!(
        "{:<32} {:>7} {:>11} {:>11} {:>11} {:>11} {:>11}\n",
        "metric", "undef", "worst", "p50", "p90", "p95", "p99"
    );
    for m in stats {
        s += &format!(
            "{:<32} {:>7} {:>11} {:>11} {:>11} {:>11} {:>11}\n",
            m.metric,
            m.undefined,
            f(m.worst),
            f(m.p50),
            f(m.p90),
            f(m.p95),
            f(m.p99)
        );
    }
    s
}
