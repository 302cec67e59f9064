//! The static load of the vertical rigs at θ = 0 (`model::holding`): holding currents and the
//! gauges' readings at rest, against hand computations from the database values.

mod common;
use model::config::{GRAVITY, Rig};
use model::holding::static_load;
use model::{OperatingPoint, linearize};

/// The shipped rig `name` with the second-order kinematics of the bent link, the physics under test
/// (the default; explicit, so that a rig file's `kinematics` cannot change what is tested).
fn rig_of(name: &str) -> Rig {
    common::rig(name).with_kinematics(model::config::Kinematics::SecondOrder)
}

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

/// The last link's gravity moment about the point `x` from its clamp, N·m, with the levers of the
/// sagged, inextensible link: a point at arc length ξ sits at (ξ − u(ξ), −w(ξ)) in the link's frame,
/// u(ξ) = ½∫₀^ξ w'² ds, w the linear cantilever's sag under its weight and the payload,
/// w'(s) = q(3L²s − 3Ls² + s³)/(6EI) + P(2Ls − s²)/(2EI) with the loads across the link. On the 2DOF
/// arm link 2 points down along link 1's tip tangent, α = −w_1'(L_1) of link 1 as a cantilever
/// carrying the elbow motor, link 2 and the payload (straight), so its levers are
/// (ξ − u) cos α + w sin α. Also returns w'(x). Trapezoidal rule on 20 000 intervals.
fn sagged_moment(rig: &Rig, x: f64, payload: f64) -> (f64, f64) {
    let g = GRAVITY;
    let last = rig.n_joints() - 1;
    let b = &rig.links[last].beam;
    let l = b.length;
    let rho_a = b.density * b.thickness * b.height;
    let ei = b.youngs_modulus * b.height * b.thickness.powi(3) / 12.0;
    let alpha = if last == 0 {
        0.0
    } else {
        let b1 = &rig.links[0].beam;
        let ei1 = b1.youngs_modulus * b1.height * b1.thickness.powi(3) / 12.0;
        let q1 = b1.density * b1.thickness * b1.height * g;
        let m2 = rho_a * l;
        let f = g * (rig.joints[1].motor.mass + m2 + payload);
        let mt = g * (m2 * l / 2.0 + payload * l);
        let l1 = b1.length;
        -(q1 * l1.powi(3) / (6.0 * ei1) + f * l1 * l1 / (2.0 * ei1) + mt * l1 / ei1)
    };
    let (q, p) = (rho_a * g * alpha.cos(), payload * g * alpha.cos());
    let slope = |s: f64| {
        q * (3.0 * l * l * s - 3.0 * l * s * s + s * s * s) / (6.0 * ei)
            + p * (2.0 * l * s - s * s) / (2.0 * ei)
    };
    let n = 20_000;
    let h = l / n as f64;
    let (mut u, mut w) = (vec![0.0; n + 1], vec![0.0; n + 1]);
    for k in 0..n {
        let (a, c) = (slope(k as f64 * h), slope((k + 1) as f64 * h));
        u[k + 1] = u[k] + 0.25 * (a * a + c * c) * h;
        w[k + 1] = w[k] + 0.5 * (a + c) * h;
    }
    let lever = |k: usize| (k as f64 * h - u[k]) * alpha.cos() + w[k] * alpha.sin();
    let i = (x / h).round() as usize;
    let mut m = 0.0;
    for k in i..n {
        m += 0.5 * rho_a * g * (lever(k) + lever(k + 1) - 2.0 * lever(i)) * h;
    }
    m += payload * g * (lever(n) - lever(i));
    (m, slope(i as f64 * h))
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
    // The link does not stretch: its sag shortens the horizontal levers (foreshortening). The 1DOF
    // arm's torque is checked against the shortened levers of the linear cantilever
    // (`sagged_moment`): 7.5e-4 below the rigid arm's at 0.1 kg, 4.3e-3 at 0.3 kg; the
    // tolerance, 1e-4, is what the linear sag's second-order error leaves. On the 2DOF arm link
    // 1's sag also tilts link 2 by its tip slope w_1'(L_1) ≈ −0.1 rad at the nominal payload
    // (tip moment ≈ 1.4 N·m and tip force ≈ 4.2 N on EI = 11.2 N·m², by hand; ≈ −0.16 rad at the
    // maximum payload), so cos α ≈ 0.994 (0.987) on link 2's levers: measured 1.1e-3 (3.9e-3) of
    // the shoulder's torque and 0.5 % (1.3 %) of the elbow's, checked against the rigid arm at 2 %.
    for (name, tol) in [
        ("rig1dof-vertical", [1e-4, 0.0]),
        ("rig2dof-vertical", [2e-2, 2e-2]),
    ] {
        let rig = rig_of(name);
        for payload in [rig.payload, rig.payload_max] {
            let s = load(&rig, payload);
            let mut hand = rigid_torques(&rig, payload);
            if rig.n_joints() == 1 {
                hand[0] = sagged_moment(&rig, 0.0, payload).0;
            }
            for (j, t) in hand.into_iter().enumerate() {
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
    // The gauge reads 10⁶·(t/2)·w''(x) (the link bends down: w'' < 0 on the gauge side). The
    // bending moment M(x) = EI κ fixes the curvature κ = w''(1 + ½w'²) of the inextensible link, so
    // by hand w'' = −M(x)/(EI (1 + ½w'²)): on the 1DOF arm with M and w' of the sagged levers
    // (`sagged_moment`; the sag takes 0.5 % off the straight arm's moment at the root gauge and
    // 0.7 % at mid-span at 0.3 kg, and ½w'² is 0.4 % at mid-span); the last link of the 2DOF arm
    // the same way, tilted down by link 1's tip slope (≈ 0.1 rad at the nominal payload, 0.16 at
    // the maximum: cos α ≈ 0.987), link 1 of it against the straight cantilever. The model's sag is
    // a sum of the clamped links' modes, whose curvature converges slowly with their number (the
    // 1DOF arm: 0.4 % of the root reading off at 2 modes, 0.05 % at 5). Tolerances, of the link's
    // root reading: 1DOF 1 % at 2 modes, 0.1 % at 5; 2DOF 1.5 % and 1 %.
    for (name, tols) in [
        ("rig1dof-vertical", [0.01, 0.001]),
        ("rig2dof-vertical", [0.015, 0.01]),
    ] {
        for (modes, tol) in [(2, tols[0]), (5, tols[1])] {
            let rig = rig_of(name).with_modes(modes);
            for payload in [rig.payload, rig.payload_max] {
                let s = load(&rig, payload);
                let mut g = s.gauges.iter();
                for (j, link) in rig.links.iter().enumerate() {
                    let b = &link.beam;
                    let ei = b.youngs_modulus * b.height * b.thickness.powi(3) / 12.0;
                    let root =
                        cantilever_moment(&rig, j, 0.0, payload) * b.thickness / 2.0 / ei * 1e6;
                    for sg in &link.strain_gauges {
                        let (m, stretch) = if j + 1 == rig.n_joints() {
                            let (m, w1) = sagged_moment(&rig, sg.position, payload);
                            (m, 1.0 + 0.5 * w1 * w1)
                        } else {
                            (cantilever_moment(&rig, j, sg.position, payload), 1.0)
                        };
                        let want = -m * b.thickness / 2.0 / ei / stretch * 1e6;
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
