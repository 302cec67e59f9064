//! Gain, phase and disk margins against closed forms and against the closed-loop eigenvalues,
//! on loops whose phase starts at or below −180° (integral action), where reading the margins
//! off an unwrapped phase curve goes wrong.

use design::plot::{
    DiscreteLoop, Margins, bode_data, closed_loop_stable, log_grid, margins, poles,
};
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// Controllable canonical form of k·(Σ num_i z^{m−i}) / (zⁿ + Σ den_i z^{n−i}), num of length n.
fn tf(k: f64, num: &[f64], den: &[f64], ts: f64) -> DiscreteLoop {
    let n = den.len();
    let mut a = DMatrix::zeros(n, n);
    for j in 0..n {
        a[(0, j)] = -den[j];
    }
    for i in 1..n {
        a[(i, i - 1)] = 1.0;
    }
    let mut b = DMatrix::zeros(n, 1);
    b[(0, 0)] = 1.0;
    let pad = n - num.len();
    let c = DMatrix::from_fn(1, n, |_, j| if j < pad { 0.0 } else { k * num[j - pad] });
    DiscreteLoop::new(a, b, c, 0.0, ts).unwrap()
}

fn margins_of(l: &DiscreteLoop) -> Margins {
    margins(l, &bode_data(l, &log_grid(l.ts, 800)))
}

/// Spectral radius of the closed loop of g·L.
fn rho(l: &DiscreteLoop, g: f64) -> f64 {
    poles(&(&l.a - &l.b * &l.c * g))
        .iter()
        .map(|p| p.norm())
        .fold(0.0, f64::max)
}

/// The margins bracket the stable gains: just inside stable, just outside not.
fn assert_brackets_stable_gains(l: &DiscreteLoop, m: &Margins, what: &str) {
    assert!(m.closed_loop_stable && rho(l, 1.0) < 1.0, "{what}: {m:?}");
    if let Some(g) = m.gain_margin {
        assert!(g > 1.0, "{what}: upper gain margin {g}");
        assert!(
            rho(l, g * (1.0 - 1e-6)) < 1.0 && rho(l, g * (1.0 + 1e-6)) > 1.0,
            "{what}: {g}"
        );
    }
    if let Some(g) = m.lower_gain_margin {
        assert!(g < 1.0, "{what}: lower gain margin {g}");
        assert!(
            rho(l, g * (1.0 + 1e-6)) < 1.0 && rho(l, g * (1.0 - 1e-6)) > 1.0,
            "{what}: {g}"
        );
    }
}

#[test]
fn double_integrator_with_lead_closed_form() {
    // L = k(z − a)/(z − 1)²: the phase starts at −180°. On z = e^{jθ},
    // L = −k(1 − a cos θ + j a sin θ)/(4 sin²(θ/2)): real only at θ = π, where L = −k(1 + a)/4,
    // so GM = 4/(k(1 + a)) (Jury: stable iff 0 < k(1 + a) < 4, ka < 2) and no lower limit.
    // |L| = 1 where 4c² + (2ak² − 8)c + 4 − k²(1 + a²) = 0 (c = cos θ), and there
    // PM = atan2(a sin θ, 1 − a cos θ).
    let ts = 1e-3;
    for (k, a) in [(0.05, 0.8), (0.2, 0.8), (0.01, 0.95), (0.5, 0.3)] {
        let l = tf(k, &[1.0, -a], &[-2.0, 1.0], ts);
        let m = margins_of(&l);
        let gm = 4.0 / (k * (1.0 + a));
        assert!(
            (m.gain_margin.unwrap() - gm).abs() < 1e-9 * gm,
            "k={k} a={a}: {m:?}"
        );
        assert!((m.phase_crossover_rad_s.unwrap() - PI / ts).abs() < 1e-6 / ts);
        assert_eq!(m.lower_gain_margin, None, "k={k} a={a}: {m:?}");
        let (qa, qb, qc) = (4.0, 2.0 * a * k * k - 8.0, 4.0 - k * k * (1.0 + a * a));
        let c = (-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let c = if c.abs() <= 1.0 {
            c
        } else {
            (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa)
        };
        let th = c.acos();
        let pm = (a * th.sin()).atan2(1.0 - a * th.cos()).to_degrees();
        assert!(
            (m.gain_crossover_rad_s.unwrap() - th / ts).abs() < 1e-7 * th / ts,
            "{m:?}"
        );
        assert!(
            (m.phase_margin_deg.unwrap() - pm).abs() < 1e-7,
            "{m:?} vs PM {pm}"
        );
        assert_brackets_stable_gains(&l, &m, &format!("k={k} a={a}"));
        // The Bode phase starts on the −180° branch, not at +180°.
        let b = bode_data(&l, &log_grid(ts, 800));
        assert!((b.phase_deg[0] + 180.0).abs() < 5.0, "{}", b.phase_deg[0]);
    }
}

#[test]
fn conditionally_stable_triple_integrator_has_two_gain_margins() {
    // L = k(z − a)²/(z − 1)³ (an integrator behind a double integrator with a double lead): the
    // phase starts at −270°, rises above −180° and falls back. The curve crosses the negative
    // real axis twice: once with |L| > 1 (lowering the gain destabilises) and once with
    // |L| < 1. A phase-curve reading reports the first as a negative "gain margin"; here it is
    // the lower gain margin, and both are the gains where a closed-loop pole reaches |z| = 1.
    for (k, a) in [(0.1, 0.9), (0.3, 0.9), (0.03, 0.97)] {
        let l = tf(k, &[1.0, -2.0 * a, a * a], &[-3.0, 3.0, -1.0], 1e-3);
        let m = margins_of(&l);
        let what = format!("k={k} a={a}");
        assert!(
            m.gain_margin.unwrap() > 1.0 && m.gain_margin_db.unwrap() > 0.0,
            "{what}: {m:?}"
        );
        let low = m.lower_gain_margin.unwrap();
        assert!(
            low < 1.0 && m.lower_gain_margin_db.unwrap() < 0.0,
            "{what}: {m:?}"
        );
        assert!(m.lower_phase_crossover_rad_s.unwrap() < m.phase_crossover_rad_s.unwrap());
        assert_brackets_stable_gains(&l, &m, &what);
        assert!(m.phase_margin_deg.unwrap() > 0.0, "{what}: {m:?}");
        let b = bode_data(&l, &log_grid(1e-3, 800));
        assert!(
            (b.phase_deg[0] + 270.0).abs() < 5.0,
            "{what}: {}",
            b.phase_deg[0]
        );
    }
}

#[test]
fn disk_margin_of_a_delayed_gain_closed_form() {
    // L = k z⁻¹, 0 < k < 1: |L| = k < 1 (no gain crossover), L = −k at Nyquist: GM = 1/k.
    // |(1 − L)/(1 + L)| peaks there at (1 + k)/(1 − k): α = 2(1 − k)/(1 + k), whose disk
    // gain bound (2 + α)/(2 − α) = 1/k equals the classical margin; phase ±2·atan(α/2).
    for k in [0.1, 0.5, 0.9] {
        let l = tf(k, &[1.0], &[0.0], 1e-2);
        let m = margins_of(&l);
        assert_eq!(m.gain_crossover_rad_s, None);
        assert!((m.gain_margin.unwrap() - 1.0 / k).abs() < 1e-12, "{m:?}");
        let alpha = 2.0 * (1.0 - k) / (1.0 + k);
        assert!(
            (m.disk_margin.unwrap() - alpha).abs() < 1e-9,
            "k={k}: {m:?}"
        );
        assert!((m.disk_gain_margin_db.unwrap() - 20.0 * (1.0 / k).log10()).abs() < 1e-7);
        let pm = 2.0 * (alpha / 2.0).atan().to_degrees();
        assert!((m.disk_phase_margin_deg.unwrap() - pm).abs() < 1e-7);
        assert!((m.disk_margin_rad_s.unwrap() - PI / 1e-2).abs() < 1e-3);
    }
}

#[test]
fn an_unstable_loop_is_flagged_and_has_no_disk_margin() {
    // (z − 1)² + k(z − a) with k(1 + a) > 4: unstable.
    let l = tf(3.0, &[1.0, -0.8], &[-2.0, 1.0], 1e-3);
    assert!(!closed_loop_stable(&l));
    let m = margins_of(&l);
    assert!(!m.closed_loop_stable && m.disk_margin.is_none(), "{m:?}");
    // Its "margin" is the factor back to the boundary, below 1.
    assert!(
        (m.lower_gain_margin.unwrap() - 4.0 / (3.0 * 1.8)).abs() < 1e-9,
        "{m:?}"
    );
}

#[test]
fn default_1dof_integral_loop_margins_bracket_the_stable_gains() {
    // The shipped LQG design (estimator with disturbance states, state feedback, integral
    // action) broken at the motor input: the loop has two poles at z = 1, its phase starts at
    // −180°, and the margins must still be the gains where the closed loop loses stability.
    let cfg = |f: &str| {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../configs")
            .join(f)
    };
    let mut d = design::synth::Design::load(&cfg("design-1dof.toml")).unwrap();
    d.axes = Some(vec![ctl::Axis {
        var: ctl::AxisVar::Payload,
        grid: vec![0.1],
    }]);
    // The weights the file had before the model feedforward (q_p 400, q_v 1, q_i 1e-3, q_w 1e-4):
    // the loop whose shape the assertions below describe. Since the gear has an efficiency η
    // With the gear's efficiency η a volt of u gives η of the torque it gave: r = η² weighs the same torque as
    // r = 1 did (with r = 1 on η = 0.75 the phase margin is 98.7°).
    use design::synth::{PerItem, ProcessNoise};
    let eta = model::load_rig(&cfg("rig1dof-horizontal.toml"))
        .unwrap()
        .joints[0]
        .motor
        .gear_efficiency;
    (d.q_p, d.q_v, d.q_i, d.r) = (
        PerItem::Scalar(400.0),
        PerItem::Scalar(1.0),
        PerItem::Scalar(1e-3),
        PerItem::Scalar(eta * eta),
    );
    d.q_w = ProcessNoise::Velocity(1e-4);
    let art = design::synth::synth_rig(&cfg("rig1dof-horizontal.toml"), &d)
        .unwrap()
        .artifact;
    assert_eq!(design::plot::disturbance_states(&art), 1);
    let l = design::plot::artifact_loop(&art, 0, 0).unwrap();
    let m = margins_of(&l);
    eprintln!("{m:?}");
    assert_brackets_stable_gains(&l, &m, "design-1dof");
    assert!(m.gain_margin_db.unwrap() > 0.0, "{m:?}");
    let pm = m.phase_margin_deg.unwrap();
    assert!(pm > 0.0 && pm < 90.0, "{m:?}");
    // The disk margin is the more cautious bound on both.
    let a = m.disk_margin.unwrap();
    assert!(
        a > 0.0 && m.disk_phase_margin_deg.unwrap() <= pm + 1e-9,
        "{m:?}"
    );
    // Conditionally stable: the phase starts below −180° (lags of the estimator and the
    // tacho loop) and rises through −180° where |L| ≫ 1, the lower gain margin. The unwrapped
    // Bode phase is on the branch that shows exactly that.
    let low = m.lower_phase_crossover_rad_s.unwrap();
    assert!(m.lower_gain_margin_db.unwrap() < -6.0 && low < m.gain_crossover_rad_s.unwrap());
    let b = bode_data(&l, &log_grid(l.ts, 800));
    assert!(
        b.phase_deg[0] < -180.0 && b.phase_deg[0] > -270.0,
        "{}",
        b.phase_deg[0]
    );
    let k = b.omega.partition_point(|&w| w < low);
    assert!(
        b.phase_deg[k - 1] < -180.0 && b.phase_deg[k] >= -180.0,
        "{:?}",
        &b.phase_deg[k - 1..=k]
    );
}
