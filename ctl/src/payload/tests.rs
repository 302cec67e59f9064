//! Unit tests of the estimator on synthetic strain signals with known answers.

use super::*;

/// A 1DOF arm under gravity, synthesised from the model the fit assumes: the strain obeys
/// s̈ + 2ζω·ṡ + ω²·(s − S·cos θ) = b·θ̈ (static strain S·cos θ of the link's weight) during
/// a 0.8 rad move. With the gravity regressor the fit reads the payload of ω² from the
/// table, and it holds while the strain is clipped.
#[test]
fn gravity_fit_reads_the_table_and_holds_on_clipped_strain() {
    let ts = 1e-3;
    let (kg, w2) = ([0.0, 0.1, 0.2, 0.3], [400.0, 300.0, 225.0, 180.0]);
    let mut p = crate::testing::payload_estimation(2, &[1], &kg, &w2, ts);
    p.forgetting = 1.0 - ts / 0.15;
    let (w, zeta, big_s, b) = (300.0f64.sqrt(), 0.02, -300.0, -50.0);
    let theta = |t: f64| {
        let u = ((t - 0.5) / 0.5).clamp(0.0, 1.0);
        let pi = std::f64::consts::PI;
        let th = 0.4 * (1.0 - (pi * u).cos());
        let rate = if u > 0.0 && u < 1.0 {
            0.8 * pi * (pi * u).sin()
        } else {
            0.0
        };
        let acc = if u > 0.0 && u < 1.0 {
            1.6 * pi * pi * (pi * u).cos()
        } else {
            0.0
        };
        (th, rate, acc)
    };
    let f = |t: f64, x: [f64; 2]| {
        let (th, _, acc) = theta(t);
        [
            x[1],
            b * acc - 2.0 * zeta * w * x[1] - w * w * (x[0] - big_s * th.cos()),
        ]
    };
    let mut x = [big_s, 0.0];
    let mut ys = Vec::new();
    let sub = 10;
    let h = ts / sub as f64;
    for k in 0..3000 {
        let t0 = k as f64 * ts;
        let (th, rate, _) = theta(t0);
        ys.push([th, rate, x[0]]);
        for j in 0..sub {
            let t = t0 + j as f64 * h;
            let k1 = f(t, x);
            let k2 = f(
                t + h / 2.0,
                [x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]],
            );
            let k3 = f(
                t + h / 2.0,
                [x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]],
            );
            let k4 = f(t + h, [x[0] + h * k3[0], x[1] + h * k3[1]]);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    let run = |gravity: bool| {
        let mut e = PayloadEstimator::new(&p, ts);
        if gravity {
            e = e.with_gravity(&[0]);
        }
        for y in &ys {
            e.step(y, None);
        }
        assert!(e.fits_gravity() == gravity);
        // The free ringing after the move (ζ = 0.02) is seen: the condition on it is met.
        assert!(
            !gravity || e.ring_half_cycles() >= RING_MIN,
            "{}",
            e.ring_half_cycles()
        );
        e.estimate()
    };
    let (with, without) = (run(true), run(false));
    eprintln!("gravity regressor: {with:.5} kg, without: {without:.5} kg (truth 0.1)");
    assert!(
        (with - 0.1).abs() < 0.001,
        "with gravity regressor {with} kg"
    );
    // A gauge range that clips the strain's lowest readings: no fit on those samples.
    let lo = ys.iter().map(|y| y[2]).fold(f64::INFINITY, f64::min);
    let mut e = PayloadEstimator::new(&p, ts)
        .with_range(lo + 20.0, 1e4)
        .with_gravity(&[0]);
    let mut clipped = 0;
    for y in &ys {
        e.step(y, None);
        if y[2] <= e.strain_lo {
            clipped += 1;
            assert!(!e.excited());
        }
    }
    assert!(clipped > 0);

    // The same move with a strain that follows it quasi-statically, without any ringing
    // (s = S·cos θ + b·θ̈/ω²): fewer half-cycles than a ringing mode gives (its swings during
    // the 0.5 s move are 1–2 half-periods long), so never any confidence.
    let mut e = PayloadEstimator::new(&p, ts).with_gravity(&[0]);
    for k in 0..3000 {
        let (th, rate, acc) = theta(k as f64 * ts);
        e.step(&[th, rate, big_s * th.cos() + b * acc / (w * w)], None);
        assert_eq!(e.confidence(), 0.0, "at {k}");
    }
    eprintln!("quasi-static: {} half-cycles counted", e.ring_half_cycles());
    assert!(e.ring_half_cycles() < RING_MIN);
}
