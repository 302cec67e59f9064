//! The Riccati solver: closed forms, residuals on many seeded random systems, hard cases and
//! errors.

use design::lti::{LtiError, c2d, dare, dare_residual, dlqr};
use nalgebra::DMatrix;

/// Row-major matrix literal: `dmatrix![1.0, 2.0; 3.0, 4.0]` (nalgebra's macro needs a feature).
macro_rules! dmatrix {
    ($($($x:expr),+);+ $(;)?) => {{
        let rows: Vec<Vec<f64>> = vec![$(vec![$(($x)),+]),+];
        let (r, c) = (rows.len(), rows[0].len());
        nalgebra::DMatrix::from_row_iterator(r, c, rows.into_iter().flatten())
    }};
}

/// SplitMix64 with a Box–Muller normal: enough randomness for test matrices, no crate needed.
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
    fn matrix(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.normal())
    }
}

#[test]
fn scalar_dare_matches_closed_form() {
    // b²x² + (r(1 − a²) − q b²) x − q r = 0, positive root.
    for &(a, b, q, r) in &[
        (0.9f64, 1.0f64, 1.0f64, 1.0f64),
        (1.0, 0.1, 2.0, 1e-3),
        (2.5, 0.3, 1e-4, 10.0),
        (-1.7, 2.0, 5.0, 0.2),
    ] {
        let p = r * (1.0 - a * a) - q * b * b;
        let x_ref = (-p + (p * p + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
        let d = dare(&dmatrix![a], &dmatrix![b], &dmatrix![q], &dmatrix![r]).unwrap();
        assert!(
            (d.x[(0, 0)] - x_ref).abs() <= 1e-12 * x_ref,
            "{a} {b} {q} {r}: {} vs {x_ref}",
            d.x[(0, 0)]
        );
        let k_ref = a * b * x_ref / (r + b * b * x_ref);
        assert!((d.k[(0, 0)] - k_ref).abs() <= 1e-12 * k_ref.abs());
        assert!(((a - b * k_ref) - d.poles[0].re).abs() <= 1e-12);
    }
}

/// A random system of size n with some unstable and some marginal modes, m inputs, p outputs in Q.
fn random_system(
    rng: &mut Rng,
    n: usize,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let m = 1 + (rng.next_u64() % (n.min(4) as u64)) as usize;
    let p = 1 + (rng.next_u64() % (n as u64)) as usize;
    // Spectral radius around 1: a mix of stable, marginal and unstable modes.
    let a = rng.matrix(n, n) * ((0.6 + 0.8 * rng.uniform()) / (n as f64).sqrt());
    let b = rng.matrix(n, m);
    let c = rng.matrix(p, n);
    let q = c.transpose() * c;
    let rr = rng.matrix(m, m);
    let r = &rr * rr.transpose() + DMatrix::identity(m, m) * 0.1;
    (a, b, q, r)
}

#[test]
fn residual_on_two_hundred_random_systems() {
    let mut rng = Rng(0x5EED_0001);
    let mut worst = 0.0f64;
    for case in 0..220 {
        let n = 2 + case % 39;
        let (a, b, q, r) = random_system(&mut rng, n);
        let d = dare(&a, &b, &q, &r).unwrap_or_else(|e| panic!("case {case} (n={n}): {e}"));
        // Recompute the residual independently of the solver's own report.
        let res = dare_residual(&a, &b, &q, &r, &d.x);
        assert!(res <= 1e-10, "case {case} (n={n}): residual {res:e}");
        assert!(
            d.poles.iter().all(|z| z.norm() < 1.0),
            "case {case}: unstable closed loop"
        );
        // X is symmetric positive semidefinite.
        assert!((&d.x - d.x.transpose()).amax() <= 1e-12 * d.x.amax());
        assert!(d.x.clone().symmetric_eigenvalues().min() >= -1e-9 * d.x.amax());
        worst = worst.max(res);
    }
    eprintln!("worst residual over 220 random systems: {worst:e}");
}

/// Hub integrator plus `modes` lightly damped bending modes, sampled at 1 ms (a rig-like plant).
fn flexible_arm(modes: usize, zeta: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = 2 + 2 * modes;
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 1);
    a[(0, 1)] = 1.0;
    b[(1, 0)] = 30.0;
    for k in 0..modes {
        let w = 2.0 * std::f64::consts::PI * 3.5 * (1.0 + 6.0 * k as f64);
        let i = 2 + 2 * k;
        a[(i, i + 1)] = 1.0;
        a[(i + 1, i)] = -w * w;
        a[(i + 1, i + 1)] = -2.0 * zeta * w;
        b[(i + 1, 0)] = -30.0 * (1.0 + k as f64);
    }
    c2d(&a, &b, 1e-3).unwrap()
}

#[test]
fn marginal_and_lightly_damped_rig_like_plants() {
    for &(modes, zeta) in &[(1, 0.01), (2, 0.002), (5, 0.001), (12, 0.005), (29, 0.0005)] {
        let (a, b) = flexible_arm(modes, zeta);
        let n = a.nrows();
        // Tip position and velocity weighted, as the design does; r small (cheap control).
        let mut cp = DMatrix::zeros(1, n);
        let mut cv = DMatrix::zeros(1, n);
        cp[(0, 0)] = 1.0;
        cv[(0, 1)] = 1.0;
        for k in 0..modes {
            cp[(0, 2 + 2 * k)] = 0.3;
            cv[(0, 3 + 2 * k)] = 0.3;
        }
        let q = cp.transpose() * &cp * 1e4
            + cv.transpose() * &cv * 1.0
            + DMatrix::identity(n, n) * 1e-6;
        let lqr =
            dlqr(&a, &b, &q, &dmatrix![1e-2]).unwrap_or_else(|e| panic!("{modes} modes: {e}"));
        assert!(
            lqr.residual <= 1e-10,
            "{modes} modes: residual {:e}",
            lqr.residual
        );
        assert!(dare_residual(&a, &b, &q, &dmatrix![1e-2], &lqr.x) <= 1e-10);
        assert!(lqr.poles.iter().all(|z| z.norm() < 1.0));
    }
}

#[test]
fn weights_over_many_decades() {
    let mut rng = Rng(42);
    for case in 0..30 {
        let n = 3 + case % 10;
        let a = rng.matrix(n, n) * (1.1 / (n as f64).sqrt());
        let b = rng.matrix(n, 2);
        // Q diagonal from 1e-8 to 1e8, R from 1e-6 to 1e6.
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |i, _| {
            10f64.powf(-8.0 + 16.0 * i as f64 / (n - 1) as f64)
        }));
        let r = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
            10f64.powi(-6 + (case % 13) as i32),
            1.0,
        ]));
        let d = dare(&a, &b, &q, &r).unwrap_or_else(|e| panic!("case {case}: {e}"));
        let res = dare_residual(&a, &b, &q, &r, &d.x);
        assert!(res <= 1e-10, "case {case}: residual {res:e}");
    }
}

#[test]
fn rotation_on_the_unit_circle() {
    // Undamped oscillator sampled: eigenvalues exactly on |z| = 1.
    let (a, b) = c2d(&dmatrix![0.0, 1.0; -100.0, 0.0], &dmatrix![0.0; 1.0], 1e-3).unwrap();
    let d = dare(&a, &b, &DMatrix::identity(2, 2), &dmatrix![1.0]).unwrap();
    assert!(d.residual <= 1e-10);
    assert!(d.poles.iter().all(|z| z.norm() < 1.0));
}

#[test]
fn uncontrollable_unstable_mode_is_named() {
    let a = dmatrix![1.2, 0.0; 0.0, 0.5];
    let b = dmatrix![0.0; 1.0];
    match dare(&a, &b, &DMatrix::identity(2, 2), &dmatrix![1.0]) {
        Err(LtiError::NotStabilisable { re, abs, .. }) => {
            assert!((re - 1.2).abs() < 1e-9 && (abs - 1.2).abs() < 1e-9);
        }
        other => panic!("expected NotStabilisable, got {other:?}"),
    }
}

#[test]
fn uncontrollable_integrator_is_named() {
    // Marginal mode (z = 1) that B does not reach: no stabilising solution exists.
    let a = dmatrix![1.0, 0.0; 0.0, 0.5];
    let b = dmatrix![0.0; 1.0];
    let err = dare(&a, &b, &DMatrix::identity(2, 2), &dmatrix![1.0]).unwrap_err();
    assert!(matches!(err, LtiError::NotStabilisable { .. }), "{err:?}");
    assert!(err.to_string().contains("uncontrollable"));
}

#[test]
fn unobservable_unstable_mode_is_named() {
    let a = dmatrix![1.2, 0.0; 0.0, 0.5];
    let b = dmatrix![1.0; 1.0];
    let q = dmatrix![0.0, 0.0; 0.0, 1.0];
    match dare(&a, &b, &q, &dmatrix![1.0]) {
        Err(LtiError::NotDetectable { re, .. }) => assert!((re - 1.2).abs() < 1e-9),
        other => panic!("expected NotDetectable, got {other:?}"),
    }
}

#[test]
fn bad_weights_and_shapes_are_errors() {
    let a = dmatrix![1.0, 0.1; 0.0, 1.0];
    let b = dmatrix![0.0; 0.1];
    let q = DMatrix::identity(2, 2);
    assert!(matches!(
        dare(&a, &b, &q, &dmatrix![0.0]),
        Err(LtiError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        dare(&a, &b, &q, &dmatrix![-1.0]),
        Err(LtiError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        dare(&a, &b, &(-&q), &dmatrix![1.0]),
        Err(LtiError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        dare(&a, &b, &DMatrix::identity(3, 3), &dmatrix![1.0]),
        Err(LtiError::Dimension { .. })
    ));
    assert!(matches!(
        dare(&a, &dmatrix![0.0; f64::NAN], &q, &dmatrix![1.0]),
        Err(LtiError::NonFinite { .. })
    ));
}
