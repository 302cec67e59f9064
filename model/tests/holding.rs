//! The static load of the vertical rigs at θ = 0 (`model::holding`): holding currents and the
//! gauges' readings at rest, against hand computations from the database values.

mod common;
use model::config::{GRAVITY, Rig};
use model::holding::static_load;
use model::{OperatingPoint, linearize};

/// Gravity torques about the joints of the rigid arm held horizontal, N·m: each mass times its
/// horizontal distance from the joint (link masses at their midpoints).
fn rigid_torques(rig: &Rig, payload: f64) -> Vec<f64> {
    let g = GRAVITY;
    let b1 = &rig.links[0].beam;
    let (m1, l1) = (b1.density * b1.thickness * b1.height * b1.length, b1.length);
    if rig.n_joints() == 1 {
        return vec![g * (m1 * l1 / 2.0 + payload * l1)];
    }
    let b2 = &rig.links[1].beam;
    let (m2, l2) = (b2.density * b2.thickness * b2.height * b2.length, b2.length);
    let motor2 = rig.joints[1].motor.mass;
    vec![
        g * (m1 * l1 / 2.0 + motor2 * l1 + m2 * (l1 + l2 / 2.0) + payload * (l1 + l2)),
        g * (m2 * l2 / 2.0 + payload * l2),
    ]
}

/// Bending moment of the horizontal cantilever link `j` at `x` from its clamp under its own weight
/// and everything it carries (held straight), N·m (magnitude; it bends the link down).
fn cantilever_moment(rig: &Rig, j: usize, x: f64, payload: f64) -> f64 {
    let g = GRAVITY;
    let b = &rig.links[j].beam;
    let rho_a = b.density * b.thickness * b.height;
    let arm = b.length - x;
    let mut m = rho_a * g * arm * arm / 2.0;
    if j + 1 == rig.n_joints() {
        m += payload * g * arm;
    } else {
        // Link 1 of the 2DOF arm carries the elbow motor at its tip and link 2 with the payload.
        let b2 = &rig.links[1].beam;
        let m2 = b2.density * b2.thickness * b2.height * b2.length;
        m += rig.joints[1].motor.mass * g * arm
            + m2 * g * (arm + b2.length / 2.0)
            + payload * g * (arm + b2.length);
    }
    m
}

fn load(rig: &Rig, payload: f64) -> model::holding::StaticLoad {
    let op = OperatingPoint {
        theta: vec![0.0; rig.n_joints()],
        payload,
    };
    static_load(rig, &linearize(rig, &op).unwrap())
}

#[test]
fn holding_currents_of_the_vertical_rigs_match_the_rigid_arm_by_hand() {
    // The shipped basis has no foreshortening, so link 1's gravity torque at θ = 0 is exactly the
    // rigid one. On the 2DOF arm link 1's sag tilts link 2 by its tip slope w_1'(L_1) and link 2
    // sags: both shorten the horizontal lever arms by second-order terms. The slope is ≈ −0.1 rad
    // at the nominal payload (tip moment ≈ 1.4 N·m and tip force ≈ 4.2 N on EI = 11.2 N·m², by
    // hand; ≈ −0.16 rad at the maximum payload), so cos α ≈ 0.994 (0.987) on link 2's levers:
    // measured 1.1e-3 (3.9e-3) of the shoulder's torque and 0.5 % (1.3 %) of the elbow's. The
    // tolerance is 2 % for the 2DOF arm, 1e-9 for the 1DOF arm (no sag coupling).
    for (name, tol) in [
        ("rig1dof-vertical", [1e-9, 0.0]),
        ("rig2dof-vertical", [2e-2, 2e-2]),
    ] {
        let rig = common::rig(name);
        for payload in [rig.payload, rig.payload_max] {
            let s = load(&rig, payload);
            for (j, t) in rigid_torques(&rig, payload).into_iter().enumerate() {
                let m = &rig.joints[j].motor;
                let i = t / (m.gear_ratio * m.torque_constant * m.gear_efficiency);
                let h = &s.joints[j];
                assert!(
                    (h.torque - t).abs() <= tol[j] * t,
                    "{name} at {payload} kg, joint {j}: torque {} N·m, by hand {t}",
                    h.torque
                );
                assert!(
                    (h.current - i).abs() <= tol[j] * i,
                    "{name} at {payload} kg, joint {j}: i = {} A, by hand {i}",
                    h.current
                );
                let p = i * i * m.resistance;
                assert!((h.power - p).abs() <= 2.0 * tol[j] * p + 1e-12);
                assert!((h.limit_fraction() - i / m.current_limit).abs() <= tol[j] + 1e-12);
                assert_eq!(h.over_rating(), i > m.continuous_current, "{name} {j}");
            }
        }
    }
}

#[test]
fn gauges_at_rest_read_the_cantilever_bending_strain() {
    // strain = −M(x)·(t/2)/(E I) (the link bends down: w'' < 0 on the gauge side the model reads).
    // The model's sag is a sum of the clamped links' modes, whose curvature converges slowly with
    // their number (the 1DOF arm: 0.4 % of the root reading off at 2 modes, 0.04 % at 5); on the
    // 2DOF arm link 2 is also tilted by link 1's tip slope (≈ 0.1 rad, above), so that gravity bends
    // it by cos α ≈ 0.994 less than the straight arm of the hand computation. Tolerances, of the
    // link's root reading: 1DOF 1 % at 2 modes, 0.1 % at 5; 2DOF 1.5 % and 1 %.
    for (name, tols) in [
        ("rig1dof-vertical", [0.01, 0.001]),
        ("rig2dof-vertical", [0.015, 0.01]),
    ] {
        for (modes, tol) in [(2, tols[0]), (5, tols[1])] {
            let rig = common::rig(name).with_modes(modes);
            for payload in [rig.payload, rig.payload_max] {
                let s = load(&rig, payload);
                let mut g = s.gauges.iter();
                for (j, link) in rig.links.iter().enumerate() {
                    let b = &link.beam;
                    let ei = b.youngs_modulus * b.height * b.thickness.powi(3) / 12.0;
                    let root =
                        cantilever_moment(&rig, j, 0.0, payload) * b.thickness / 2.0 / ei * 1e6;
                    for sg in &link.strain_gauges {
                        let m = cantilever_moment(&rig, j, sg.position, payload);
                        let want = -m * b.thickness / 2.0 / ei * 1e6;
                        let got = g.next().unwrap();
                        assert!(
                            (got.reading - want).abs() <= tol * root,
                            "{name}, {modes} modes, {payload} kg, {}: {} µε, by hand {want}",
                            got.name,
                            got.reading
                        );
                        assert_eq!(got.range, [-1000.0, 1000.0]);
                        assert_eq!(got.near_limit(), got.reading.abs() > 700.0);
                    }
                }
            }
        }
    }
}
