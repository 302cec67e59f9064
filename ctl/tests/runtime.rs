//! The runtime step on hand-built artifacts: (a) hand-computed values, (b) schedule equivalence,
//! (c) interpolation exactness.

mod common;

use common::*;
use ctl::testing::ArtifactBuilder;
use ctl::{Artifact, AxisVar, Controller, GridPoint, Mat};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// (a) With k_est = 0 the step is plain arithmetic we can do by hand (values in the comments).
/// The double integrator of (a), with the feedforward terms `ff` (ff_x, ff_u) if given.
fn hand_artifact(ff: Option<(Mat, Mat)>) -> Artifact {
    ArtifactBuilder::new(2, 1, 2, 1)
        .point(move |_, pt| {
            pt.a_d = Mat::from_rows(&[&[1.0, 0.1], &[0.0, 1.0]]);
            pt.b_d = Mat::from_rows(&[&[0.005], &[0.1]]);
            pt.c_m = Mat::scaled_identity(2, 1.0);
            pt.c_c = Mat::scaled_identity(2, 1.0);
            pt.k_c = Mat::from_rows(&[&[2.0, 0.5]]);
            pt.k_z = Mat::from_rows(&[&[-0.3]]);
            pt.x0 = vec![0.1, 0.0];
            pt.u0 = vec![0.2];
            pt.y0 = vec![0.1, 0.0];
            pt.n_x = Mat::from_rows(&[&[1.0], &[0.0]]);
            pt.n_u = Mat::from_rows(&[&[0.05]]);
            if let Some((x, u)) = &ff {
                pt.ff_x = x.clone();
                pt.ff_u = u.clone();
            }
        })
        .build()
}

#[test]
fn step_equals_hand_computed_values() {
    let mut a = hand_artifact(None);
    a.limits.u_max = vec![0.58];
    let mut c = Controller::new(&a).unwrap();
    let mut u = [0.0];
    // Step 1: bumpless x̂ = x0 + (y − y0) = [0.3, 0.1]; r0 = 0.1, x_ref = [0.5, 0], u_ref = 0.22;
    // u = 0.22 − (2·(−0.2) + 0.5·0.1) − 0 = 0.57.
    c.step(&[0.3, 0.1], &[0.5], &mut u).unwrap();
    assert!(close(u[0], 0.57, 1e-14), "{}", u[0]);
    assert!(close(c.estimate()[0], 0.3, 1e-15) && close(c.estimate()[1], 0.1, 1e-15));
    assert_eq!(c.integral(), &[0.0]);
    // z(1) = 0 + (0.5 − 0.3) = 0.2; x̂(1|0) = x0 + a_d(x̂ − x0) + b_d(u − u0)
    //      = [0.1 + 0.2 + 0.01 + 0.00185, 0.1 + 0.037] = [0.31185, 0.137].
    assert!(close(c.integral_next()[0], 0.2, 1e-15));
    assert!(
        close(c.prediction()[0], 0.31185, 1e-14),
        "{:?}",
        c.prediction()
    );
    assert!(close(c.prediction()[1], 0.137, 1e-14));
    // Step 2 (k_est = 0: x̂ = prediction): v = 0.22 − (2·(−0.18815) + 0.5·0.137) + 0.3·0.2
    //      = 0.22 + 0.3078 + 0.06 = 0.5878, saturated to u_max = 0.58.
    let mut c_no_aw = c.clone();
    c_no_aw.set_anti_windup(false);
    c.step(&[0.32, 0.12], &[0.5], &mut u).unwrap();
    assert_eq!(u, [0.58]);
    assert!(
        close(c.last_u_unsaturated()[0], 0.5878, 1e-14),
        "{:?}",
        c.last_u_unsaturated()
    );
    assert_eq!(c.saturation(), &[1]);
    assert!(close(c.controlled()[0], 0.31185, 1e-14) && close(c.controlled()[1], 0.137, 1e-14));
    assert_eq!(c.last_u(), &u);
    assert_eq!(c.fault_word(), 0);
    // The time update uses the applied u: x̂(2|1) = x0 + a_d·[0.21185, 0.137] + b_d·(0.58 − 0.2)
    //      = [0.1 + 0.22555 + 0.0019, 0.137 + 0.038] = [0.32745, 0.175].
    assert!(
        close(c.prediction()[0], 0.32745, 1e-14),
        "{:?}",
        c.prediction()
    );
    assert!(close(c.prediction()[1], 0.175, 1e-14));
    // Δz = 0.5 − 0.31185 would raise −k_z·z, deepening the saturation: frozen at 0.2.
    assert_eq!(c.integral_next(), &[0.2]);
    // Without anti-windup the integrator advances: 0.2 + 0.18815.
    c_no_aw.step(&[0.32, 0.12], &[0.5], &mut u).unwrap();
    assert!(close(c_no_aw.integral_next()[0], 0.38815, 1e-14));
}

fn random_point(rng: &mut Rng, n: usize, m: usize, p: usize, j: usize) -> GridPoint {
    let mut r = |rows: usize, cols: usize, s: f64| Mat {
        rows,
        cols,
        data: (0..rows * cols).map(|_| rng.uniform(-s, s)).collect(),
    };
    let mut a_d = r(n, n, 0.05);
    for i in 0..n {
        a_d.data[i * n + i] += 0.6;
    }
    GridPoint {
        at: vec![],
        a_d,
        b_d: r(n, m, 0.2),
        c_m: r(p, n, 1.0),
        c_c: r(2 * j, n, 1.0),
        k_est: r(n, p, 0.2),
        k_c: r(m, n, 1.0),
        k_z: r(m, j, 0.3),
        x0: r(1, n, 0.1).data,
        u0: r(1, m, 0.1).data,
        y0: r(1, p, 0.1).data,
        n_x: r(n, j, 1.0),
        n_u: r(m, j, 0.5),
        ff_x: r(n, 2 * j, 0.3),
        ff_u: r(m, 2 * j, 0.2),
        rho: 0.7,
    }
}

/// (a′) The model feedforward adds ff_x·ṙ to x_ref and ff_u·ṙ to u_ref, by hand: K = 1,
/// ff_x = [0; 1], ff_u = 0.1, ṙ = 0.4 on the controller of (a) at its first step.
#[test]
fn planned_step_equals_hand_computed_values() {
    let a = hand_artifact(Some((
        Mat::from_rows(&[&[0.0], &[1.0]]),
        Mat::from_rows(&[&[0.1]]),
    )));
    let mut c = Controller::new(&a).unwrap();
    assert_eq!(c.dims().k, 1);
    let mut u = [0.0];
    // x̂ = [0.3, 0.1]; x_ref = [0.5, 0.4], u_ref = 0.22 + 0.04 = 0.26;
    // u = 0.26 − (2·(−0.2) + 0.5·(−0.3)) = 0.81.
    c.step_planned(&[0.3, 0.1], &[0.5], &[0.4], &mut u).unwrap();
    assert!(close(u[0], 0.81, 1e-14), "{}", u[0]);
    // Without derivatives it is the static law of (a).
    let mut c = Controller::new(&a).unwrap();
    c.step(&[0.3, 0.1], &[0.5], &mut u).unwrap();
    assert!(close(u[0], 0.57, 1e-14), "{}", u[0]);
    // A wrong number of derivatives or a non-finite one is a fault with 0 V out.
    assert!(
        c.step_planned(&[0.3, 0.1], &[0.5], &[0.4, 0.0], &mut u)
            .is_err()
    );
    assert_eq!(u, [0.0]);
    assert!(
        c.step_planned(&[0.3, 0.1], &[0.5], &[f64::NAN], &mut u)
            .is_err()
    );
    assert_eq!(u, [0.0]);
}

/// (b) A schedule with the same controller at every point is bit for bit the fixed controller.
#[test]
fn equal_gains_everywhere_behave_exactly_as_the_single_point_controller() {
    let (n, m, p, j) = (5, 2, 4, 2);
    let base = random_point(&mut Rng(7), n, m, p, j);
    let b1 = base.clone();
    let fixed = ArtifactBuilder::new(n, m, p, j)
        .point(move |_, pt| *pt = b1.clone())
        .build();
    let b2 = base.clone();
    let scheduled = ArtifactBuilder::new(n, m, p, j)
        .axis(AxisVar::Theta2, &[-1.0, -0.2, 0.4, 1.0])
        .axis(AxisVar::Payload, &[0.0, 0.3, 0.7])
        .point(move |at, pt| {
            *pt = b2.clone();
            pt.at = at.to_vec();
        })
        .build();
    let mut cf = Controller::new(&fixed).unwrap();
    let mut cs = Controller::new(&scheduled).unwrap();
    let mut rng = Rng(11);
    let (mut uf, mut us) = ([0.0; 2], [0.0; 2]);
    for k in 0..400 {
        let y: Vec<f64> = (0..p).map(|_| rng.uniform(-1.5, 1.5)).collect();
        let r = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
        let derivs: Vec<f64> = (0..4).map(|_| rng.uniform(-2.0, 2.0)).collect();
        if k % 7 == 0 {
            let kg = rng.uniform(-0.2, 0.9);
            cs.set_payload(kg).unwrap();
        }
        cf.step_planned(&y, &r, &derivs, &mut uf).unwrap();
        cs.step_planned(&y, &r, &derivs, &mut us).unwrap();
        assert_eq!(uf.map(f64::to_bits), us.map(f64::to_bits), "step {k}");
        assert_eq!(cf.estimate(), cs.estimate());
        assert_eq!(cf.integral_next(), cs.integral_next());
    }
}

/// Value of entry `e` of every matrix: multilinear in the axis values.
fn multilinear(e: usize, s: &[f64]) -> f64 {
    let e = e as f64;
    let mut v = 0.3 + 0.01 * e;
    let c = [1.0 + 0.1 * e, -0.7 + 0.05 * e, 0.4 - 0.02 * e];
    for (k, &x) in s.iter().enumerate() {
        v += c[k] * x;
    }
    if s.len() >= 2 {
        v += (0.5 - 0.03 * e) * s[0] * s[1];
    }
    if s.len() >= 3 {
        v += 0.2 * s[0] * s[2] - 0.1 * s[1] * s[2] + 0.25 * s[0] * s[1] * s[2];
    }
    v
}

fn affine_artifact(axes: &[(AxisVar, &[f64])]) -> Artifact {
    let mut b = ArtifactBuilder::new(3, 2, 3, 2);
    for (v, g) in axes {
        b = b.axis(*v, g);
    }
    b.point(|at, pt| {
        for (e, v) in pt.k_c.data.iter_mut().enumerate() {
            *v = multilinear(e, at);
        }
        for (e, v) in pt.n_x.data.iter_mut().enumerate() {
            *v = multilinear(e + 10, at);
        }
        pt.x0[2] = multilinear(3, at);
    })
    .build()
}

/// Step at scheduling values `s` (θ_b1 from y[0], θ_b2 from y[1], payload set) and return k_c.
fn k_c_at(c: &mut Controller, axes: &[(AxisVar, &[f64])], s: &[f64]) -> Vec<f64> {
    let mut y = [0.0; 3];
    for ((v, _), &x) in axes.iter().zip(s) {
        match v {
            AxisVar::Theta1 => y[0] = x,
            AxisVar::Theta2 => y[1] = x,
            AxisVar::Payload => c.set_payload(x).unwrap(),
        }
    }
    let mut u = [0.0; 2];
    c.step(&y, &[0.0, 0.0], &mut u).unwrap();
    c.current("k_c").unwrap().to_vec()
}

/// (c) Multilinear interpolation reproduces a function multilinear in the axes, is exact at the
/// grid points and clamps outside the grid; a one-value axis drops out exactly.
#[test]
fn interpolation_is_exact_on_multilinear_functions() {
    let g1: &[f64] = &[-1.2, -0.3, 0.5, 1.1];
    let g2: &[f64] = &[-0.9, 0.1, 1.3];
    let g3: &[f64] = &[0.0, 0.25, 1.0];
    let cases: Vec<Vec<(AxisVar, &[f64])>> = vec![
        vec![(AxisVar::Payload, g3)],
        vec![(AxisVar::Theta2, g2), (AxisVar::Payload, g3)],
        vec![
            (AxisVar::Theta1, g1),
            (AxisVar::Theta2, g2),
            (AxisVar::Payload, g3),
        ],
    ];
    let mut rng = Rng(3);
    for axes in &cases {
        let a = affine_artifact(axes);
        let mut c = Controller::new(&a).unwrap();
        for _ in 0..200 {
            let s: Vec<f64> = axes
                .iter()
                .map(|(_, g)| rng.uniform(g[0] - 0.3, g[g.len() - 1] + 0.3))
                .collect();
            let clamped: Vec<f64> = axes
                .iter()
                .zip(&s)
                .map(|((_, g), &x)| x.max(g[0]).min(g[g.len() - 1]))
                .collect();
            let k = k_c_at(&mut c, axes, &s);
            assert_eq!(c.scheduling_point(), &clamped[..]);
            for (e, &v) in k.iter().enumerate() {
                let want = multilinear(e, &clamped);
                assert!(
                    close(v, want, 1e-12),
                    "{axes:?} at {s:?}: k_c[{e}] = {v}, want {want}"
                );
            }
            let x0 = c.current("x0").unwrap()[2];
            assert!(close(x0, multilinear(3, &clamped), 1e-12));
        }
        // At every grid point the stored bits come back.
        for pt in &a.points {
            let k = k_c_at(&mut c, axes, &pt.at);
            assert_eq!(k, pt.k_c.data, "at {:?}", pt.at);
        }
    }
    // A one-value axis drops out: the schedule over (θ_b2 = {0.2}) × payload is exactly the
    // payload-only schedule evaluated at θ_b2 = 0.2.
    let deg = affine_artifact(&[(AxisVar::Theta2, &[0.2]), (AxisVar::Payload, g3)]);
    let mut c = Controller::new(&deg).unwrap();
    for _ in 0..50 {
        let (th, pl) = (rng.uniform(-2.0, 2.0), rng.uniform(-0.1, 1.1));
        let k = k_c_at(
            &mut c,
            &[(AxisVar::Theta2, &[0.2]), (AxisVar::Payload, g3)],
            &[th, pl],
        );
        let pl = pl.clamp(0.0, 1.0);
        for (e, &v) in k.iter().enumerate() {
            assert!(close(v, multilinear(e, &[0.2, pl]), 1e-12));
        }
    }
}

/// `init_state` replaces the bumpless fit: with k_est = 0 the first control uses exactly the given
/// prediction and integral state; wrong lengths are refused.
#[test]
fn init_state_sets_the_prediction_and_the_integral() {
    let a = ArtifactBuilder::new(2, 1, 1, 1)
        .point(|_, pt| {
            pt.k_c = Mat::from_rows(&[&[1.5, 0.25]]);
            pt.k_z = Mat::from_rows(&[&[-0.5]]);
            pt.n_x = Mat::from_rows(&[&[1.0], &[0.0]]);
        })
        .build();
    let mut c = Controller::new(&a).unwrap();
    c.init_state(&[0.2, -0.4], &[0.3]).unwrap();
    let mut u = [0.0];
    c.step(&[2.5], &[0.6], &mut u).unwrap();
    // u = −1.5·(0.2 − 0.6) − 0.25·(−0.4) + 0.5·0.3 = 0.6 + 0.1 + 0.15 = 0.85.
    assert!(close(u[0], 0.85, 1e-15), "{}", u[0]);
    assert_eq!(c.estimate(), &[0.2, -0.4]);
    use ctl::runtime::SliceKind;
    let e = c.init_state(&[0.0], &[0.0]).unwrap_err();
    assert_eq!(
        e,
        ctl::Fault::WrongLength {
            slice: SliceKind::State,
            got: 1,
            expected: 2
        }
    );
    let e = c.init_state(&[0.0, 0.0], &[]).unwrap_err();
    assert_eq!(
        e,
        ctl::Fault::WrongLength {
            slice: SliceKind::Integral,
            got: 0,
            expected: 1
        }
    );
}
