//! The guards that do not trust the controller (`ctl::guard`): the reference
//! margin of the shaper, the following-error and divergence guards of the runner, their
//! defaults and their checks. Closed loops on a tacho-loop joint simulated here (θ̇ = g·u, the
//! 1DOF rig's g = 0.555 rad/s per V, pot noise 5·10⁻⁴ rad).

mod common;

use common::Rng;
use ctl::testing::ArtifactBuilder;
use ctl::{
    Artifact, Fault, GuardLimits, Mat, Reference, ReferenceContext, ReferenceShaper, Runner,
};
use ctl::{fault_bits, guard};

/// 10 V drives the 1DOF joint at 5.5 rad/s: b_u/c = 3.6 N·m/V / 6.48 N·m·s/rad
/// (`model::actuator` with `configs/params.toml`'s gm60).
const G: f64 = 0.555;
const TS: f64 = 1e-3;
const LIMIT: f64 = 2.5;

/// One joint, the pot as its only measurement and state: u = k·(r − θ̂), x̂ = the pot reading;
/// joint range ±2.5 rad, 2 rad/s, ±10 V, the 1DOF rig's numbers. The declared ρ = 0.5 whatever
/// `k` (a forged certificate when k < 0).
fn p_controller(k: f64) -> Artifact {
    let b = ArtifactBuilder::new(1, 1, 1, 1)
        .ts(TS)
        .integral(false)
        .point(move |_, p| {
            p.a_d = Mat::scaled_identity(1, 1.0);
            p.b_d = Mat::from_rows(&[&[G * TS]]);
            p.k_est = Mat::scaled_identity(1, 1.0);
            p.k_c = Mat::from_rows(&[&[k]]);
            p.n_x = Mat::from_rows(&[&[1.0]]);
        });
    let mut l = b.default_limits();
    l.joint_min = vec![-LIMIT];
    l.joint_max = vec![LIMIT];
    l.rate_max = vec![2.0];
    b.limits(l).build()
}

fn runner(a: &Artifact, spec: &str) -> Runner {
    Runner::new(
        a,
        Reference::parse(spec, &ReferenceContext::from_artifact(a)).unwrap(),
    )
    .unwrap()
}

/// The closed loop from rest at θ = 0 for `steps` samples: (the fault and its step if any,
/// max |θ|, every output).
fn closed_loop(r: &mut Runner, steps: usize) -> (Option<(Fault, usize)>, f64, Vec<f64>) {
    let mut rng = Rng(5);
    let (mut theta, mut u, mut us, mut max) = (0.0f64, [0.0], Vec::new(), 0.0f64);
    for k in 0..steps {
        let y = [theta + rng.uniform(-5e-4, 5e-4)];
        if k == 0 {
            r.start(&y);
        }
        let res = r.step(k as f64 * TS, &y, &mut u);
        us.push(u[0]);
        if let Err(f) = res {
            return (Some((f, k)), max, us);
        }
        theta += TS * G * u[0];
        max = max.max(theta.abs());
    }
    (None, max, us)
}

#[test]
fn the_default_guards_follow_from_the_joint_range_rate_and_period() {
    let g = GuardLimits::defaults_for(&p_controller(20.0));
    assert_eq!(g.reference_margin, [0.5]); // 10 % of 5 rad
    assert_eq!(g.following_error_max, [1.0]); // min(0.5 s · 2 rad/s, 20 % of 5 rad)
    assert_eq!(g.following_error_time, 0.02);
    assert_eq!(g.divergence_time, 0.05);
    assert!((g.divergence_growth - 0.15).abs() < 1e-15); // 2 rad/s · 50 ms + 0.05 rad
    // A slow joint gets the tighter, rate-based bound; a short range the span-based one.
    let mut a = ArtifactBuilder::new(2, 2, 2, 2).ts(TS).build();
    a.limits.joint_min = vec![-2.5, -0.5];
    a.limits.joint_max = vec![2.5, 0.5];
    a.limits.rate_max = vec![1.5, 2.0];
    let g = GuardLimits::defaults_for(&a);
    assert_eq!(g.reference_margin, [0.5, 0.1]);
    assert_eq!(g.following_error_max, [0.75, 0.2]);
    assert!(g.check(&a).is_ok());
    assert_eq!(guard::MARGIN_FRACTION, 0.1);
}

#[test]
fn bad_guard_limits_are_refused_naming_the_field_and_the_joint() {
    let a = p_controller(20.0);
    let ok = GuardLimits::defaults_for(&a);
    type Edit = fn(&mut GuardLimits);
    let cases: [(Edit, &str); 8] = [
        (
            |g| g.reference_margin = vec![2.5],
            "reference_margin of joint 1 = 2.5 rad",
        ),
        (
            |g| g.reference_margin = vec![-0.1],
            "reference_margin of joint 1 = -0.1",
        ),
        (
            |g| g.reference_margin = vec![0.1, 0.1],
            "reference_margin has 2 entries",
        ),
        (
            |g| g.following_error_max = vec![f64::NAN],
            "following_error_max of joint 1 = NaN",
        ),
        (
            |g| g.following_error_max = vec![0.0],
            "following_error_max of joint 1 = 0",
        ),
        (
            |g| g.following_error_time = f64::INFINITY,
            "following_error_time = inf",
        ),
        (|g| g.divergence_time = 0.0, "divergence_time = 0 s"),
        (|g| g.divergence_growth = -1.0, "divergence_growth = -1 rad"),
    ];
    let mut r = runner(&a, "hold");
    for (edit, msg) in cases {
        let mut g = ok.clone();
        edit(&mut g);
        let e = r.set_guards(&g).unwrap_err().to_string();
        assert!(e.contains("guard limits: ") && e.contains(msg), "{e}");
    }
    assert_eq!(
        r.guards(),
        &ok,
        "a refused set leaves the guards as they were"
    );
    // ∞ turns a bound or the divergence guard off.
    let mut g = ok.clone();
    g.following_error_max = vec![f64::INFINITY];
    g.divergence_time = f64::INFINITY;
    r.set_guards(&g).unwrap();
    assert_eq!(r.guards(), &g);
}

#[test]
fn the_shaper_keeps_the_margin_inside_the_fault_limits() {
    let a = p_controller(20.0);
    let mut s = ReferenceShaper::from_artifact(&a);
    assert_eq!(s.range(), (&[-2.0][..], &[2.0][..]));
    assert_eq!(s.fault_range(), (&[-2.5][..], &[2.5][..]));
    // Unstarted: a reference at (or beyond) the limit is clamped inside the margin.
    let mut out = [0.0];
    s.shape(&[2.5], &mut out);
    assert_eq!(out, [2.0]);
    // Started from a joint between the shaped range and the limit: bumpless, then rate-limited
    // back inside (2 rad/s · 1 ms per sample).
    s.reset(&[2.3]);
    s.shape(&[2.5], &mut out);
    assert!((out[0] - 2.298).abs() < 1e-12, "{}", out[0]);
    for _ in 0..1000 {
        s.shape(&[f64::INFINITY], &mut out);
    }
    assert_eq!(out, [2.298], "a non-finite reference holds");
    for _ in 0..3000 {
        s.shape(&[-7.0], &mut out);
    }
    assert_eq!(out, [-2.0]);
    // An explicit margin; one of half the range or more leaves the midpoint.
    let mut s =
        ReferenceShaper::with_margin(&[-1.0, 0.0], &[1.0, 1.0], &[0.25, 3.0], &[1.0; 2], TS);
    assert_eq!(s.range(), (&[-0.75, 0.5][..], &[0.75, 0.5][..]));
    s.set_margin(&[0.0]);
    assert_eq!(s.range(), (&[-1.0, 0.0][..], &[1.0, 1.0][..]));
    // Without a margin (ReferenceShaper::new) the fault limit itself is the clamp.
    let mut s = ReferenceShaper::new(&[-2.5], &[2.5], &[2.0], TS);
    s.shape(&[2.5], &mut out);
    assert_eq!(out, [2.5]);
}

#[test]
fn a_reference_at_the_joint_limit_never_faults_in_closed_loop() {
    // A stable loop (ρ = 1 − ts·g·k = 0.989) sent to the limit, then commanded to the other one.
    let a = p_controller(20.0);
    let mut r = runner(&a, "step:2.5");
    let (fault, max, _) = closed_loop(&mut r, 4000);
    assert_eq!(fault, None);
    assert!((max - 2.0).abs() < 0.01, "max |θ| {max}");
    r.set_target(&[-2.5]).unwrap();
    let (fault, ..) = closed_loop(&mut r, 4000);
    assert_eq!(fault, None);
    assert_eq!(r.reference(), &[-2.0]);
    // Without the margin the same reference sits on the fault limit and the pot's noise trips it.
    let mut r = runner(&a, "step:2.5");
    let mut g = GuardLimits::defaults_for(&a);
    g.reference_margin = vec![0.0];
    r.set_guards(&g).unwrap();
    let (fault, ..) = closed_loop(&mut r, 4000);
    assert!(
        matches!(fault, Some((Fault::JointOutOfRange { .. }, _))),
        "{fault:?}"
    );
}

#[test]
fn a_forged_positive_feedback_controller_trips_the_divergence_guard_long_before_the_limit() {
    // k = −20 V/rad with the certificate left at ρ = 0.5: the pot noise grows at e^{11 t}.
    let a = p_controller(-20.0);
    let mut r = runner(&a, "hold");
    let (fault, max, us) = closed_loop(&mut r, 5000);
    let (f, k) = fault.expect("a guard trips");
    assert!(matches!(f, Fault::Divergence { joint: 0, .. }), "{f:?}");
    assert_eq!(f.bit(), fault_bits::DIVERGENCE);
    assert_eq!(r.controller().fault_word(), fault_bits::DIVERGENCE);
    assert_eq!(us[k], 0.0, "the safe output");
    assert_eq!(r.controller().last_u(), &[0.0]);
    assert!(
        us[k - 49..k].iter().all(|u| u.abs() == 10.0),
        "at full output before"
    );
    // It saturates at |r − θ| = 0.5 rad (10 V at 20 V/rad) and trips 50 ms of 5.5 rad/s later.
    assert!(
        max < 0.85,
        "max |θ| {max} rad, 90 % of the range is {}",
        0.9 * LIMIT
    );
    // Without the divergence guard, the following-error guard trips at 1 rad (+ 20 ms of 5.5
    // rad/s); without both, the joint limit.
    let mut g = GuardLimits::defaults_for(&a);
    g.divergence_time = f64::INFINITY;
    r.set_guards(&g).unwrap();
    let (fault, max, _) = closed_loop(&mut r, 5000);
    let (f, _) = fault.unwrap();
    let Fault::FollowingError {
        joint: 0,
        error,
        bound: 1.0,
        time,
    } = f
    else {
        panic!("{f:?}")
    };
    assert!(error.abs() > 1.0 && error.abs() < 1.2 && time > 0.02 && time < 0.022);
    assert!(max < 1.2, "max |θ| {max}");
    let mut r = runner(&a, "hold");
    r.set_guards(&GuardLimits::disabled(1)).unwrap();
    let (fault, ..) = closed_loop(&mut r, 5000);
    assert!(
        matches!(fault, Some((Fault::JointOutOfRange { .. }, _))),
        "{fault:?}"
    );
}

#[test]
fn the_following_error_guard_trips_after_its_time_and_forgives_a_dip() {
    let a = p_controller(0.0); // does nothing: the test sets the joint angle
    let mut r = runner(&a, "hold");
    let mut u = [0.0];
    r.start(&[0.0]);
    // 20 samples (20 ms) above 1 rad are tolerated, a sample back inside resets the count …
    for k in 0..20 {
        r.step(k as f64 * TS, &[1.01], &mut u).unwrap();
    }
    r.step(0.02, &[0.99], &mut u).unwrap();
    for k in 0..20 {
        r.step(k as f64 * TS, &[-1.5], &mut u).unwrap();
    }
    // … the 21st in a row trips.
    let f = r.step(0.05, &[-1.5], &mut u).unwrap_err();
    assert_eq!(
        f,
        Fault::FollowingError {
            joint: 0,
            error: 1.5,
            bound: 1.0,
            time: 21.0 * TS
        }
    );
    assert_eq!(
        f.to_string(),
        "joint 0 following error 1.500 rad > 1.000 rad for 0.021 s"
    );
    assert_eq!(
        ctl::Controller::describe_fault(&a, f),
        "joint 1 is 1.500 rad from its reference, beyond the following-error bound ±1 rad for \
         0.021 s"
    );
    // A new start forgets the history.
    r.start(&[-1.5]);
    for k in 0..100 {
        r.step(k as f64 * TS, &[-1.5], &mut u).unwrap();
    }
}

#[test]
fn the_divergence_guard_needs_one_side_held_and_the_error_growing_beyond_the_reference() {
    // u0 = 20 V: the output always saturates at +10 V whatever the joint does.
    let mut a = p_controller(0.0);
    a.points[0].u0 = vec![20.0];
    let mut r = runner(&a, "hold");
    let mut u = [0.0];
    r.start(&[0.0]);
    // Saturated, error steady at 0.3 rad: not diverging, for any length of time.
    for k in 0..500 {
        r.step(k as f64 * TS, &[0.3], &mut u).unwrap();
        assert_eq!(u, [10.0]);
    }
    // The error grows by 0.004 rad per sample from here: past 0.15 rad after 38 samples, but
    // the window is 50 samples of saturation … counted from its start 500 samples ago, so the
    // growth trips as soon as it exceeds 0.15 rad.
    let mut k = 0;
    let f = loop {
        k += 1;
        let y = 0.3 + 0.004 * k as f64;
        if let Err(f) = r.step(0.5 + k as f64 * TS, &[y], &mut u) {
            break f;
        }
    };
    assert_eq!(k, 38);
    let Fault::Divergence {
        joint: 0,
        error,
        growth,
        time,
    } = f
    else {
        panic!("{f:?}")
    };
    assert!(
        (error + 0.452).abs() < 1e-9 && (growth - 0.152).abs() < 1e-9,
        "{f:?}"
    );
    assert!((time - 0.538).abs() < 1e-9, "{time}");
    assert_eq!(u, [0.0]);
    assert!(
        f.to_string()
            .starts_with("diverging: saturated 0.538 s, joint 0 error -0.452")
    );
    // A fresh saturation must last the whole window: 49 samples of fast growth do not trip.
    r.start(&[0.0]);
    for k in 0..49 {
        r.step(k as f64 * TS, &[0.01 * k as f64], &mut u).unwrap();
    }
    assert!(r.step(0.049, &[0.49], &mut u).is_err(), "the 50th does");
    // Unsaturated, no divergence however fast the error grows (the following error decides).
    let mut a = p_controller(0.0);
    a.points[0].u0 = vec![5.0];
    let mut r = runner(&a, "hold");
    r.start(&[0.0]);
    for k in 0..90 {
        r.step(k as f64 * TS, &[0.01 * k as f64], &mut u).unwrap();
    }
}

/// The rig's `[safety]` bounds replace the default rule; a controller narrower than the rig keeps
/// its references inside both its own range less the default margin and the rig's less the rig's.
#[test]
fn the_rigs_safety_bounds_override_the_defaults_and_a_narrower_controller_keeps_both_margins() {
    let a = ctl::testing::ArtifactBuilder::new(2, 1, 2, 1).build();
    let mut env = model::load_rig(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../configs/rig1dof-horizontal.toml"
    )))
    .unwrap()
    .envelope();
    env.reference_margin = Some(vec![0.5]);
    env.following_error = Some(vec![0.7]);
    env.following_time = Some(0.03);
    env.divergence_time = Some(0.04);
    let mut wide = a.clone();
    wide.limits.joint_min = env.joint_min.clone();
    wide.limits.joint_max = env.joint_max.clone();
    let g = GuardLimits::for_rig(&wide, &env);
    assert_eq!(g.reference_margin, vec![0.5]);
    assert_eq!(g.following_error_max, vec![0.7]);
    assert_eq!((g.following_error_time, g.divergence_time), (0.03, 0.04));
    // Narrowed to ±0.3 rad: the rig's ±2.0 reference range is wider, the controller's own
    // default margin (10 % of its 0.6 rad span) decides.
    let mut narrow = a.clone();
    narrow.limits.joint_min = vec![-0.3];
    narrow.limits.joint_max = vec![0.3];
    let g = GuardLimits::for_rig(&narrow, &env);
    assert!(
        (g.reference_margin[0] - 0.06).abs() < 1e-12,
        "{:?}",
        g.reference_margin
    );
    g.check(&narrow).unwrap();
    // Narrowed to [-2.4, 2.4]: its own default margin (0.48) keeps the references at ±1.92,
    // inside the rig's ±2.0.
    let mut near = a.clone();
    near.limits.joint_min = vec![-2.4];
    near.limits.joint_max = vec![2.4];
    let g = GuardLimits::for_rig(&near, &env);
    assert!(
        (g.reference_margin[0] - 0.48).abs() < 1e-12,
        "{:?}",
        g.reference_margin
    );
    // Without [safety] guard keys the default rule applies.
    env.reference_margin = None;
    env.following_error = None;
    env.following_time = None;
    env.divergence_time = None;
    assert_eq!(
        GuardLimits::for_rig(&wide, &env),
        GuardLimits::defaults_for(&wide)
    );
}
