//! Kalman filter, integral action and the closed-loop matrix against what they stand for.

use design::lti::{
    ControllerMatrices, IntegralWeights, c2d, closed_loop_matrix, dlqe, dlqr_integral, poles,
};
use nalgebra::{DMatrix, DVector};

/// (A_d, B_d, C_p, C_v, C_m).
type Arm = (
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
);

/// Hub integrator plus one bending mode (4 states), tip = θ + 0.4 q; pot, tacho and strain.
fn arm() -> Arm {
    let w = 2.0 * std::f64::consts::PI * 3.0;
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[
            0.0,
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
            0.0,
            2.0,
            -3.0,
            0.0,
            0.0,
            -w * w,
            0.0,
            -2.0 * 0.01 * w,
        ],
    );
    let b = DMatrix::from_row_slice(4, 1, &[0.0, 0.0, 40.0, -60.0]);
    let (a_d, b_d) = c2d(&a, &b, 1e-3).unwrap();
    let c_p = DMatrix::from_row_slice(1, 4, &[1.0, 0.4, 0.0, 0.0]);
    let c_v = DMatrix::from_row_slice(1, 4, &[0.0, 0.0, 1.0, 0.4]);
    let c_m = DMatrix::from_row_slice(
        3,
        4,
        &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 50.0, 0.0, 0.0],
    );
    (a_d, b_d, c_p, c_v, c_m)
}

fn weights() -> IntegralWeights {
    IntegralWeights {
        q_p: vec![1e4],
        q_v: vec![10.0],
        q_i: vec![1e3],
        r: vec![1e-2],
    }
}

fn controller(integral: bool) -> ControllerMatrices {
    let (a_d, b_d, c_p, c_v, c_m) = arm();
    let lqr = dlqr_integral(&a_d, &b_d, &c_p, &c_v, &weights(), integral).unwrap();
    let mut g = DMatrix::zeros(4, 2);
    g.view_mut((2, 0), (2, 2)).fill_with_identity();
    let r_v = DMatrix::from_diagonal(&DVector::from_vec(vec![1e-6, 1e-4, 0.25]));
    let kf = dlqe(&a_d, &g, &c_m, &DMatrix::identity(2, 2), &r_v).unwrap();
    ControllerMatrices {
        a_d,
        b_d,
        c_m,
        c_p,
        k_est: kf.k_est,
        k_c: lqr.k_c,
        k_z: lqr.k_z,
    }
}

#[test]
fn scalar_kalman_matches_closed_form() {
    // x⁺ = a x + w, y = x + v: P solves P = a²P − a²P²/(P + r) + q, M = P/(P + r).
    let (a, q, r) = (0.95, 0.2, 0.5);
    let one = |v: f64| DMatrix::from_element(1, 1, v);
    let kf = dlqe(&one(a), &one(1.0), &one(1.0), &one(q), &one(r)).unwrap();
    // P² + (r(1 − a²) − q)P − q r = 0.
    let p = r * (1.0 - a * a) - q;
    let p_ref = (-p + (p * p + 4.0 * q * r).sqrt()) / 2.0;
    assert!((kf.p[(0, 0)] - p_ref).abs() <= 1e-13);
    assert!((kf.k_est[(0, 0)] - p_ref / (p_ref + r)).abs() <= 1e-13);
    assert!((kf.z[(0, 0)] - p_ref * r / (p_ref + r)).abs() <= 1e-13);
    assert!((kf.poles[0].re - a * (1.0 - p_ref / (p_ref + r))).abs() <= 1e-13);
}

#[test]
fn kalman_is_the_limit_of_the_covariance_recursion() {
    let (a_d, _, _, _, c_m) = arm();
    let mut g = DMatrix::zeros(4, 2);
    g.view_mut((2, 0), (2, 2)).fill_with_identity();
    let q_w = DMatrix::identity(2, 2) * 100.0;
    let r_v = DMatrix::from_diagonal(&DVector::from_vec(vec![1e-4, 1e-2, 1.0]));
    let kf = dlqe(&a_d, &g, &c_m, &q_w, &r_v).unwrap();
    // Time-varying filter from P = I, run until it is stationary.
    let mut p = DMatrix::<f64>::identity(4, 4);
    for _ in 0..20_000 {
        let s = &c_m * &p * c_m.transpose() + &r_v;
        let m = &p * c_m.transpose() * s.try_inverse().unwrap();
        let z = &p - &m * &c_m * &p;
        p = &a_d * z * a_d.transpose() + &g * &q_w * g.transpose();
    }
    assert!(
        (&p - &kf.p).norm() <= 1e-9 * kf.p.norm(),
        "{}",
        (&p - &kf.p).norm() / kf.p.norm()
    );
}

/// Simulates the runtime equations step by step (deviation coordinates, r = 0).
fn simulate(
    k: &ControllerMatrices,
    x: &mut DVector<f64>,
    xh: &mut DVector<f64>,
    z: &mut DVector<f64>,
    d: f64,
) {
    let (a, b, _, _, c_m) = arm();
    let y = &c_m * &*x;
    let xf = &*xh + &k.k_est * (y - &k.c_m * &*xh);
    let u = -(&k.k_c * &xf) - &k.k_z * &*z;
    if k.k_z.ncols() > 0 {
        *z = &*z - &k.c_p * &xf;
    }
    *xh = &k.a_d * &xf + &k.b_d * &u;
    *x = &a * &*x + &b * (u.add_scalar(d));
}

#[test]
fn closed_loop_matrix_is_the_runtime_recursion() {
    for integral in [true, false] {
        let k = controller(integral);
        let cl = closed_loop_matrix(&k.a_d, &k.b_d, &k.c_m, &k).unwrap();
        let cz = k.k_z.ncols();
        let mut x = DVector::from_vec(vec![0.1, -0.02, 0.3, 1.0]);
        let mut xh = DVector::from_vec(vec![0.0, 0.01, -0.2, 0.0]);
        let mut z = DVector::from_element(cz, 0.05);
        let mut s = DVector::zeros(8 + cz);
        s.rows_mut(0, 4).copy_from(&x);
        s.rows_mut(4, 4).copy_from(&xh);
        s.rows_mut(8, cz).copy_from(&z);
        for _ in 0..200 {
            simulate(&k, &mut x, &mut xh, &mut z, 0.0);
            s = &cl * s;
        }
        assert!((s.rows(0, 4) - &x).amax() <= 1e-12 && (s.rows(4, 4) - &xh).amax() <= 1e-12);
        assert!((s.rows(8, cz) - &z).amax() <= 1e-12);
    }
}

#[test]
fn separation_principle_at_a_grid_point() {
    // At the design point the loop's poles are the LQR poles and the estimator poles.
    let (a_d, b_d, c_p, c_v, _) = arm();
    let lqr = dlqr_integral(&a_d, &b_d, &c_p, &c_v, &weights(), true).unwrap();
    let k = controller(true);
    let kf_poles = {
        let f = &k.a_d - &k.a_d * &k.k_est * &k.c_m;
        poles(&f).unwrap()
    };
    let cl = poles(&closed_loop_matrix(&k.a_d, &k.b_d, &k.c_m, &k).unwrap()).unwrap();
    assert_eq!(cl.len(), lqr.poles.len() + kf_poles.len());
    for p in lqr.poles.iter().chain(&kf_poles) {
        let nearest = cl
            .iter()
            .map(|c| (c - p).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= 1e-6,
            "pole {p} missing from the closed loop (nearest {nearest:e})"
        );
    }
}

/// Steady state of the loop under a constant input disturbance d: solves s = Φ s + Γ d.
fn steady_tip_error(k: &ControllerMatrices, estimator: bool) -> f64 {
    let (a, b, c_p, _, c_m) = arm();
    let n = 4;
    let cz = k.k_z.ncols();
    let mut gamma = DVector::zeros(2 * n + cz);
    gamma.rows_mut(0, n).copy_from(&b.column(0));
    let phi = if estimator {
        closed_loop_matrix(&a, &b, &c_m, k).unwrap()
    } else {
        // Full state feedback: u = −K_c x − K_z z, z⁺ = z − C_p x.
        let mut m = DMatrix::zeros(n + cz, n + cz);
        m.view_mut((0, 0), (n, n)).copy_from(&(&a - &b * &k.k_c));
        if cz > 0 {
            m.view_mut((0, n), (n, cz)).copy_from(&(-(&b * &k.k_z)));
            m.view_mut((n, 0), (cz, n)).copy_from(&(-&c_p));
            m.view_mut((n, n), (cz, cz)).fill_with_identity();
        }
        gamma = gamma.rows(0, n + cz).into_owned();
        m
    };
    let dim = phi.nrows();
    let s = (DMatrix::identity(dim, dim) - phi)
        .lu()
        .solve(&(gamma * 0.5))
        .unwrap();
    (&c_p * s.rows(0, n))[0].abs()
}

#[test]
fn integral_action_removes_steady_state_error_of_input_disturbance() {
    let with = steady_tip_error(&controller(true), false);
    let without = steady_tip_error(&controller(false), false);
    assert!(with <= 1e-12, "tip error with integral action {with:e}");
    assert!(
        without >= 1e-4,
        "tip error without integral action {without:e}"
    );
}

/// With the estimate in the loop the integrator nulls the *estimated* tip error c_p·x̂(t|t) − r;
/// the true tip keeps the filter's bias under the unmodelled input (the plant model has no
/// disturbance state). Found while writing these tests: see the synth report to the lead.
#[test]
fn integral_action_through_the_estimator_nulls_the_estimated_tip_error() {
    let k = controller(true);
    let (a, b, _, _, c_m) = arm();
    let n = 4;
    let phi = closed_loop_matrix(&a, &b, &c_m, &k).unwrap();
    let mut gamma = DVector::zeros(2 * n + 1);
    gamma.rows_mut(0, n).copy_from(&b.column(0));
    let s = (DMatrix::identity(2 * n + 1, 2 * n + 1) - phi)
        .lu()
        .solve(&(gamma * 0.5))
        .unwrap();
    let (x, xh) = (s.rows(0, n).into_owned(), s.rows(n, n).into_owned());
    let xf = &xh + &k.k_est * (&c_m * &x - &k.c_m * &xh);
    let estimated = (&k.c_p * xf)[0].abs();
    assert!(estimated <= 1e-12, "estimated tip error {estimated:e}");
    let true_error = steady_tip_error(&k, true);
    eprintln!("true steady tip error through the estimator: {true_error:e}");
    assert!(
        true_error > 1e-6,
        "bias expected without a disturbance model"
    );
}
