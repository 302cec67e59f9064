//! (g) `Controller::step`, `Reference::sample` and `ReferenceShaper::shape` allocate nothing:
//! a counting global allocator counts every allocation made on this thread while enabled.

mod common;

use common::Rng;
use counting_alloc::counted;
use ctl::testing::ArtifactBuilder;
use ctl::{AxisVar, Controller, Reference, ReferenceContext, ReferenceShaper};

#[global_allocator]
static ALLOC: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn the_counter_sees_allocations() {
    counting_alloc::assert_installed();
}

#[test]
fn step_sample_and_shape_allocate_nothing() {
    // 2DOF-sized: n = 16, p = 8, m = 2, axes θ_b1 × θ_b2 × payload, with integral action.
    let a = ArtifactBuilder::new(16, 2, 8, 2)
        .axis(AxisVar::Theta1, &[-1.0, 0.0, 1.0])
        .axis(AxisVar::Theta2, &[-1.0, 0.0, 1.0])
        .axis(AxisVar::Payload, &[0.0, 0.5])
        .point(|at, pt| {
            for (k, v) in pt.k_c.data.iter_mut().enumerate() {
                *v = 0.01 * k as f64 * (1.0 + at[1]);
            }
            pt.k_est.data.iter_mut().for_each(|v| *v = 0.05);
            pt.k_z.data.iter_mut().for_each(|v| *v = -0.01);
        })
        .build();
    let mut c = Controller::new(&a).unwrap();
    let ctx = ReferenceContext::from_artifact(&a);
    let reference = Reference::parse("seq:move:0.5@0;sine:0.2,1@3|square:0.3,0.5", &ctx).unwrap();
    let table = Reference::from_csv("t,a,b\n0,0,0\n1,0.5,0.2\n2,0,0\n", 2).unwrap();
    let mut shaper = ReferenceShaper::from_artifact(&a);
    let mut rng = Rng(5);
    let ys: Vec<[f64; 8]> = (0..2000)
        .map(|k| {
            let mut y = [0.0; 8];
            for v in &mut y {
                *v = rng.uniform(-1.2, 1.2);
            }
            if k % 97 == 0 {
                y[3] = f64::NAN; // faults too
            }
            y
        })
        .collect();
    let (faults, n) = counted(|| {
        let (mut r, mut rs, mut u) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        let mut faults = 0;
        shaper.reset(&[0.0, 0.0]);
        for (k, y) in ys.iter().enumerate() {
            let t = k as f64 * a.ts;
            if k % 2 == 0 {
                reference.sample(t, &mut r);
            } else {
                table.sample(t, &mut r);
            }
            shaper.shape(&r, &mut rs);
            if k % 50 == 0 {
                c.set_payload(0.01 * (k % 70) as f64).unwrap();
            }
            if k == 1000 {
                c.reset();
            }
            if c.step(y, &rs, &mut u).is_err() {
                faults += 1;
            }
        }
        faults
    });
    assert_eq!(n, 0, "{n} allocations in 2000 steps");
    assert!(faults >= 20, "the loop exercised the fault path ({faults})");
}

/// `Runner` (what `design simulate` and `rtd` call each sample) is the reference, the shaper and
/// the step composed: same outputs as composing them by hand, and no allocation, operator
/// targets included.
#[test]
fn runner_equals_its_parts_and_allocates_nothing() {
    let a = ArtifactBuilder::new(6, 1, 4, 1)
        .axis(AxisVar::Payload, &[0.0, 0.3])
        .point(|at, pt| {
            for (k, v) in pt.k_c.data.iter_mut().enumerate() {
                *v = 0.1 * (k + 1) as f64 * (1.0 + at[0]);
            }
            pt.k_est.data.iter_mut().for_each(|v| *v = 0.02);
            pt.k_z.data.iter_mut().for_each(|v| *v = -0.01);
        })
        .build();
    let ctx = ReferenceContext::from_artifact(&a);
    let spec = "seq:move:0.5@0.1;sine:0.2,2@1";
    let mut runner = ctl::Runner::new(&a, Reference::parse(spec, &ctx).unwrap()).unwrap();
    // The random measurements are far from the reference: without the following-error and
    // divergence guards (tested below), the runner is the shaper (with its default margin) and
    // the step.
    let mut g = ctl::GuardLimits::defaults_for(&a);
    g.following_error_max = vec![f64::INFINITY];
    g.divergence_time = f64::INFINITY;
    runner.set_guards(&g).unwrap();
    let (mut ctl, reference) = (
        Controller::new(&a).unwrap(),
        Reference::parse(spec, &ctx).unwrap(),
    );
    let mut shaper = ReferenceShaper::from_artifact(&a);
    let mut rng = Rng(11);
    let ys: Vec<[f64; 4]> = (0..1500)
        .map(|_| {
            [
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.5, 0.5),
                rng.uniform(-1.0, 1.0),
                0.1,
            ]
        })
        .collect();
    runner.start(&ys[0]);
    shaper.reset(&[ys[0][0]]);
    let (mut r, mut rs, mut u_hand) = ([0.0], [0.0], [0.0]);
    let mut us = vec![[0.0; 1]; ys.len()];
    let (_, n) = counted(|| {
        for (k, y) in ys.iter().enumerate() {
            if k == 1000 {
                runner.set_target(&[-0.3]).unwrap();
            }
            let _ = runner.step(k as f64 * a.ts, y, &mut us[k]);
        }
    });
    assert_eq!(n, 0, "{n} allocations in the runner");
    for (k, y) in ys.iter().enumerate() {
        if k >= 1000 {
            r[0] = -0.3;
        } else {
            reference.sample(k as f64 * a.ts, &mut r);
        }
        shaper.shape(&r, &mut rs);
        let _ = ctl.step(y, &rs, &mut u_hand);
        assert_eq!(us[k][0].to_bits(), u_hand[0].to_bits(), "sample {k}");
    }
    assert!(runner.set_target(&[f64::NAN]).is_err());
    assert!(runner.set_target(&[]).is_err());
}

/// The step with the online payload estimator (every sample excited: random measurements),
/// overrides and releases in between, allocates nothing.
#[test]
fn step_with_the_payload_estimator_allocates_nothing() {
    let est = ctl::testing::payload_estimation(
        6,
        &[2, 3],
        &[0.0, 0.1, 0.25, 0.5],
        &[1800.0, 900.0, 500.0, 250.0],
        0.01,
    );
    let a = ArtifactBuilder::new(16, 2, 8, 2)
        .axis(AxisVar::Theta2, &[-1.0, 0.0, 1.0])
        .axis(AxisVar::Payload, &[0.0, 0.25, 0.5])
        .payload_estimator(ctl::PayloadEstimation {
            base_strains: vec![4, 5],
            // A table over θ_b2 too (pot 2 is measurement 1): the row interpolation runs.
            table_theta: vec![-1.0, 0.0, 1.0],
            theta_measurement: 1,
            table_tilt_sin: Vec::new(),
            table_tilt_cos: Vec::new(),
            table_omega2: [1.0, 1.2, 1.0]
                .iter()
                .flat_map(|f| est.table_omega2.iter().map(move |w| f * w))
                .collect(),
            ..est
        })
        .build();
    let mut c = Controller::new(&a).unwrap();
    let mut rng = Rng(8);
    let ys: Vec<[f64; 8]> = (0..3000)
        .map(|_| {
            let mut y = [0.0; 8];
            for v in &mut y {
                *v = rng.uniform(-1.0, 1.0);
            }
            y
        })
        .collect();
    let (excited, n) = counted(|| {
        let mut u = [0.0; 2];
        let mut excited = 0;
        for (k, y) in ys.iter().enumerate() {
            if k == 1000 {
                c.set_payload(0.3).unwrap();
            }
            if k == 2000 {
                c.release_payload();
            }
            c.step(y, &[0.0, 0.0], &mut u).unwrap();
            excited += usize::from(c.payload_estimator().unwrap().excited());
        }
        excited
    });
    assert_eq!(n, 0, "{n} allocations in 3000 steps");
    assert!(excited > 2000, "the fit ran ({excited} excited samples)");
    assert!(c.payload_estimate().is_finite() && c.payload().is_finite());
}

/// The same under gravity (the operating points carry a static strain at the gauge, so the fit
/// carries the cos regressors of the links' angles), with rests that start fresh fits and
/// clipped strain readings in between: no allocation either.
#[test]
fn step_with_the_gravity_estimator_allocates_nothing() {
    let est = ctl::testing::payload_estimation(
        6,
        &[2, 3],
        &[0.0, 0.1, 0.25, 0.5],
        &[1800.0, 900.0, 500.0, 250.0],
        0.01,
    );
    let mut a = ArtifactBuilder::new(16, 2, 8, 2)
        .axis(AxisVar::Theta1, &[-1.0, 1.0])
        .axis(AxisVar::Payload, &[0.0, 0.25, 0.5])
        .payload_estimator(est)
        .build();
    for pt in &mut a.points {
        pt.y0[6] = -0.5;
    }
    a.limits.y_min[6] = -1.5;
    a.limits.y_max[6] = 1.5;
    assert!(ctl::payload::bends_under_gravity(&a));
    let mut c = Controller::new(&a).unwrap();
    assert!(c.payload_estimator().unwrap().fits_gravity());
    let mut rng = Rng(9);
    let ys: Vec<[f64; 8]> = (0..3000)
        .map(|k| {
            let mut y = [0.0; 8];
            // Rests of 0.3 s every second (constant readings), a clipped gauge now and then.
            if k % 100 < 70 {
                for v in &mut y {
                    *v = rng.uniform(-1.0, 1.0);
                }
            }
            if k % 250 == 0 {
                y[6] = 1.5;
            }
            y
        })
        .collect();
    let (excited, n) = counted(|| {
        let mut u = [0.0; 2];
        let mut excited = 0;
        for y in &ys {
            c.step(y, &[0.0, 0.0], &mut u).unwrap();
            excited += usize::from(c.payload_estimator().unwrap().excited());
        }
        excited
    });
    assert_eq!(n, 0, "{n} allocations in 3000 steps");
    assert!(excited > 500, "the fit ran ({excited} excited samples)");
    assert!(c.payload_estimate().is_finite() && c.payload().is_finite());
}

/// The runner's guards (following error, divergence) allocate nothing, neither while they
/// count nor when they trip, nor when a start resets them.
#[test]
fn the_guards_allocate_nothing_tripping_or_not() {
    let a = ArtifactBuilder::new(2, 2, 2, 2)
        .ts(1e-3)
        .point(|_, pt| pt.u0 = vec![20.0, 0.0])
        .build();
    let ctx = ReferenceContext::from_artifact(&a);
    let mut runner = ctl::Runner::new(&a, Reference::parse("hold", &ctx).unwrap()).unwrap();
    let mut u = [0.0; 2];
    let mut trips = [0usize; 2];
    let (_, n) = counted(|| {
        for round in 0..20 {
            runner.start(&[0.0, 0.0]);
            for k in 0..400 {
                // Even rounds: joint 2 runs away unsaturated (following error); odd rounds:
                // joint 1 at saturated input 1 (divergence).
                let y = if round % 2 == 0 {
                    [0.0, 0.004 * k as f64]
                } else {
                    [0.002 * k as f64, 0.0]
                };
                match runner.step(k as f64 * 1e-3, &y, &mut u) {
                    Err(ctl::Fault::FollowingError { .. }) => trips[0] += 1,
                    Err(ctl::Fault::Divergence { .. }) => trips[1] += 1,
                    _ => {}
                }
            }
        }
    });
    assert_eq!(n, 0, "{n} allocations in the guards");
    assert!(
        trips[0] > 0 && trips[1] > 0,
        "both guards tripped: {trips:?}"
    );
}

/// The runner with the model feedforward (planned derivatives through ff_x, ff_u) and with an
/// input shaper (the reference sampled once per impulse) allocates nothing per sample.
#[test]
fn feedforward_and_input_shaping_allocate_nothing() {
    let a = ArtifactBuilder::new(6, 1, 4, 1)
        .axis(AxisVar::Payload, &[0.0, 0.3])
        .point(|at, pt| {
            for (k, v) in pt.k_c.data.iter_mut().enumerate() {
                *v = 0.1 * (k + 1) as f64 * (1.0 + at[0]);
            }
            // A lightly damped pair in a_d − b_d·k_c for the shaper to find.
            pt.a_d.data.iter_mut().for_each(|v| *v = 0.0);
            let (c, s) = (0.99 * 0.3f64.cos(), 0.99 * 0.3f64.sin());
            pt.a_d.data[0] = c;
            pt.a_d.data[1] = -s;
            pt.a_d.data[6] = s;
            pt.a_d.data[7] = c;
            for i in 2..6 {
                pt.a_d.data[i * 6 + i] = 0.5;
            }
            pt.b_d.data.iter_mut().for_each(|v| *v = 0.0);
            pt.ff_x = ctl::Mat {
                rows: 6,
                cols: 5,
                data: (0..30).map(|k| 1e-3 * 0.01f64.powi(k % 5)).collect(),
            };
            pt.ff_u = ctl::Mat {
                rows: 1,
                cols: 5,
                // Falling like a real inverse's terms: the septic's fifth derivative is large.
                data: vec![1e-3, 1e-4, 1e-6, 1e-8, 1e-10],
            };
        })
        .build();
    let ctx = ReferenceContext::from_artifact(&a);
    let mut rng = Rng(5);
    let ys: Vec<[f64; 4]> = (0..1500)
        .map(|_| [rng.uniform(-0.5, 0.5), 0.0, 0.0, 0.1])
        .collect();
    for f in [ctl::Feedforward::Model, ctl::Feedforward::Zvd] {
        let spec = "seq:r2r:0.3,0.7@0.1;move:0@0.8;sine:0.1,2@1.2";
        let mut runner = ctl::Runner::new(&a, Reference::parse(spec, &ctx).unwrap()).unwrap();
        let mut g = ctl::GuardLimits::defaults_for(&a);
        g.following_error_max = vec![f64::INFINITY];
        g.divergence_time = f64::INFINITY;
        runner.set_guards(&g).unwrap();
        runner.set_feedforward(f).unwrap();
        if f == ctl::Feedforward::Zvd {
            assert_eq!(runner.shaper_impulses().len(), 3, "one mode found");
        }
        runner.start(&ys[0]);
        let mut u = [0.0];
        let (_, n) = counted(|| {
            for (k, y) in ys.iter().enumerate() {
                let _ = runner.step(k as f64 * a.ts, y, &mut u);
            }
        });
        assert_eq!(n, 0, "{n} allocations with the {f} feedforward");
    }
}
