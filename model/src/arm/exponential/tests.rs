use super::*;
use nalgebra::DMatrix;

fn arm(name: &str, modes: usize) -> ArmModel {
    let path = format!("{}/../configs/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let rig = crate::load_rig(std::path::Path::new(&path))
        .unwrap()
        .with_modes(modes);
    ArmModel::new(&rig).unwrap()
}

/// φ_k(z) = Σ_j z^j/(j + k)! summed directly (60 terms: exact to rounding for |z| ≤ 4).
fn phi_series(k: usize, z: f64) -> f64 {
    let mut term = (1..=k).fold(1.0, |f, i| f / i as f64);
    let mut sum = term;
    for j in 1..60 {
        term *= z / (j + k) as f64;
        sum += term;
    }
    sum
}

#[test]
fn phis_match_their_series_and_closed_forms_across_the_switch() {
    for z in [
        -1e-9, -1e-3, -0.3, -1.0, -1.99, -2.0, -2.01, -3.0, -7.5, -40.0,
    ] {
        let p = phis(z);
        let e = z.exp_m1();
        let closed = [
            z.exp(),
            e / z,
            (e - z) / (z * z),
            (e - z - z * z / 2.0) / (z * z * z),
            (e - z - z * z / 2.0 - z * z * z / 6.0) / (z * z * z * z),
        ];
        for (k, got) in p.iter().enumerate() {
            let want = if z.abs() <= 4.0 {
                phi_series(k, z)
            } else {
                closed[k]
            };
            assert!(
                (got - want).abs() <= 1e-13 * want.abs(),
                "φ_{k}({z}) = {got}, want {want}"
            );
        }
    }
}

#[test]
fn sym_eig2_diagonalises() {
    for (a, b, c) in [
        (3.0, 1.0, 2.0),
        (1.0, -2.0, 1.0),
        (5.0, 1e-9, 5.0),
        (2.0, 0.0, 7.0),
    ] {
        let (l, q) = sym_eig2(a, b, c);
        let m = DMatrix::from_row_slice(2, 2, &[a, b, b, c]);
        let q = DMatrix::from_row_slice(2, 2, &[q[0][0], q[0][1], q[1][0], q[1][1]]);
        let d = q.transpose() * &m * &q;
        assert!((d[(0, 0)] - l[0]).abs() < 1e-12 && (d[(1, 1)] - l[1]).abs() < 1e-12);
        assert!((d[(0, 1)]).abs() < 1e-12, "{a} {b} {c}: {}", d[(0, 1)]);
    }
}

/// φ_0..φ_4 of the n × n matrix z from one exponential of the block matrix
/// [[z, I, 0, 0, 0], [0, 0, I, 0, 0], …, [0, 0, 0, 0, 0]], whose first block row is
/// [φ_0(z), φ_1(z), …, φ_4(z)] (Higham, Functions of Matrices, §10.7.4).
fn matrix_phis(z: &DMatrix<f64>) -> Vec<DMatrix<f64>> {
    let n = z.nrows();
    let mut big = DMatrix::zeros(5 * n, 5 * n);
    big.view_mut((0, 0), (n, n)).copy_from(z);
    for k in 0..4 {
        big.view_mut((k * n, (k + 1) * n), (n, n))
            .copy_from(&DMatrix::identity(n, n));
    }
    let e = big.exp();
    (0..5)
        .map(|k| e.view((0, k * n), (n, n)).into_owned())
        .collect()
}

/// Every weight of the step, applied to the unit vectors, equals its φ-function combination of the
/// n × n matrix hA_v = −hM⁻¹PDPᵀ, for one and two joints, at rest and moving.
#[test]
fn the_weights_are_the_phi_functions_of_the_friction_slope() {
    for (name, modes) in [
        ("rig1dof-horizontal", 2),
        ("rig2dof-horizontal", 2),
        ("rig2dof-vertical", 3),
    ] {
        let a = arm(name, modes);
        let (n, nj) = (a.ndof, a.n_joints());
        let mut ws = Workspace::new(&a);
        let mut x = vec![0.0; 2 * n];
        if nj == 2 {
            x[1] = 0.7; // a bent elbow couples the joints through M
        }
        for v0 in [0.0, 0.013, -0.05] {
            x[n] = v0;
            let mut xd = vec![0.0; 2 * n];
            assert!(a.deriv(&mut ws, &x, &vec![0.0; nj], &[], &mut xd));
            let h = 1e-3;
            let mut y = vec![0.0; n * MAX_JOINTS];
            let f = a.weights(&ws.m, &x[n..], &xd[n..], h, &mut y);
            assert!(f.d[0] > 0.0);
            let mut ws2 = Workspace::new(&a);
            a.assemble(&x[..n], &x[n..], &mut ws2);
            let m = DMatrix::from_fn(n, n, |r, c| ws2.m[r.max(c) * n + r.min(c)]);
            let mut pdp = DMatrix::zeros(n, n);
            for j in 0..nj {
                pdp[(j, j)] = f.d[j];
            }
            let z = -(m.try_inverse().unwrap() * pdp) * h;
            let p = matrix_phis(&z);
            let ph = matrix_phis(&(&z * 0.5));
            let cases = [
                ("φ_0,½", &f.e_half, ph[0].clone()),
                ("φ_0", &f.e_full, p[0].clone()),
                ("a21", &f.a21, &ph[1] * 0.5),
                ("a31", &f.a31, &ph[1] * 0.5 - &ph[2]),
                ("a32", &f.a32, ph[2].clone()),
                ("a41", &f.a41, &p[1] - &p[2] * 2.0),
                ("a43", &f.a43, &p[2] * 2.0),
                ("b1", &f.b1, &p[1] - &p[2] * 3.0 + &p[3] * 4.0),
                ("b23", &f.b23, &p[2] * 2.0 - &p[3] * 4.0),
                ("b4", &f.b4, &p[3] * 4.0 - &p[2]),
            ];
            for (what, g, want) in cases {
                for col in 0..n {
                    let mut e = vec![0.0; n];
                    e[col] = 1.0;
                    let mut got = vec![0.0; n];
                    f.combine(&y, (g, &e), &[], &mut got);
                    for r in 0..n {
                        assert!(
                            (got[r] - want[(r, col)]).abs() < 1e-10,
                            "{name} v = {v0}: {what}[{r},{col}] = {} against {}",
                            got[r],
                            want[(r, col)]
                        );
                    }
                }
            }
        }
    }
}

/// max |x_h − x_fine| after `steps` steps of h from a moving, friction-stuck start, against
/// classical RK4 at h/64.
fn error_at(a: &ArmModel, h: f64, steps: usize) -> f64 {
    let n = a.ndof;
    let mut x0 = vec![0.0; 2 * n];
    x0[n] = 0.03; // joint 1 inside the friction knee, decelerating into stiction
    let u = vec![0.02; a.n_joints()];
    let run = |h: f64, steps: usize, exponential: bool| {
        let mut ws = Workspace::new(a);
        let mut x = x0.clone();
        for _ in 0..steps {
            let ok = if exponential {
                a.exponential_step(&mut ws, &mut x, &u, &[], h)
            } else {
                a.rk4_step(&mut ws, &mut x, &u, &[], h)
            };
            assert!(ok);
        }
        x
    };
    let fine = run(h / 64.0, steps * 64, false);
    run(h, steps, true)
        .iter()
        .zip(&fine)
        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
}

/// The step converges to the arm's trajectory at fourth order through the friction knee: a wrong
/// weight or a misplaced stage would leave order ≤ 2 (error ratio ≤ 4 per halving).
#[test]
fn converges_at_fourth_order_through_the_friction_knee() {
    for name in ["rig1dof-horizontal", "rig2dof-horizontal"] {
        let a = arm(name, 2);
        let t = 0.02;
        let h = 2.5e-4;
        let e1 = error_at(&a, h, (t / h) as usize);
        let e2 = error_at(&a, h / 2.0, (2.0 * t / h) as usize);
        let ratio = e1 / e2;
        assert!(
            ratio > 11.0,
            "{name}: error {e1:e} at h, {e2:e} at h/2, ratio {ratio}"
        );
    }
}

#[test]
fn without_friction_the_step_is_classical_rk4() {
    let mut a = arm("rig2dof-horizontal", 2);
    a.friction = false;
    let n = a.ndof;
    let mut x = vec![0.0; 2 * n];
    x[n] = 0.4;
    x[n + 1] = -0.3;
    let (mut xa, mut xb) = (x.clone(), x);
    let (mut wa, mut wb) = (Workspace::new(&a), Workspace::new(&a));
    for _ in 0..50 {
        assert!(a.exponential_step(&mut wa, &mut xa, &[0.5, -0.2], &[], 1e-3));
        assert!(a.rk4_step(&mut wb, &mut xb, &[0.5, -0.2], &[], 1e-3));
    }
    assert_eq!(xa, xb);
}
