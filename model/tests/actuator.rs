//! The actuator of eq. 19.1 and its first-order form.

mod common;
use model::actuator::Actuator;
use model::config::ActuatorOrder;
use model::{OperatingPoint, linearize};

#[test]
fn eq_19_1_constants_follow_from_the_motor_parameters() {
    let rig = common::rig("rig1dof-horizontal");
    let m = &rig.joints[0].motor;
    let a = Actuator::new(m, ActuatorOrder::Second);
    // Simulate the motor ODE directly: J θ̈_m = T_m − f θ̇_m + η k_t/R_a (k_p(u − k_tg θ̇_m) − k_e θ̇_m)
    // (the gear passes η of the electromagnetic torque) at θ̇_b = 0.7, u = 2, T_b = 0.3 and compare
    // θ̈_b = θ̈_m / N with k1 u + k2 T_b + k3 θ̇_b.
    assert!(m.gear_efficiency < 1.0, "the shipped gear has losses");
    let (wb, u, tb) = (0.7, 2.0, 0.3);
    let wm = m.gear_ratio * wb;
    let va = m.amplifier_gain * (u - m.tacho_gain * wm);
    let acc_m = (tb / m.gear_ratio - m.viscous * wm
        + m.gear_efficiency * m.torque_constant / m.resistance * (va - m.back_emf * wm))
        / m.inertia;
    let want = acc_m / m.gear_ratio;
    let got = a.k1 * u + a.k2 * tb + a.k3 * wb;
    assert!((got - want).abs() < 1e-12 * want.abs(), "{got} vs {want}");
    // joint form: N²J_m θ̈ = b_u u − c θ̇ + T_b
    let jr = a.rotor_inertia;
    assert!(((a.torque_gain * u - a.damping * wb + tb) / jr - want).abs() < 1e-12 * want.abs());
    assert_eq!(Actuator::new(m, ActuatorOrder::First).rotor_inertia, 0.0);
}

#[test]
fn bare_motor_linearisation_reduces_to_eq_19_1() {
    // Hub and link inertia made negligible, link rigid: the joint rows of A, B are k3 and k1.
    let mut rig = common::rig("rig1dof-horizontal")
        .with_modes(1)
        .with_payload(0.0);
    rig.joints[0].hub.inertia = 0.0;
    rig.links[0].beam.density *= 1e-9;
    rig.links[0].beam.youngs_modulus *= 1e3;
    let lin = linearize(
        &rig,
        &OperatingPoint {
            theta: vec![0.0],
            payload: 0.0,
        },
    )
    .unwrap();
    let a = Actuator::new(&rig.joints[0].motor, ActuatorOrder::Second);
    let n = lin.states.len() / 2;
    assert!(
        (lin.a[(n, n)] - a.k3).abs() < 1e-6 * a.k3.abs(),
        "{} vs k3 = {}",
        lin.a[(n, n)],
        a.k3
    );
    assert!(
        (lin.b[(n, 0)] - a.k1).abs() < 1e-6 * a.k1,
        "{} vs k1 = {}",
        lin.b[(n, 0)],
        a.k1
    );
}

#[test]
fn first_order_actuator_drops_the_rotor_inertia_only() {
    let rig = common::rig("rig1dof-horizontal");
    let mut first = rig.clone();
    first.fidelity.actuator = ActuatorOrder::First;
    let op = OperatingPoint {
        theta: vec![0.0],
        payload: 0.1,
    };
    let l2 = linearize(&rig, &op).unwrap();
    let l1 = linearize(&first, &op).unwrap();
    let jr = Actuator::new(&rig.joints[0].motor, ActuatorOrder::Second).rotor_inertia;
    assert!((l2.mass[(0, 0)] - l1.mass[(0, 0)] - jr).abs() < 1e-12);
    assert_eq!(l2.mass.view((1, 1), (2, 2)), l1.mass.view((1, 1), (2, 2)));
    // with less inertia the same input accelerates the joint more
    assert!(l1.b[(3, 0)] > l2.b[(3, 0)]);
}

#[test]
fn friction_opposes_motion_and_is_smooth_through_zero() {
    let rig = common::rig("rig1dof-horizontal");
    let a = Actuator::new(&rig.joints[0].motor, ActuatorOrder::Second);
    let vs = 0.02;
    assert_eq!(a.friction(0.0, vs), 0.0);
    for v in [-1.0, -0.05, -1e-3, 1e-3, 0.05, 1.0] {
        assert!(a.friction(v, vs) * v > 0.0);
        assert!((a.friction(v, vs) + a.friction(-v, vs)).abs() < 1e-15);
    }
    // Coulomb level far from zero, breakaway peak near v_s
    assert!((a.friction(10.0, vs) - a.coulomb).abs() < 1e-9);
    let peak = (1..200)
        .map(|k| a.friction(k as f64 * 1e-3, vs))
        .fold(0.0, f64::max);
    assert!(peak > a.coulomb && peak <= a.stiction);
}
