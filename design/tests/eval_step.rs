//! Step metrics against analytic responses.

#[path = "eval_support.rs"]
mod support;

use design::eval::{
    Goals, StepSegment, check, evaluate, format_table, step_metrics, step_responses, step_segments,
    worst_step,
};
use design::run::{Run, RunRow, RunWriter};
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

/// First-order response y' = (r − y)/τ to a piecewise-constant reference, exact per plateau.
fn first_order_of(t: &[f64], r: &[f64], tau: f64) -> Vec<f64> {
    let mut y = vec![0.0; t.len()];
    let (mut y_at, mut t_at, mut r_now) = (0.0, t[0], r[0]);
    for k in 0..t.len() {
        if r[k] != r_now {
            y_at = r_now + (y_at - r_now) * (-(t[k] - t_at) / tau).exp();
            (t_at, r_now) = (t[k], r[k]);
        }
        y[k] = r_now + (y_at - r_now) * (-(t[k] - t_at) / tau).exp();
    }
    y
}

/// The out-and-back test reference is out (0.5 rad) during [0.5, 2) s, back at 0 otherwise.
fn out(t: f64) -> bool {
    (0.5 - 1e-9..2.0 - 1e-9).contains(&t)
}

#[test]
fn out_and_back_is_two_steps_with_their_own_metrics() {
    // 0 → 0.5 at 0.5 s → 0 at 2 s: net step 0. Each step is a first-order response from rest.
    let (tau, dt) = (0.1, 1e-3);
    let t = grid(3500, dt);
    let r: Vec<f64> = t.iter().map(|&t| if out(t) { 0.5 } else { 0.0 }).collect();
    let y = first_order_of(&t, &r, tau);
    let steps = step_responses(&t, &r, &y, 0.02);
    assert_eq!(steps.len(), 2, "{steps:?}");
    for (s, (at, to)) in steps.iter().zip([(0.5, 0.5), (2.0, 0.0)]) {
        assert!((s.t_step - at).abs() < 1e-9 && s.r_final == to, "{s:?}");
        assert!(
            (s.rise_time.unwrap() - tau * 9f64.ln()).abs() < 1e-4,
            "{s:?}"
        );
        assert!(
            (s.settling_time.unwrap() - tau * 50f64.ln()).abs() < 1e-4,
            "{s:?}"
        );
        assert_eq!(s.overshoot_pct, 0.0);
    }
    let w = worst_step(&steps).unwrap();
    assert_eq!((w.steps, w.overshoot_pct), (2, 0.0));
    // The run as a whole: the segmentation is what `evaluate` reports.
    let m = evaluate(&Run::parse(&run_csv(&t, &r, &y, |_| 0.0), "ob.csv").unwrap()).unwrap();
    assert_eq!(m.joints[0].steps, steps);
    assert_eq!(m.joints[0].worst, Some(w));
}

#[test]
fn a_sequence_of_steps_reports_each_and_the_worst() {
    // 0 → 0.5 (ζ = 0.3) then 0.5 → 0.2 (ζ = 0.6): the overshoot of each is the analytic one of
    // its own step; the worst is the first's, and the settling time the slower one.
    let (omega, dt) = (20.0, 1e-3);
    let t = grid(4000, dt);
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 2.0 - 1e-9 {
                0.5 * second_order(t, 0.3, omega)
            } else {
                0.5 - 0.3 * second_order(t - 2.0, 0.6, omega)
            }
        })
        .collect();
    let r: Vec<f64> = t
        .iter()
        .map(|&t| if t < 2.0 - 1e-9 { 0.5 } else { 0.2 })
        .collect();
    let steps = step_responses(&t, &r, &y, 0.02);
    assert_eq!(steps.len(), 2, "{steps:?}");
    let os = |z: f64| 100.0 * (-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp();
    // The first step's response has not fully decayed at 2 s: 1e-4 of the step is left.
    assert!((steps[0].overshoot_pct - os(0.3)).abs() < 1e-3, "{steps:?}");
    assert!((steps[1].overshoot_pct - os(0.6)).abs() < 0.1, "{steps:?}");
    let w = worst_step(&steps).unwrap();
    assert_eq!(w.overshoot_pct, steps[0].overshoot_pct);
    assert_eq!(
        w.settling_time,
        Some(
            steps[0]
                .settling_time
                .unwrap()
                .max(steps[1].settling_time.unwrap())
        )
    );
}

#[test]
fn noise_at_the_start_of_a_hold_is_not_a_step() {
    // A hold at the first measurement (which differs from the true position by noise), then a
    // 0.5 rad step: one step, not two.
    let (tau, dt) = (0.1, 1e-3);
    let t = grid(2000, dt);
    let r: Vec<f64> = t
        .iter()
        .map(|&t| if t < 0.5 - 1e-9 { 1e-5 } else { 0.5 })
        .collect();
    let y = first_order_of(&t, &r, tau);
    let segs = step_segments(&r, 0.0);
    assert_eq!(
        segs,
        vec![StepSegment {
            start: 499,
            plateau: 500,
            end: 2000
        }]
    );
    assert_eq!(step_responses(&t, &r, &y, 0.02).len(), 1);
}

#[test]
fn a_reference_that_never_rests_has_no_step_and_fails_step_goals_saying_so() {
    let t = grid(3000, 1e-3);
    let r: Vec<f64> = t.iter().map(|&t| 0.3 * (3.0 * t).sin()).collect();
    let y: Vec<f64> = t.iter().map(|&t| 0.3 * (3.0 * t - 0.1).sin()).collect();
    assert!(step_segments(&r, 0.0).is_empty());
    let m = evaluate(&Run::parse(&run_csv(&t, &r, &y, |_| 0.0), "sine.csv").unwrap()).unwrap();
    assert!(m.joints[0].steps.is_empty() && m.joints[0].worst.is_none());
    let g = Goals::parse(
        "[goals]\novershoot_pct = 10.0\nrise_time_s = 1.0\nrms_tip_error_rad = 1.0\n",
        "d",
    )
    .unwrap();
    let rows = check(&m, &g);
    // Overshoot is a metric of a planned move (docs/evaluation.md): a sine has none either.
    assert_eq!(
        (rows[0].goal, rows[0].value, rows[0].note, rows[0].pass),
        ("overshoot_pct", None, "no move", false)
    );
    assert_eq!(
        (rows[1].goal, rows[1].value, rows[1].note, rows[1].pass),
        ("rise_time_s", None, "no step", false)
    );
    assert!(rows[2].pass);
    assert!(format_table(&rows).contains("no step"));
}

#[test]
fn residual_strain_is_measured_per_settled_plateau() {
    // Out and back; the strain carries a different static bending on each plateau (gravity) and
    // a decaying vibration after each step. The window is where the response has settled, and
    // each piece is measured about its own mean: a pure bias step contributes nothing.
    let (tau, dt) = (0.1, 1e-3);
    let t = grid(3500, dt);
    let r: Vec<f64> = t.iter().map(|&t| if out(t) { 0.5 } else { 0.0 }).collect();
    let y = first_order_of(&t, &r, tau);
    let bias = |t: f64| if out(t) { 4e-3 } else { 1e-3 };
    let m = evaluate(&Run::parse(&run_csv(&t, &r, &y, bias), "b.csv").unwrap()).unwrap();
    let s = &m.strains[0];
    assert!(
        (s.from_s.unwrap() - (0.5 + tau * 50f64.ln())).abs() < 2e-3,
        "{s:?}"
    );
    assert!(s.rms.unwrap() < 1e-15 && s.peak.unwrap() < 1e-15, "{s:?}");
    // A vibration e^{−(t−t_s)/τ_v} sin after each step: the peak is the envelope at the first
    // settled sample of either plateau.
    let tv = 0.05;
    let vib = |t: f64| {
        let ts = if t >= 2.0 - 1e-9 { 2.0 } else { 0.5 };
        if t < 0.5 - 1e-9 {
            0.0
        } else {
            1e-4 * (-(t - ts) / tv).exp() * (200.0 * t).sin()
        }
    };
    let m = evaluate(&Run::parse(&run_csv(&t, &r, &y, vib), "v.csv").unwrap()).unwrap();
    let env = 1e-4 * (-tau * 50f64.ln() / tv).exp();
    let p = m.strains[0].peak.unwrap();
    assert!(p <= 1.2 * env && p > 0.3 * env, "{p} vs envelope {env}");
}

/// A 1DOF run of the given reference, tip angle and strain (schema of `eval_support`).
fn run_csv(t: &[f64], r: &[f64], y: &[f64], strain: impl Fn(f64) -> f64) -> String {
    let mut w = RunWriter::new(Vec::new(), support::schema_1dof()).unwrap();
    for k in 0..t.len() {
        w.write_row(&RunRow {
            t: t[k],
            refs: &[r[k]],
            unshaped: &[],
            y: &[y[k], 0.0, strain(t[k])],
            u: &[0.0],
            xhat: &[y[k], 0.0],
            yc: &[y[k], 0.0],
            truth: &[],
            sched: &[0.0],
            fault: 0,
            payload_est: 0.0,
            payload_conf: 0.0,
        })
        .unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

#[test]
fn start_up_sag_is_not_a_step_but_a_step_at_zero_is() {
    // A vertical arm starts 0.02 rad below a `hold` reference and relaxes, then steps by 0.5:
    // one step. A reference that jumps at t = 0 and returns at 2 s: two steps.
    let (tau, dt) = (0.1, 1e-3);
    let t = grid(3500, dt);
    let r: Vec<f64> = t
        .iter()
        .map(|&t| if t < 0.5 - 1e-9 { 0.0 } else { 0.5 })
        .collect();
    let mut y = first_order_of(&t, &r, tau);
    for (yk, tk) in y.iter_mut().zip(&t) {
        *yk -= 0.02 * (-tk / tau).exp();
    }
    let steps = step_responses(&t, &r, &y, 0.02);
    assert_eq!(steps.len(), 1, "{steps:?}");
    assert!((steps[0].t_step - 0.5).abs() < 1e-9);
    let r: Vec<f64> = t
        .iter()
        .map(|&t| if t < 2.0 - 1e-9 { 0.5 } else { 0.0 })
        .collect();
    let y = first_order_of(&t, &r, tau);
    let steps = step_responses(&t, &r, &y, 0.02);
    assert_eq!(steps.len(), 2, "{steps:?}");
    assert_eq!((steps[0].t_step, steps[0].r_final), (0.0, 0.5));
}
