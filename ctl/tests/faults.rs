//! (f) Non-finite and out-of-range inputs fault with 0 V out, never a NaN voltage.

use ctl::runtime::SliceKind;
use ctl::testing::ArtifactBuilder;
use ctl::{Artifact, Controller, Fault, Mat, fault_bits};

/// 2 joints, 4 measurements (y0, y1 the joint angles), 2 inputs, non-trivial gains.
fn artifact() -> Artifact {
    let mut a = ArtifactBuilder::new(4, 2, 4, 2)
        .point(|_, pt| {
            pt.k_c = Mat::from_rows(&[&[1.0, 0.2, 0.3, 0.0], &[0.0, 1.5, 0.0, 0.4]]);
            pt.k_est = Mat::scaled_identity(4, 0.3);
            pt.k_z = Mat::from_rows(&[&[-0.1, 0.0], &[0.0, -0.1]]);
            pt.n_x = Mat::from_rows(&[&[1.0, 0.0], &[0.0, 1.0], &[0.0, 0.0], &[0.0, 0.0]]);
        })
        .build();
    a.limits.y_min = vec![-5.0; 4];
    a.limits.y_max = vec![5.0; 4];
    a.limits.joint_min = vec![-1.0, -2.0];
    a.limits.joint_max = vec![1.0, 2.0];
    a
}

fn run(c: &mut Controller, y: [f64; 4], r: [f64; 2]) -> (Result<(), Fault>, [f64; 2]) {
    let mut u = [123.0, -7.0];
    let res = c.step(&y, &r, &mut u);
    (res, u)
}

#[test]
fn non_finite_measurements_fault_on_every_channel() {
    let a = artifact();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for ch in 0..4 {
            let mut c = Controller::new(&a).unwrap();
            run(&mut c, [0.1, 0.2, 0.0, 0.0], [0.3, 0.3]).0.unwrap();
            let mut y = [0.1, 0.2, 0.0, 0.0];
            y[ch] = bad;
            let (res, u) = run(&mut c, y, [0.3, 0.3]);
            match res {
                Err(Fault::NonFiniteMeasurement { channel, value }) => {
                    assert_eq!(channel, ch);
                    assert!(value.is_nan() == bad.is_nan());
                }
                other => panic!("{bad} on channel {ch}: {other:?}"),
            }
            assert_eq!(u, [0.0, 0.0]);
            assert_eq!(c.last_u(), &[0.0, 0.0]);
            assert_eq!(c.fault_word(), fault_bits::NON_FINITE_MEASUREMENT);
            let text = Controller::describe_fault(&a, res.unwrap_err());
            assert!(text.contains(&format!("y{ch} (rad)")), "{text}");
        }
    }
}

#[test]
fn out_of_range_measurements_and_joints_fault() {
    let a = artifact();
    let mut c = Controller::new(&a).unwrap();
    let (res, u) = run(&mut c, [0.0, 0.0, 5.5, 0.0], [0.0, 0.0]);
    assert_eq!(
        res,
        Err(Fault::MeasurementOutOfRange {
            channel: 2,
            value: 5.5
        })
    );
    assert_eq!(u, [0.0, 0.0]);
    // Joint 1's angle (measurement 1) is within y limits but outside the joint range.
    let (res, u) = run(&mut c, [0.0, -2.5, 0.0, 0.0], [0.0, 0.0]);
    assert_eq!(
        res,
        Err(Fault::JointOutOfRange {
            joint: 1,
            value: -2.5
        })
    );
    assert_eq!(u, [0.0, 0.0]);
    let text = Controller::describe_fault(&a, res.unwrap_err());
    assert!(
        text.contains("joint 2 angle -2.5 rad is outside [-2, 2]"),
        "{text}"
    );
    // Several causes at once (joint 0 at 1.5 rad, channel 1 NaN, channel 2 beyond 5, reference
    // infinite): every bit set, the first fault in channel order returned.
    let (res, _) = run(&mut c, [1.5, f64::NAN, 9.0, 0.0], [f64::INFINITY, 0.0]);
    assert!(
        matches!(res, Err(Fault::NonFiniteMeasurement { channel: 1, .. })),
        "{res:?}"
    );
    assert_eq!(
        c.fault_word(),
        fault_bits::MEASUREMENT_OUT_OF_RANGE
            | fault_bits::NON_FINITE_MEASUREMENT
            | fault_bits::JOINT_OUT_OF_RANGE
            | fault_bits::NON_FINITE_REFERENCE
    );
    // And a good sample clears the word.
    let (res, u) = run(&mut c, [0.1, 0.1, 0.0, 0.0], [0.2, 0.0]);
    res.unwrap();
    assert!(u[0] != 0.0 && u.iter().all(|v| v.is_finite()));
    assert_eq!(c.fault_word(), 0);
}

#[test]
fn non_finite_reference_faults() {
    let a = artifact();
    let mut c = Controller::new(&a).unwrap();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (res, u) = run(&mut c, [0.0; 4], [0.0, bad]);
        assert!(
            matches!(res, Err(Fault::NonFiniteReference { joint: 1, .. })),
            "{res:?}"
        );
        assert_eq!(u, [0.0, 0.0]);
        assert_eq!(c.fault_word(), fault_bits::NON_FINITE_REFERENCE);
    }
    assert!(matches!(
        c.set_payload(f64::NAN),
        Err(Fault::NonFinitePayload { .. })
    ));
    assert_eq!(c.payload(), 0.0);
}

#[test]
fn wrong_slice_lengths_fault_without_panicking() {
    let a = artifact();
    let mut c = Controller::new(&a).unwrap();
    let mut u = [5.0, 5.0];
    let e = c.step(&[0.0; 3], &[0.0; 2], &mut u).unwrap_err();
    assert_eq!(
        e,
        Fault::WrongLength {
            slice: SliceKind::Measurements,
            got: 3,
            expected: 4
        }
    );
    assert_eq!(u, [0.0, 0.0]);
    let e = c.step(&[0.0; 4], &[0.0; 1], &mut u).unwrap_err();
    assert_eq!(
        e,
        Fault::WrongLength {
            slice: SliceKind::Reference,
            got: 1,
            expected: 2
        }
    );
    let mut u3 = [1.0; 3];
    let e = c.step(&[0.0; 4], &[0.0; 2], &mut u3).unwrap_err();
    assert_eq!(
        e,
        Fault::WrongLength {
            slice: SliceKind::Output,
            got: 3,
            expected: 2
        }
    );
    assert_eq!(u3, [0.0; 3]);
    assert_eq!(c.fault_word(), fault_bits::WRONG_LENGTH);
}

#[test]
fn overflowing_state_faults_and_reinitialises() {
    // a_d = 1e300·I is finite but the second prediction overflows.
    let mut a = artifact();
    a.points[0].a_d = Mat::scaled_identity(4, 1e300);
    let mut c = Controller::new(&a).unwrap();
    let y = [0.5, 0.5, 0.5, 0.5];
    run(&mut c, y, [0.0, 0.0]).0.unwrap();
    let (res, u) = run(&mut c, y, [0.0, 0.0]);
    assert_eq!(res, Err(Fault::NonFiniteState));
    assert_eq!(u, [0.0, 0.0]);
    // The next sample starts bumpless again from the measurement.
    let (res, u) = run(&mut c, y, [0.0, 0.0]);
    res.unwrap();
    assert!(u.iter().all(|v| v.is_finite()));
    assert_eq!(c.estimate()[0], 0.5 + 0.3 * 0.0);
}

#[test]
fn a_faulted_sample_does_not_advance_the_estimator() {
    let a = artifact();
    let mut c = Controller::new(&a).unwrap();
    run(&mut c, [0.1, 0.2, 0.3, 0.4], [0.5, 0.5]).0.unwrap();
    let before = (c.prediction().to_vec(), c.integral_next().to_vec());
    assert!(
        run(&mut c, [f64::NAN, 0.2, 0.3, 0.4], [0.5, 0.5])
            .0
            .is_err()
    );
    assert_eq!(
        (c.prediction().to_vec(), c.integral_next().to_vec()),
        before
    );
}

mod common;

/// Over many seeded random artifacts (dimensions, schedules, limits) and random inputs mixing
/// good values, NaN, ±∞ and huge numbers: `step` never panics, always writes a finite output
/// within the voltage limits, and on a fault writes exactly 0 V.
#[test]
fn random_artifacts_and_inputs_never_panic_nor_emit_non_finite_voltages() {
    use common::Rng;
    use ctl::AxisVar;
    let mut rng = Rng(1234);
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e308,
        -1e308,
        0.0,
    ];
    let (mut good, mut bad) = (0, 0);
    for case in 0..150 {
        let (n, m, p, c) = (
            1 + rng.below(8),
            1 + rng.below(3),
            1 + rng.below(6),
            1 + rng.below(2),
        );
        let mut b = ArtifactBuilder::new(n, m, p, c).integral(rng.below(2) == 0);
        let vars = [AxisVar::Theta1, AxisVar::Theta2, AxisVar::Payload];
        for v in vars {
            if rng.below(2) == 0 && (v != AxisVar::Theta2 || c >= 2) {
                let len = 1 + rng.below(4);
                let grid: Vec<f64> = (0..len).map(|k| -1.0 + k as f64 * 0.7).collect();
                b = b.axis(v, &grid);
            }
        }
        let seed = rng.next_u64();
        b = b.point(move |at, pt| {
            let mut r = Rng(seed ^ at.iter().map(|x| x.to_bits()).fold(0, |a, b| a ^ b));
            for mat in [
                &mut pt.k_c,
                &mut pt.k_est,
                &mut pt.k_z,
                &mut pt.n_x,
                &mut pt.n_u,
            ] {
                mat.data.iter_mut().for_each(|v| *v = r.uniform(-2.0, 2.0));
            }
            pt.a_d
                .data
                .iter_mut()
                .for_each(|v| *v = r.uniform(-1.5, 1.5));
        });
        let a = b.build();
        let mut ctl = Controller::new(&a).unwrap_or_else(|e| panic!("case {case}: {e}"));
        let mut u = vec![0.0; m];
        for _ in 0..200 {
            let mut y: Vec<f64> = (0..p).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let mut r: Vec<f64> = (0..c).map(|_| rng.uniform(-3.0, 3.0)).collect();
            if rng.below(5) == 0 {
                y[rng.below(p)] = specials[rng.below(specials.len())];
            }
            if rng.below(10) == 0 {
                r[rng.below(c)] = specials[rng.below(specials.len())];
            }
            if rng.below(20) == 0 {
                let _ = ctl.set_payload(specials[rng.below(specials.len())]);
            }
            match ctl.step(&y, &r, &mut u) {
                Ok(()) => {
                    good += 1;
                    for (i, v) in u.iter().enumerate() {
                        assert!(
                            v.is_finite() && *v >= a.limits.u_min[i] && *v <= a.limits.u_max[i]
                        );
                    }
                }
                Err(_) => {
                    bad += 1;
                    assert!(u.iter().all(|v| *v == 0.0));
                    assert_ne!(ctl.fault_word(), 0);
                }
            }
        }
    }
    assert!(
        good > 1000 && bad > 1000,
        "both paths exercised: {good} good, {bad} faulted"
    );
}
