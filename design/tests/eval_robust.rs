//! Robustness statistics: percentiles and worst case over trials.

#[path = "eval_support.rs"]
mod support;

use design::eval::{evaluate, percentile, stats_of, summarize};
use design::run::Run;

#[test]
fn percentiles_of_one_to_hundred() {
    let v: Vec<f64> = (1..=100).map(f64::from).collect();
    // Linear interpolation: p_q = 1 + 99 q.
    for q in [0.0, 0.25, 0.5, 0.9, 0.95, 0.99, 1.0] {
        assert!((percentile(&v, q).unwrap() - (1.0 + 99.0 * q)).abs() < 1e-12);
    }
    assert_eq!(percentile(&[], 0.5), None);
    // Shuffled input with undefined trials.
    let mut vals: Vec<Option<f64>> = (1..=100).rev().map(|k| Some(f64::from(k))).collect();
    let s = stats_of("x", &vals);
    assert_eq!(
        (s.worst, s.p50, s.mean),
        (Some(100.0), Some(50.5), Some(50.5))
    );
    vals.push(None);
    let s = stats_of("x", &vals);
    assert_eq!((s.defined, s.undefined, s.worst), (100, 1, None));
    assert_eq!(s.p90, Some(1.0 + 99.0 * 0.9));
}

#[test]
fn summarize_takes_the_worst_trial() {
    // Trials with increasing damping: overshoot falls, so the worst is the least damped trial.
    let trials: Vec<_> = [0.3, 0.5, 0.7]
        .iter()
        .map(|&zeta| {
            let csv = support::Synth {
                zeta,
                ..Default::default()
            }
            .csv();
            evaluate(&Run::parse(&csv, "trial.csv").unwrap()).unwrap()
        })
        .collect();
    let stats = summarize(&trials);
    let os = stats
        .iter()
        .find(|s| s.metric == "overshoot_pct[theta1]")
        .unwrap();
    let expect = 100.0 * (-std::f64::consts::PI * 0.3 / (1.0f64 - 0.09).sqrt()).exp();
    assert!((os.worst.unwrap() - expect).abs() < 1e-2, "{os:?}");
    assert_eq!(os.defined, 3);
    // Every scalar metric of the run appears once.
    let names: Vec<_> = stats.iter().map(|s| s.metric.as_str()).collect();
    for n in [
        "rise_time_s[theta1]",
        "settling_time_s[theta1]",
        "residual_strain_rms[sg1]",
        "peak_u_v[motor1]",
    ] {
        assert_eq!(
            names.iter().filter(|m| **m == n).count(),
            1,
            "{n} in {names:?}"
        );
    }
}
