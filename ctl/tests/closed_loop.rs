//! (d) the closed loop of a plant simulated here with the runtime equals the linear closed-loop
//! prediction; (e) anti-windup bounds the overshoot after a long saturation.

mod common;

use common::*;
use ctl::testing::ArtifactBuilder;
use ctl::{Artifact, Controller, GridPoint, Mat};

struct Di {
    a: M,
    b: M,
    c_m: M,
    k_c: M,
    k_z: M,
    l: M,
}

/// Double integrator θ̈ = u sampled at T, LQR with integral (§19.5) and a Kalman filter on the
/// position measurement, all computed here by iterating the Riccati recursions.
fn double_integrator(ts: f64) -> Di {
    let a = vec![vec![1.0, ts], vec![0.0, 1.0]];
    let b = vec![vec![ts * ts / 2.0], vec![ts]];
    let a_aug = vec![
        vec![1.0, ts, 0.0],
        vec![0.0, 1.0, 0.0],
        vec![-1.0, 0.0, 1.0],
    ];
    let b_aug = vec![b[0].clone(), b[1].clone(), vec![0.0]];
    let q = vec![
        vec![100.0, 0.0, 0.0],
        vec![0.0, 1.0, 0.0],
        vec![0.0, 0.0, 20.0],
    ];
    let k = dlqr(&a_aug, &b_aug, &q, &vec![vec![0.05]]);
    let c_m = vec![vec![1.0, 0.0]];
    let qw = vec![vec![0.0, 0.0], vec![0.0, 1e-2]];
    let l = dlqe(&a, &c_m, &qw, &vec![vec![1e-4]]);
    Di {
        a,
        b,
        c_m,
        k_c: vec![vec![k[0][0], k[0][1]]],
        k_z: vec![vec![k[0][2]]],
        l,
    }
}

fn di_artifact(d: &Di, ts: f64, u_lim: f64, x0: f64) -> Artifact {
    let pt = GridPoint {
        at: vec![],
        a_d: to_mat(&d.a),
        b_d: to_mat(&d.b),
        c_m: to_mat(&d.c_m),
        c_c: Mat::scaled_identity(2, 1.0),
        k_est: to_mat(&d.l),
        k_c: to_mat(&d.k_c),
        k_z: to_mat(&d.k_z),
        x0: vec![x0, 0.0],
        u0: vec![0.0],
        y0: vec![x0],
        n_x: Mat::from_rows(&[&[1.0], &[0.0]]),
        n_u: Mat::zeros(1, 1),
        ff_x: Mat::zeros(2, 0),
        ff_u: Mat::zeros(1, 0),
        rho: 0.99,
    };
    let mut a = ArtifactBuilder::new(2, 1, 1, 1)
        .ts(ts)
        .point(move |_, p| *p = pt.clone())
        .build();
    a.limits.u_min = vec![-u_lim];
    a.limits.u_max = vec![u_lim];
    a.limits.y_min = vec![-1000.0];
    a.limits.y_max = vec![1000.0];
    a.limits.joint_min = vec![-1000.0];
    a.limits.joint_max = vec![1000.0];
    a
}

/// (d) Plant simulated here + this controller = the closed-loop matrix prediction, to 1e-9.
#[test]
fn closed_loop_equals_linear_prediction() {
    let ts = 0.01;
    let d = double_integrator(ts);
    let a = di_artifact(&d, ts, 1e6, 0.3);
    let mut ctl = Controller::new(&a).unwrap();
    // ξ = [x; x̂(t|t−1); z], ξ' = A_cl ξ + B_cl r (the offsets x0 = [0.3, 0], y0 = 0.3 cancel).
    let lc = mul(&d.l, &d.c_m);
    let i_lc = sub(&eye(2), &lc);
    let bk = mul(&d.b, &d.k_c);
    let cp = vec![vec![1.0, 0.0]];
    let nx = vec![vec![1.0], vec![0.0]];
    let mut acl = zeros(5, 5);
    let mut bcl = [0.0; 5];
    let blocks: [(usize, usize, M); 9] = [
        (0, 0, sub(&d.a, &mul(&bk, &lc))),
        (0, 2, scale(&mul(&bk, &i_lc), -1.0)),
        (0, 4, scale(&mul(&d.b, &d.k_z), -1.0)),
        (2, 0, sub(&mul(&d.a, &lc), &mul(&bk, &lc))),
        (2, 2, mul(&sub(&d.a, &bk), &i_lc)),
        (2, 4, scale(&mul(&d.b, &d.k_z), -1.0)),
        (4, 0, scale(&mul(&cp, &lc), -1.0)),
        (4, 2, scale(&mul(&cp, &i_lc), -1.0)),
        (4, 4, eye(1)),
    ];
    for (r0, c0, blk) in blocks {
        for (i, row) in blk.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                acl[r0 + i][c0 + j] = *v;
            }
        }
    }
    let bkn = mul(&bk, &nx);
    bcl[0] = bkn[0][0];
    bcl[1] = bkn[1][0];
    bcl[2] = bkn[0][0];
    bcl[3] = bkn[1][0];
    bcl[4] = 1.0;

    let r = 0.8;
    let mut x = [0.5, 0.1];
    // Bumpless start: x̂(0|−1) = x0 + c_m⁺ (y − y0) = [0.5, 0].
    let mut xi = vec![0.5, 0.1, 0.5, 0.0, 0.0];
    let mut u = [0.0];
    let mut worst = 0.0f64;
    for k in 0..3000 {
        let y = [x[0]];
        ctl.step(&y, &[r], &mut u).unwrap();
        x = [x[0] + ts * x[1] + ts * ts / 2.0 * u[0], x[1] + ts * u[0]];
        let next: Vec<f64> = (0..5)
            .map(|i| (0..5).map(|j| acl[i][j] * xi[j]).sum::<f64>() + bcl[i] * r)
            .collect();
        xi = next;
        let got = [
            x[0],
            x[1],
            ctl.prediction()[0],
            ctl.prediction()[1],
            ctl.integral_next()[0],
        ];
        for i in 0..5 {
            worst = worst.max((got[i] - xi[i]).abs());
        }
        assert!(
            worst <= 1e-9,
            "step {k}: simulated {got:?} vs predicted {xi:?}"
        );
    }
    // And the loop does its job: the integral action brings the position to the reference.
    assert!((x[0] - r).abs() < 1e-6, "final position {}", x[0]);
}

/// A stable first-order plant x' = 0.98 x + 0.02 (u + d) (DC gain 1) with LQR + integral and a
/// Kalman filter; a load d = −0.9 during the first 3 s keeps u at its limit 1 V while the output
/// cannot reach r = 0.5. Returns the peak overshoot above r after the load is released and the
/// time spent saturated.
fn overshoot(anti_windup: bool) -> (f64, f64) {
    let (ts, ad, bd) = (0.01, 0.98, 0.02);
    let k = dlqr(
        &vec![vec![ad, 0.0], vec![-1.0, 1.0]],
        &vec![vec![bd], vec![0.0]],
        &vec![vec![10.0, 0.0], vec![0.0, 0.5]],
        &vec![vec![0.1]],
    );
    let l = dlqe(
        &vec![vec![ad]],
        &vec![vec![1.0]],
        &vec![vec![1e-3]],
        &vec![vec![1e-3]],
    );
    let (kc, kz, le) = (k[0][0], k[0][1], l[0][0]);
    assert!(
        kz < 0.0,
        "integral gain sign: u = −k_z z with z accumulating r − y"
    );
    let mut a = ArtifactBuilder::new(1, 1, 1, 1)
        .ts(ts)
        .point(move |_, pt| {
            pt.a_d = Mat::from_rows(&[&[ad]]);
            pt.b_d = Mat::from_rows(&[&[bd]]);
            pt.c_m = Mat::from_rows(&[&[1.0]]);
            pt.c_c = Mat::from_rows(&[&[1.0], &[0.0]]);
            pt.k_est = Mat::from_rows(&[&[le]]);
            pt.k_c = Mat::from_rows(&[&[kc]]);
            pt.k_z = Mat::from_rows(&[&[kz]]);
            pt.n_x = Mat::from_rows(&[&[1.0]]);
            pt.n_u = Mat::from_rows(&[&[1.0]]);
        })
        .build();
    a.limits.u_min = vec![-1.0];
    a.limits.u_max = vec![1.0];
    let mut ctl = Controller::new(&a).unwrap();
    ctl.set_anti_windup(anti_windup);
    let r = 0.5;
    let (mut x, mut u) = (0.0, [0.0]);
    let (mut peak, mut saturated) = (f64::NEG_INFINITY, 0);
    for k in 0..1500 {
        ctl.step(&[x], &[r], &mut u).unwrap();
        assert!(u[0].abs() <= 1.0);
        saturated += i32::from(ctl.saturation()[0] != 0);
        let d = if k < 300 { -0.9 } else { 0.0 };
        x = ad * x + bd * (u[0] + d);
        if k >= 300 {
            peak = peak.max(x);
        }
    }
    assert!((x - r).abs() < 1e-3, "settles: {x}");
    (peak - r, saturated as f64 * ts)
}

/// (e) After a long saturation, conditional integration bounds the overshoot; without it the
/// wound-up integrator overshoots far more.
#[test]
fn anti_windup_bounds_overshoot_after_long_saturation() {
    let (with, sat_with) = overshoot(true);
    let (without, sat_without) = overshoot(false);
    eprintln!("overshoot: {with} with anti-windup, {without} without");
    assert!(
        sat_with >= 2.9 && sat_without >= 2.9,
        "saturated {sat_with} s / {sat_without} s"
    );
    assert!(
        with < 0.25 * without,
        "overshoot with {with}, without {without}"
    );
    assert!(
        with < 0.05 * 0.5,
        "overshoot with anti-windup {with} on a 0.5 step"
    );
}
