//! The linearisation against finite differences of the nonlinear f, and the rigid limit.
#![allow(clippy::needless_range_loop)]

mod common;
use model::arm::{ArmModel, Workspace};
use model::config::{ActuatorOrder, GRAVITY};
use model::{OperatingPoint, linearize};

/// Central-difference Jacobians of f at (x0, u0).
fn fd_jacobian(arm: &ArmModel, x0: &[f64], u0: &[f64]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let ns = x0.len();
    let nd = arm.ndof;
    let mut ws = Workspace::new(arm);
    let mut fp = vec![0.0; ns];
    let mut fm = vec![0.0; ns];
    let mut cols_a = Vec::new();
    for i in 0..ns {
        // steps scaled to the coordinate: rad for joints, ~cm for deflections; f is quadratic in ż
        // (central differences exact), so velocity steps can be large and round-off small
        let h = if i >= nd {
            1e-3
        } else if i < arm.n_joints() {
            1e-5
        } else {
            1e-7
        };
        let mut x = x0.to_vec();
        x[i] += h;
        arm.deriv(&mut ws, &x, u0, &[], &mut fp);
        x[i] -= 2.0 * h;
        arm.deriv(&mut ws, &x, u0, &[], &mut fm);
        cols_a.push((0..ns).map(|r| (fp[r] - fm[r]) / (2.0 * h)).collect());
    }
    let mut cols_b = Vec::new();
    for j in 0..u0.len() {
        let h = 1e-4;
        let mut u = u0.to_vec();
        u[j] += h;
        arm.deriv(&mut ws, x0, &u, &[], &mut fp);
        u[j] -= 2.0 * h;
        arm.deriv(&mut ws, x0, &u, &[], &mut fm);
        cols_b.push((0..ns).map(|r| (fp[r] - fm[r]) / (2.0 * h)).collect());
    }
    (cols_a, cols_b)
}

fn check_column(what: &str, fd: &[f64], an: impl Fn(usize) -> f64) {
    let norm = fd
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
        .max((0..fd.len()).map(&an).fold(0.0_f64, |m, v| m.max(v.abs())));
    for (r, v) in fd.iter().enumerate() {
        let err = (v - an(r)).abs();
        assert!(
            err <= 1e-6 * norm + 1e-9,
            "{what}, row {r}: FD {v} vs analytic {} (column norm {norm})",
            an(r)
        );
    }
}

#[test]
fn linearisation_equals_the_finite_difference_jacobian_at_the_equilibrium() {
    let cases: Vec<(&str, Vec<f64>, Vec<f64>)> = vec![
        ("rig2dof-vertical", vec![0.3], vec![-1.2, 0.0, 0.8, 1.5]),
        ("rig2dof-horizontal", vec![0.0], vec![0.0, 1.0]),
        ("rig1dof-vertical", vec![0.0], vec![]),
        ("rig1dof-horizontal", vec![0.5], vec![]),
    ];
    for (name, theta1, theta2s) in cases {
        let base = common::rig(name).with_friction(false);
        let payloads = [0.0, 0.1, base.payload_max];
        let t2s: Vec<Option<f64>> = if theta2s.is_empty() {
            vec![None]
        } else {
            theta2s.iter().map(|t| Some(*t)).collect()
        };
        for t2 in &t2s {
            for &payload in &payloads {
                for (order, modes) in [(ActuatorOrder::Second, 2), (ActuatorOrder::First, 3)] {
                    let mut rig = base.with_modes(modes);
                    rig.fidelity.actuator = order;
                    let mut theta = theta1.clone();
                    theta.extend(t2);
                    let op = OperatingPoint {
                        theta: theta.clone(),
                        payload,
                    };
                    let lin = linearize(&rig, &op).unwrap();
                    let mut arm = ArmModel::new(&rig).unwrap();
                    arm.payload = payload;
                    // x0 is an equilibrium: f(x0, u0) = 0
                    let mut ws = Workspace::new(&arm);
                    let mut f0 = vec![0.0; lin.x0.len()];
                    arm.deriv(&mut ws, lin.x0.as_slice(), lin.u0.as_slice(), &[], &mut f0);
                    let fmax = f0.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                    assert!(
                        fmax < 1e-9,
                        "{name} {theta:?} m_p {payload}: |f(x0,u0)| = {fmax}"
                    );
                    let (fa, fb) = fd_jacobian(&arm, lin.x0.as_slice(), lin.u0.as_slice());
                    let tag = format!("{name} θ={theta:?} m_p={payload} {order:?}");
                    for (c, col) in fa.iter().enumerate() {
                        check_column(&format!("{tag}: A column {c}"), col, |r| lin.a[(r, c)]);
                    }
                    for (c, col) in fb.iter().enumerate() {
                        check_column(&format!("{tag}: B column {c}"), col, |r| lin.b[(r, c)]);
                    }
                }
            }
        }
    }
}

#[test]
fn fem_linearisation_equals_the_finite_difference_jacobian() {
    for (name, theta) in [
        ("rig1dof-vertical", vec![0.4]),
        ("rig2dof-vertical", vec![-0.2, 0.9]),
    ] {
        let rig = common::rig(name)
            .with_friction(false)
            .with_beam(model::config::BeamModel::Fem { elements: 3 });
        let lin = linearize(
            &rig,
            &OperatingPoint {
                theta: theta.clone(),
                payload: 0.15,
            },
        )
        .unwrap();
        let mut arm = ArmModel::new(&rig).unwrap();
        arm.payload = 0.15;
        let (fa, fb) = fd_jacobian(&arm, lin.x0.as_slice(), lin.u0.as_slice());
        for (c, col) in fa.iter().enumerate() {
            check_column(&format!("{name} FEM: A column {c}"), col, |r| lin.a[(r, c)]);
        }
        for (c, col) in fb.iter().enumerate() {
            check_column(&format!("{name} FEM: B column {c}"), col, |r| lin.b[(r, c)]);
        }
    }
}

#[test]
fn linearisation_depends_on_theta_b2_only_through_the_arm_shape() {
    // Vertical 2DOF: A changes with θ_b2; horizontal: A is independent of θ_b1.
    let h = common::rig("rig2dof-horizontal");
    let a0 = linearize(
        &h,
        &OperatingPoint {
            theta: vec![0.0, 0.5],
            payload: 0.1,
        },
    )
    .unwrap()
    .a;
    let a1 = linearize(
        &h,
        &OperatingPoint {
            theta: vec![1.0, 0.5],
            payload: 0.1,
        },
    )
    .unwrap()
    .a;
    assert!((&a0 - &a1).amax() < 1e-9 * a0.amax());
    let a2 = linearize(
        &h,
        &OperatingPoint {
            theta: vec![0.0, 1.2],
            payload: 0.1,
        },
    )
    .unwrap()
    .a;
    assert!((&a0 - &a2).amax() > 1e-3 * a0.amax());
}

/// The textbook rigid two-link arm (uniform rods, point masses, hub and rotor inertias). Rotor 2 turns
/// at θ̇_1 + N_2θ̇_2 (it rides on link 1): T = ½J_m2(θ̇_1 + N_2θ̇_2)², the seed's J₂N₂ coupling.
fn rigid_mass_matrix(rig: &model::Rig, theta2: f64, payload: f64) -> [[f64; 3]; 3] {
    let (b1, b2) = (&rig.links[0].beam, &rig.links[1].beam);
    let (m1, l1, m2, l2) = (b1.mass(), b1.length, b2.mass(), b2.length);
    let (j1, j2) = (&rig.joints[0], &rig.joints[1]);
    let me = j2.motor.mass;
    let js = j2.motor.housing_inertia;
    let jh1 = j1.hub.inertia;
    let jh2 = j2.hub.inertia;
    let jr1 = j1.motor.gear_ratio.powi(2) * j1.motor.inertia;
    let jr2 = j2.motor.gear_ratio.powi(2) * j2.motor.inertia;
    let (jm2, n2) = (j2.motor.inertia, j2.motor.gear_ratio);
    let c2 = theta2.cos();
    let m11 = jm2
        + jh1
        + jr1
        + m1 * l1 * l1 / 3.0
        + me * l1 * l1
        + js
        + jh2
        + m2 * (l1 * l1 + l2 * l2 / 3.0 + l1 * l2 * c2)
        + payload * (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * c2);
    let m12 = n2 * jm2
        + jh2
        + m2 * (l2 * l2 / 3.0 + l1 * l2 * c2 / 2.0)
        + payload * (l2 * l2 + l1 * l2 * c2);
    let m22 = jh2 + jr2 + m2 * l2 * l2 / 3.0 + payload * l2 * l2;
    let _ = GRAVITY;
    [[m11, m12, 0.0], [m12, m22, 0.0], [0.0; 3]]
}

#[test]
fn rigid_limit_gives_the_textbook_two_link_mass_matrix_and_gravity_torques() {
    let mut rig = common::rig("rig2dof-vertical").with_modes(3);
    for l in &mut rig.links {
        l.beam.youngs_modulus *= 1e6;
    }
    for theta2 in [-1.5, -0.4, 0.0, 0.9, 1.8] {
        for payload in [0.0, 0.1, 0.25] {
            let theta1 = 0.35;
            let lin = linearize(
                &rig,
                &OperatingPoint {
                    theta: vec![theta1, theta2],
                    payload,
                },
            )
            .unwrap();
            let want = rigid_mass_matrix(&rig, theta2, payload);
            let norm = want[0][0];
            for r in 0..2 {
                for c in 0..2 {
                    let got = lin.mass[(r, c)];
                    assert!(
                        (got - want[r][c]).abs() < 1e-6 * norm,
                        "θ2 {theta2} m_p {payload}: M[{r}{c}] = {got}, rigid {}",
                        want[r][c]
                    );
                }
            }
            // Gravity torques of the rigid arm balance b_u·u0.
            let (b1, b2) = (&rig.links[0].beam, &rig.links[1].beam);
            let (m1, l1, m2, l2) = (b1.mass(), b1.length, b2.mass(), b2.length);
            let me = rig.joints[1].motor.mass;
            let c1 = theta1.cos();
            let c12 = (theta1 + theta2).cos();
            let t2 = GRAVITY * (m2 * l2 / 2.0 + payload * l2) * c12;
            let t1 = GRAVITY * (m1 * l1 / 2.0 + (me + m2 + payload) * l1) * c1 + t2;
            let arm = ArmModel::new(&rig).unwrap();
            for (j, t) in [t1, t2].iter().enumerate() {
                let got = lin.u0[j] * arm.joints[j].actuator.torque_gain;
                assert!(
                    (got - t).abs() < 1e-6 * t1.abs(),
                    "θ2 {theta2} m_p {payload}: joint {j} torque {got} vs {t}"
                );
            }
        }
    }
}

#[test]
fn mass_matrix_is_affine_in_the_payload() {
    let rig = common::rig("rig2dof-vertical");
    let mut arm = ArmModel::new(&rig).unwrap();
    let z = vec![0.2, -0.6, 0.01, -0.002, 0.004, 0.001];
    let m_at = |arm: &mut ArmModel, p: f64| {
        arm.payload = p;
        arm.mass_matrix(&z)
    };
    let (m0, m1, m2) = (
        m_at(&mut arm, 0.0),
        m_at(&mut arm, 0.1),
        m_at(&mut arm, 0.2),
    );
    for i in 0..m0.len() {
        assert!((m1[i] - 0.5 * (m0[i] + m2[i])).abs() < 1e-12 * m0[0]);
    }
}
