//! The model feedforward, the planned references that drive it and the input shapers: each
//! checked against what it claims (an exact trajectory of the model, a profile's derivatives,
//! zero residual vibration) and the planner's refusals.

mod common;

use common::Rng;
use ctl::feedforward::{Mode, check_planned_input, shaper_impulses};
use ctl::reference::shape::{
    MIN_JERK, R2R, R2R_4, R2R_5, R2R_PEAK_ACCEL, R2R_PEAK_VEL, profile_peaks,
};
use ctl::reference::{Profile, profile_derivative};
use ctl::testing::ArtifactBuilder;
use ctl::verify::feedforward::{check, series, stacked};
use ctl::{Artifact, Feedforward, Mat, Reference, ReferenceContext, Runner};
use nalgebra::{DMatrix, DVector};

/// A random stable-ish plant with an integrator (a hub) and a lightly damped mode, sampled.
fn plant(rng: &mut Rng, ts: f64) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    // Continuous: θ̇ = ω, ω̇ = −ω/τ + b u − k q, q̈ = −w² q − 2ζw q̇ + g ω̇ … as a random
    // 4-state model, discretised by a 2nd-order series (accurate enough: only the discrete
    // model matters to the series).
    let n = 4;
    let mut a = DMatrix::zeros(n, n);
    a[(0, 1)] = 1.0;
    a[(1, 1)] = -rng.uniform(5.0, 20.0);
    a[(1, 2)] = rng.uniform(-50.0, 50.0);
    a[(2, 3)] = 1.0;
    let w = rng.uniform(20.0, 80.0);
    a[(3, 2)] = -w * w;
    a[(3, 3)] = -0.05 * w;
    a[(3, 1)] = rng.uniform(-5.0, 5.0);
    let b = DMatrix::from_column_slice(n, 1, &[0.0, rng.uniform(5.0, 30.0), 0.0, 2.0]);
    let at = &a * ts;
    let ad = DMatrix::identity(n, n) + &at + &at * &at * 0.5 + &at * &at * &at / 6.0;
    let bd = (DMatrix::identity(n, n) * ts + &at * ts / 2.0 + &at * &at * ts / 6.0) * &b;
    let cp = DMatrix::from_row_slice(1, n, &[1.0, 0.0, rng.uniform(-0.5, 0.5), 0.0]);
    (ad, bd, cp)
}

/// The k-th derivative of the polynomial Σ c_i t^i.
fn poly_deriv(c: &[f64], k: usize, t: f64) -> f64 {
    (k..c.len())
        .map(|i| {
            c[i] * ((i - k + 1)..=i).map(|f| f as f64).product::<f64>() * t.powi((i - k) as i32)
        })
        .sum()
}

#[test]
fn the_series_is_an_exact_trajectory_of_the_model_for_polynomial_plans() {
    let mut rng = Rng(7);
    for _ in 0..20 {
        let ts = 0.002;
        let (ad, bd, cp) = plant(&mut rng, ts);
        let order = 5;
        let terms = series(&ad, &bd, &cp, ts, order).unwrap();
        let coef: Vec<f64> = (0..=order).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let at = |t: f64| -> (DVector<f64>, f64) {
            let mut x = DVector::zeros(4);
            let mut u = 0.0;
            for (k, (mk, lk)) in terms.iter().enumerate() {
                let d = poly_deriv(&coef, k, t);
                x += mk.column(0) * d;
                u += lk[(0, 0)] * d;
            }
            (x, u)
        };
        // Run the model from x_ref(0) under u_ref: it stays on x_ref and its output on r.
        let (mut x, _) = at(0.0);
        let mut worst: f64 = 0.0;
        for step in 0..300 {
            let t = step as f64 * ts;
            let (xr, u) = at(t);
            worst = worst.max((&x - &xr).amax());
            worst = worst.max(((&cp * &x)[0] - poly_deriv(&coef, 0, t)).abs());
            x = &ad * &x + &bd * u;
        }
        assert!(worst < 1e-9, "off the plan by {worst}");
    }
}

#[test]
fn without_the_derivative_terms_the_model_leaves_the_plan() {
    // The same check with the static map alone must fail: the test above can fail.
    let mut rng = Rng(8);
    let ts = 0.002;
    let (ad, bd, cp) = plant(&mut rng, ts);
    let terms = series(&ad, &bd, &cp, ts, 0).unwrap();
    let (mut x, mut worst) = (DVector::zeros(4), 0.0f64);
    for step in 0..300 {
        let t = step as f64 * ts;
        let r = t * t; // a ramp-up of velocity
        x = &ad * &x + &bd * (terms[0].1[(0, 0)] * r);
        worst = worst.max(((&cp * &x)[0] - (t + ts) * (t + ts)).abs());
    }
    assert!(worst > 1e-3, "static map followed a parabola to {worst}");
}

fn numeric_derivative(p: &Profile, k: usize, tau: f64) -> f64 {
    let h = 1e-4;
    (profile_derivative(p, k - 1, tau + h) - profile_derivative(p, k - 1, tau - h)) / (2.0 * h)
}

#[test]
fn profiles_rest_at_both_ends_and_their_derivatives_are_consistent() {
    for p in [MIN_JERK, R2R, R2R_4, R2R_5] {
        assert_eq!(profile_derivative(&p, 0, 0.0), 0.0);
        assert!((profile_derivative(&p, 0, 1.0) - 1.0).abs() < 1e-12);
        for k in 1..=6 {
            for i in 1..20 {
                let tau = i as f64 / 20.0;
                let (a, n) = (
                    profile_derivative(&p, k, tau),
                    numeric_derivative(&p, k, tau),
                );
                // Central differences (h = 1e-4): O(h²·s⁽ᵏ⁺²⁾), 1e-5 relative on the undecic's sixth.
                assert!(
                    (a - n).abs() < 1e-4 * (1.0 + a.abs()),
                    "k={k} τ={tau}: {a} vs {n}"
                );
            }
        }
    }
    // Each r2r profile rests to its smoothness at both ends, and not one derivative further; the
    // quintic only to the second.
    for (p, smooth) in [(R2R, 3), (R2R_4, 4), (R2R_5, 5)] {
        for k in 1..=smooth {
            for tau in [0.0, 1.0] {
                let v = profile_derivative(&p, k, tau);
                assert!(v.abs() < 1e-9, "smooth {smooth}: k={k} τ={tau}: {v}");
            }
        }
        assert!(profile_derivative(&p, smooth + 1, 0.0).abs() > 1.0);
    }
    assert!(profile_derivative(&MIN_JERK, 3, 0.0) > 1.0);
    // Peak velocities of the smoothsteps: (2n+1)!/(n!² 4ⁿ).
    for (p, n) in [(R2R, 3u32), (R2R_4, 4), (R2R_5, 5)] {
        let f = |k: u32| (1..=k).map(f64::from).product::<f64>();
        let want = f(2 * n + 1) / (f(n) * f(n) * 4f64.powi(n as i32));
        assert!((profile_peaks(&p).0 - want).abs() < 1e-9, "n={n}");
    }
    let scan = |k| {
        (0..=100_000)
            .map(|i| profile_derivative(&R2R, k, i as f64 / 1e5).abs())
            .fold(0.0, f64::max)
    };
    assert!((scan(1) - R2R_PEAK_VEL).abs() < 1e-9);
    assert!((scan(2) - R2R_PEAK_ACCEL).abs() < 1e-6);
}

fn ctx(rate: f64, accel: Option<f64>) -> ReferenceContext {
    let a = ArtifactBuilder::new(2, 1, 2, 1).build();
    let mut c = ReferenceContext::from_artifact(&a);
    c.rate_max = vec![rate];
    c.accel_max = accel.map(|a| vec![a]);
    c
}

#[test]
fn r2r_lasts_its_duration_and_its_derivatives_are_the_profiles() {
    let r = Reference::parse("r2r:0.5,0.8@0.2", &ctx(2.0, None)).unwrap();
    assert_eq!(r.end_time(), 1.0);
    let (mut pos, mut der) = ([0.0], [0.0; 5]);
    r.sample_plan(0.6, &mut pos, &mut der);
    assert!((pos[0] - 0.25).abs() < 1e-12, "midway {}", pos[0]);
    assert!((der[0] - 0.5 * R2R_PEAK_VEL / 0.8).abs() < 1e-12);
    r.sample_plan(1.2, &mut pos, &mut der);
    assert_eq!((pos[0], der), (0.5, [0.0; 5]));
    r.sample_plan(0.1, &mut pos, &mut der);
    assert_eq!((pos[0], der), (0.0, [0.0; 5]));
    // Numerical derivative of the sampled position agrees with the first derivative.
    let h = 1e-6;
    let (mut p1, mut p2) = ([0.0], [0.0]);
    r.sample(0.45 + h, &mut p1);
    r.sample(0.45 - h, &mut p2);
    r.sample_plan(0.45, &mut pos, &mut der);
    assert!(((p1[0] - p2[0]) / (2.0 * h) - der[0]).abs() < 1e-6);
}

#[test]
fn an_r2r_over_the_rate_or_acceleration_limit_is_refused_naming_it() {
    // 0.5 rad in 0.5 s peaks at 2.1875 rad/s.
    let e = Reference::parse("r2r:0.5,0.5", &ctx(2.0, None)).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("rate_max = 2"), "{msg}");
    assert!(msg.contains("0.547"), "{msg}");
    assert!(Reference::parse("r2r:0.5,0.5", &ctx(2.2, None)).is_ok());
    // Peak acceleration 7.513·0.5/0.25 = 15.03 rad/s².
    let e = Reference::parse("r2r:0.5,0.5", &ctx(5.0, Some(15.0))).unwrap_err();
    assert!(e.to_string().contains("safety.accel_max = 15"), "{e}");
    assert!(Reference::parse("r2r:0.5,0.5", &ctx(5.0, Some(15.1))).is_ok());
    // Smoother profiles peak higher: 0.5 rad in 0.6 s at smoothness 5 peaks at 2.256 rad/s.
    let e = Reference::parse("r2r:0.5,0.6,5", &ctx(2.0, None)).unwrap_err();
    assert!(e.to_string().contains("2.256"), "{e}");
    assert!(Reference::parse("r2r:0.5,0.6", &ctx(2.0, None)).is_ok());
    for bad in [
        "r2r:0.5",
        "r2r:0.5,0",
        "r2r:0.5,-1",
        "r2r:x,1",
        "r2r:0.5,1,2",
        "r2r:0.5,1,6",
        "r2r:0.5,1,x",
    ] {
        assert!(Reference::parse(bad, &ctx(2.0, None)).is_err(), "{bad}");
    }
}

#[test]
fn zv_and_zvd_shapers_leave_no_residual_vibration_of_their_mode() {
    let mut rng = Rng(3);
    for _ in 0..50 {
        let m = Mode {
            omega: rng.uniform(5.0, 200.0),
            zeta: rng.uniform(0.0, 0.15),
        };
        for zvd in [false, true] {
            let imp = shaper_impulses(&[m], zvd);
            let sum: f64 = imp.iter().map(|i| i.1).sum();
            assert!((sum - 1.0).abs() < 1e-12);
            // Residual vibration of a damped mode after the impulses (Singer & Seering):
            // V = |Σ A_i e^{ζω t_i} e^{j ω_d t_i}| / Σ A_i.
            let wd = m.omega * (1.0 - m.zeta * m.zeta).sqrt();
            let (mut re, mut im) = (0.0, 0.0);
            for &(t, a) in &imp {
                let g = a * (m.zeta * m.omega * t).exp();
                re += g * (wd * t).cos();
                im += g * (wd * t).sin();
            }
            let v = (re * re + im * im).sqrt();
            assert!(v < 1e-12, "residual {v} (zvd {zvd})");
            // A 10 % error in the frequency: ZVD is the more robust one.
            let wrong = shaper_impulses(
                &[Mode {
                    omega: m.omega * 1.1,
                    zeta: m.zeta,
                }],
                zvd,
            );
            let (mut re, mut im) = (0.0, 0.0);
            for &(t, a) in &wrong {
                let g = a * (m.zeta * m.omega * t).exp();
                re += g * (wd * t).cos();
                im += g * (wd * t).sin();
            }
            let v = (re * re + im * im).sqrt() / wrong.iter().map(|i| i.1).sum::<f64>();
            assert!(
                v < if zvd { 0.03 } else { 0.2 },
                "10 % off: {v} (zvd {zvd})"
            );
        }
    }
    // Two modes convolve: 4 and 9 impulses.
    let two = [
        Mode {
            omega: 40.0,
            zeta: 0.02,
        },
        Mode {
            omega: 200.0,
            zeta: 0.01,
        },
    ];
    assert_eq!(shaper_impulses(&two, false).len(), 4);
    assert_eq!(shaper_impulses(&two, true).len(), 9);
}

/// A 1-joint artifact of the random plant with its feedforward, wide limits.
fn artifact_with_feedforward(seed: u64) -> Artifact {
    let mut rng = Rng(seed);
    let ts = 0.002;
    let (ad, bd, cp) = plant(&mut rng, ts);
    let terms = series(&ad, &bd, &cp, ts, 5).unwrap();
    let (fx, fu) = stacked(&terms, 0);
    let mat = |m: &DMatrix<f64>| Mat {
        rows: m.nrows(),
        cols: m.ncols(),
        data: m.transpose().iter().copied().collect(),
    };
    let (ad, bd, cp) = (mat(&ad), mat(&bd), mat(&cp));
    let (nx, nu, fx, fu) = (mat(&terms[0].0), mat(&terms[0].1), mat(&fx), mat(&fu));
    ArtifactBuilder::new(4, 1, 2, 1)
        .ts(ts)
        .point(move |_, pt| {
            pt.a_d = ad.clone();
            pt.b_d = bd.clone();
            pt.c_c = Mat::zeros(2, 4);
            for s in 0..4 {
                pt.c_c.set(0, s, cp.get(0, s));
            }
            pt.c_c.set(1, 1, 1.0);
            pt.n_x = nx.clone();
            pt.n_u = nu.clone();
            pt.ff_x = fx.clone();
            pt.ff_u = fu.clone();
        })
        .build()
}

#[test]
fn a_feedforward_that_is_not_the_models_inverse_is_refused_at_load() {
    let a = artifact_with_feedforward(11);
    ctl::validate(&a).unwrap();
    check(&a).expect("the genuine feedforward passes");
    let mut forged = a.clone();
    forged.points[0].ff_u.data[0] *= 1.01;
    let e = check(&forged).unwrap_err().to_string();
    assert!(
        e.contains("ff_u") && e.contains("not the feedforward"),
        "{e}"
    );
    let mut forged = a.clone();
    forged.points[0].ff_x.data[3] += 1e-3;
    assert!(check(&forged).unwrap_err().to_string().contains("ff_x"));
    // A wrong shape is a validation error naming the matrix.
    let mut bad = a;
    bad.points[0].ff_u = Mat::zeros(1, 4);
    assert!(
        ctl::validate(&bad)
            .unwrap_err()
            .to_string()
            .contains("ff_u")
    );
}

#[test]
fn the_runner_refuses_a_planned_move_outside_the_range_or_the_inputs() {
    let a = artifact_with_feedforward(12);
    let c = ReferenceContext::from_artifact(&a);
    // Joint range ±π less the default 10 % margin: ±2.51 rad; a move to 3 rad is refused.
    let r = Reference::parse("move:3.0", &c).unwrap();
    let e = Runner::new(&a, r).unwrap_err().to_string();
    assert!(e.contains("outside its reference range"), "{e}");
    // A step there is still clamped, as documented.
    assert!(Runner::new(&a, Reference::parse("step:3.0", &c).unwrap()).is_ok());
    // An r2r too fast for the inputs (the model needs far more than 8 V) is refused.
    let mut fast = c.clone();
    fast.rate_max = vec![1e3];
    let r = Reference::parse("r2r:2.0,0.02", &fast).unwrap();
    let e = check_planned_input(&a, &r, 5).unwrap_err().to_string();
    assert!(e.contains("u_min/u_max"), "{e}");
    assert!(Runner::new(&a, Reference::parse("r2r:2.0,0.02", &fast).unwrap()).is_err());
}

#[test]
fn on_its_own_model_the_runner_puts_the_output_on_the_plan() {
    // Open loop on the artifact's own model (the builder's gains are zero, so u is the
    // feedforward alone): with the model feedforward the controlled output follows the plan up
    // to what its jumps leave. A minimum-jerk move starts with a jump in jerk (x_ref jumps by
    // M_3·Δr‴, which no state can), an r2r move only in snap: the r2r is followed closer. With
    // the static map the output lags by far more.
    let a = artifact_with_feedforward(13);
    let pt = &a.points[0];
    let ad = DMatrix::from_row_slice(4, 4, &pt.a_d.data);
    let bd = DMatrix::from_row_slice(4, 1, &pt.b_d.data);
    let cp = DMatrix::from_row_slice(1, 4, &pt.c_c.data[..4]);
    let run = |spec: &str, f: Feedforward| -> f64 {
        let c = ReferenceContext::from_artifact(&a);
        let r = Reference::parse(spec, &c).unwrap();
        let mut runner = Runner::new(&a, r).unwrap();
        runner.set_feedforward(f).unwrap();
        let mut x = DVector::zeros(4);
        let (mut u, mut worst) = ([0.0], 0.0f64);
        runner.start(&[0.0, 0.0]);
        for k in 0..600 {
            let t = k as f64 * a.ts;
            // Measurements: the state's first two entries (the builder's c_m picks them).
            let y = [x[0], x[1]];
            runner.step(t, &y, &mut u).unwrap();
            worst = worst.max(((&cp * &x)[0] - runner.reference()[0]).abs());
            x = &ad * &x + &bd * u[0];
        }
        worst
    };
    let quintic = run("move:0.25@0.1", Feedforward::Model);
    assert!(
        quintic < 1e-3 * 0.25,
        "model feedforward off a move by {quintic}"
    );
    let septic = run("r2r:0.25,0.6@0.1", Feedforward::Model);
    assert!(
        septic < 1e-4 * 0.25,
        "model feedforward off an r2r by {septic}"
    );
    assert!(septic < quintic / 3.0, "r2r {septic} vs move {quintic}");
    let stat = run("r2r:0.25,0.6@0.1", Feedforward::Static);
    assert!(stat > 1e-3, "static map on the plan to {stat}");
}
