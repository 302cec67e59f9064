//! Step metrics against analytic responses.

#[path = "eval_support.rs"]
mod support;

use design::eval::step_metrics;
use support::second_order;

fn grid(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|k| k as f64 * dt).collect()
}

#[test]
fn first_order_rise_settling_no_overshoot() {
    // y = 1 − e^{−t/τ}: e = 0.1 at τ ln(10/9), 0.9 at τ ln 10, |e − 1| = 0.02 at τ ln 50.
    for (tau, dt) in [(0.2, 1e-3), (0.05, 2e-3), (1.0, 1e-2)] {
        let t = grid((12.0 * tau / dt) as usize, dt);
        let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t / tau).exp()).collect();
        let m = step_metrics(&t, &vec![1.0; t.len()], &y, 0.02).unwrap();
        // Linear interpolation between samples: error O(dt²/τ).
        let tol = 2.0 * dt * dt / tau;
        assert!(
            (m.rise_time.unwrap() - tau * 9f64.ln()).abs() < tol,
            "{m:?}"
        );
        assert!(
            (m.settling_time.unwrap() - tau * 50f64.ln()).abs() < tol,
            "{m:?}"
        );
        assert_eq!(m.overshoot_pct, 0.0);
        assert_eq!(m.peak_time, None);
    }
}

#[test]
fn second_order_overshoot_and_peak_time() {
    for zeta in [0.1, 0.3, 0.5, 0.7] {
        let (omega, dt) = (10.0, 1e-3);
        let t = grid(4000, dt);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 2.0 * second_order(t, zeta, omega))
            .collect();
        let m = step_metrics(&t, &vec![2.0; t.len()], &y, 0.02).unwrap();
        let os = 100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        let tp = std::f64::consts::PI / (omega * (1.0 - zeta * zeta).sqrt());
        // Parabolic peak refinement: value error O((ω dt)³), time error well below dt.
        assert!(
            (m.overshoot_pct - os).abs() < 1e-3,
            "ζ={zeta}: {} vs {os}",
            m.overshoot_pct
        );
        assert!(
            (m.peak_time.unwrap() - tp).abs() < 0.1 * dt,
            "ζ={zeta}: {:?} vs {tp}",
            m.peak_time
        );
        // Settling lies between the envelope bounds −ln(0.02√(1−ζ²))/(ζω) ± one period.
        let env = -(0.02 * (1.0 - zeta * zeta).sqrt()).ln() / (zeta * omega);
        let ts = m.settling_time.unwrap();
        assert!(
            ts <= env + dt && ts > env - 2.0 * tp,
            "ζ={zeta}: ts {ts}, envelope {env}"
        );
    }
}

#[test]
fn delayed_negative_step_measured_from_the_step() {
    // The reference steps from 1 to −1 at t = 0.5 s: times are relative to the step, the
    // amplitude is the change.
    let (tau, dt) = (0.1, 1e-3);
    let t = grid(2500, dt);
    let r: Vec<f64> = t
        .iter()
        .map(|&t| if t < 0.5 - 1e-12 { 1.0 } else { -1.0 })
        .collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 0.5 {
                1.0
            } else {
                -1.0 + 2.0 * (-(t - 0.5) / tau).exp()
            }
        })
        .collect();
    let m = step_metrics(&t, &r, &y, 0.02).unwrap();
    assert!((m.t_step - 0.5).abs() < 1e-9);
    assert!(
        (m.rise_time.unwrap() - tau * 9f64.ln()).abs() < 1e-4,
        "{m:?}"
    );
    assert!(
        (m.settling_time.unwrap() - tau * 50f64.ln()).abs() < 1e-4,
        "{m:?}"
    );
}

#[test]
fn unsettled_and_stepless_responses_are_undefined() {
    let t = grid(1000, 1e-3);
    // Still rising at the end (τ = 10 s over 1 s): no 90 % crossing, not settled.
    let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t / 10.0).exp()).collect();
    let m = step_metrics(&t, &vec![1.0; t.len()], &y, 0.02).unwrap();
    assert_eq!(m.rise_time, None);
    assert_eq!(m.settling_time, None);
    // Already at the reference: no step.
    assert_eq!(
        step_metrics(&t, &vec![1.0; t.len()], &vec![1.0; t.len()], 0.02),
        None
    );
    assert_eq!(step_metrics(&t[..2], &[1.0, 1.0], &[0.0, 0.5], 0.02), None);
}
