//! The payload estimator in the controller: it recovers the frequency of a simulated mode,
//! drives the schedule rate-limited, holds without excitation, and yields to an override until
//! released. The plant here is a single base-excited mode, s̈ + 2ζω ṡ + ω² s = b·θ̈, integrated
//! finely (the nonlinear rig is in tests/payload.rs of the workspace).

use ctl::testing::{ArtifactBuilder, payload_estimation};
use ctl::{AxisVar, Controller};

const TS: f64 = 0.001;
/// The schedule's payload grid; the estimator's table is finer (41 points), as `design synth`
/// makes it, so that its linear interpolation of ω²(m) is accurate.
const PAYLOADS: [f64; 5] = [0.0, 0.1, 0.2, 0.3, 0.4];
/// ω² = k/(m0 + m_p): a tip mass on a spring.
fn omega2(m: f64) -> f64 {
    400.0 * 0.05 / (0.05 + m)
}

/// How close the schedule follows the estimate: `SCHEDULE_RESOLUTION` of the table's 0–0.4 kg.
const FOLLOW: f64 = ctl::payload::SCHEDULE_RESOLUTION * 0.4 + 1e-12;

fn controller() -> Controller {
    let masses: Vec<f64> = (0..41).map(|k| 0.01 * k as f64).collect();
    let table: Vec<f64> = masses.iter().map(|&m| omega2(m)).collect();
    let mut e = payload_estimation(1, &[0], &masses, &table, TS);
    e.start = 0.1;
    let a = ArtifactBuilder::new(2, 1, 2, 1)
        .ts(TS)
        .axis(AxisVar::Payload, &PAYLOADS)
        .payload_estimator(e)
        .build();
    Controller::new(&a).unwrap()
}

/// Measurements [θ̇, s] of the mode at payload `m` under the hub rate `rate(t)`, from t0 for
/// `n` samples, continuing the state `x` = (s, ṡ).
fn drive(
    c: &mut Controller,
    m: f64,
    x: &mut (f64, f64),
    t0: f64,
    n: usize,
    rate: impl Fn(f64) -> f64,
) -> Vec<(f64, f64)> {
    let (w2, zeta) = (omega2(m), 0.1);
    let sub = 20;
    let h = TS / sub as f64;
    let mut u = [0.0];
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = t0 + k as f64 * TS;
        c.step(&[rate(t), x.0], &[0.0], &mut u).unwrap();
        out.push((c.payload_estimate(), c.payload()));
        for i in 0..sub {
            let tt = t + i as f64 * h;
            let acc = (rate(tt + 1e-6) - rate(tt - 1e-6)) / 2e-6;
            let sdd = -w2 * x.0 - 2.0 * zeta * w2.sqrt() * x.1 + 0.5 * acc;
            x.1 += h * sdd;
            x.0 += h * x.1;
        }
    }
    out
}

/// A smooth rest-to-rest move of the hub: rate = A·sin²(πt/T) for t < T, then 0.
fn bump(t: f64) -> f64 {
    if (0.0..0.4).contains(&t) {
        2.0 * (std::f64::consts::PI * t / 0.4).sin().powi(2)
    } else {
        0.0
    }
}

#[test]
fn the_fitted_frequency_gives_the_payload_and_the_schedule_follows_rate_limited() {
    for truth in [0.05, 0.25, 0.35] {
        let mut c = controller();
        let mut x = (0.0, 0.0);
        let out = drive(&mut c, truth, &mut x, 0.0, 3000, bump);
        let (est, sched) = out[out.len() - 1];
        assert!(
            (est - truth).abs() < 0.02 * truth.max(0.1),
            "truth {truth}: {est}"
        );
        assert!(
            (sched - est).abs() <= FOLLOW,
            "the schedule reached the estimate: {sched} for {est}"
        );
        // Rate limit: the scheduled payload never moved faster than rate_max (range per s).
        let max_step = out
            .windows(2)
            .map(|w| (w[1].1 - w[0].1).abs())
            .fold(0.0, f64::max);
        assert!(max_step <= 0.4 * TS * (1.0 + 1e-9), "step {max_step}");
    }
}

#[test]
fn without_excitation_the_estimate_is_held() {
    let mut c = controller();
    let mut x = (0.0, 0.0);
    // A move, then the mode rings down below the excitation threshold within the 8 s.
    drive(&mut c, 0.25, &mut x, 0.0, 8000, bump);
    let held = c.payload_estimate();
    assert!((held - 0.25).abs() < 0.01, "{held}");
    // Rest: a ripple far below the threshold, for 10 s.
    let out = drive(&mut c, 0.25, &mut x, 8.0, 10_000, |t| {
        1e-6 * (t * 50.0).sin()
    });
    assert!(
        out.iter().all(|&(e, _)| e == held),
        "the estimate moved at rest"
    );
    assert!(!c.payload_estimator().unwrap().excited());
}

#[test]
fn an_override_fixes_the_payload_and_a_release_hands_it_back() {
    let mut c = controller();
    let mut x = (0.0, 0.0);
    c.set_payload(0.4).unwrap();
    let out = drive(&mut c, 0.05, &mut x, 0.0, 3000, bump);
    assert!(out.iter().all(|&(_, p)| p == 0.4), "the override holds");
    assert!(c.payload_overridden());
    // The estimator kept fitting during the override.
    assert!((c.payload_estimate() - 0.05).abs() < 0.01);
    c.release_payload();
    let out = drive(&mut c, 0.05, &mut x, 3.0, 2000, |_| 0.0);
    assert!(!c.payload_overridden());
    // Released: it moves back to the estimate, rate-limited (0.4 kg/s), bumpless.
    assert!((out[0].1 - 0.4).abs() <= 0.4 * TS + 1e-12);
    assert!((out[out.len() - 1].1 - c.payload_estimate()).abs() <= FOLLOW);
}

#[test]
fn bad_estimator_parameters_are_refused_with_the_field_named() {
    let table: Vec<f64> = PAYLOADS.iter().map(|&m| omega2(m)).collect();
    let good = payload_estimation(1, &[0], &PAYLOADS, &table, TS);
    let cases: Vec<(ctl::PayloadEstimation, &str)> = vec![
        (
            ctl::PayloadEstimation {
                strain: 9,
                ..good.clone()
            },
            "payload_estimator.strain",
        ),
        (
            ctl::PayloadEstimation {
                rates: vec![],
                ..good.clone()
            },
            "payload_estimator.rates",
        ),
        (
            ctl::PayloadEstimation {
                forgetting: 1.5,
                ..good.clone()
            },
            "payload_estimator.forgetting",
        ),
        (
            ctl::PayloadEstimation {
                sigma_ok: f64::NAN,
                ..good.clone()
            },
            "payload_estimator.sigma_ok",
        ),
        (
            ctl::PayloadEstimation {
                table_omega2: vec![1.0, 2.0, 3.0, 4.0, 5.0],
                ..good.clone()
            },
            "strictly decreasing",
        ),
        (
            ctl::PayloadEstimation {
                start: 1.0,
                ..good.clone()
            },
            "payload_estimator.start",
        ),
        (
            // Two θ_b2 rows need twice the entries.
            ctl::PayloadEstimation {
                table_theta: vec![-1.0, 1.0],
                ..good.clone()
            },
            "one entry per (angle, payload)",
        ),
        (
            ctl::PayloadEstimation {
                table_theta: vec![1.0, -1.0],
                table_omega2: [table.clone(), table.clone()].concat(),
                ..good.clone()
            },
            "payload_estimator.table_theta[1]",
        ),
        (
            ctl::PayloadEstimation {
                table_theta: vec![-1.0, 1.0],
                table_omega2: [table.clone(), table.clone()].concat(),
                theta_measurement: 7,
                ..good.clone()
            },
            "payload_estimator.theta_measurement",
        ),
        (
            ctl::PayloadEstimation {
                table_tilt_sin: vec![0.0],
                table_tilt_cos: vec![0.0],
                ..good.clone()
            },
            "payload_estimator.table_tilt_sin = 1 entries",
        ),
        (
            ctl::PayloadEstimation {
                table_tilt_sin: vec![0.0; table.len()],
                ..good.clone()
            },
            "payload_estimator.table_tilt_cos = 0 entries",
        ),
        (
            // At θ_b1 = −π/2 every ω² would be 0: no mass could be read from the row.
            ctl::PayloadEstimation {
                table_tilt_sin: table.clone(),
                table_tilt_cos: vec![0.0; table.len()],
                ..good.clone()
            },
            "keeps the row > 0 and strictly decreasing at θ_b1 = 4.712 rad",
        ),
    ];
    for (e, needle) in cases {
        let a = ArtifactBuilder::new(2, 1, 2, 1)
            .ts(TS)
            .axis(AxisVar::Payload, &PAYLOADS)
            .payload_estimator(e)
            .build();
        let msg = ctl::validate(&a).unwrap_err().to_string();
        assert!(msg.contains(needle), "{msg}");
        // And a file holding it is refused on load.
        let bytes = ctl::format::to_bytes_unvalidated(&a).unwrap();
        assert!(ctl::from_bytes(&bytes).is_err());
    }
}
