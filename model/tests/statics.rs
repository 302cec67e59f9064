//! Vertical mounting: static tip deflection against the cantilever formula
//! δ = ρagL⁴/(8EI) + m_p g L³/(3EI).
#![allow(clippy::needless_range_loop)]

mod common;
use model::config::{BeamModel, GRAVITY};
use model::{OperatingPoint, linearize};

fn tip_deflection(rig: &model::Rig, payload: f64) -> f64 {
    let lin = linearize(
        rig,
        &OperatingPoint {
            theta: vec![0.0],
            payload,
        },
    )
    .unwrap();
    let tip = (&lin.c_c * &lin.x0)[0]; // θ + w(L)/L at θ = 0
    tip * rig.links[0].beam.length
}

#[test]
fn static_tip_deflection_matches_the_cantilever_formula() {
    let base = common::rig("rig1dof-vertical");
    let b = &base.links[0].beam;
    let (l, ei) = (b.length, b.ei());
    for payload in [0.0, 0.1, 0.3] {
        let want = b.rho_a() * GRAVITY * l.powi(4) / (8.0 * ei)
            + payload * GRAVITY * l.powi(3) / (3.0 * ei);
        let mut variants: Vec<(String, model::Rig)> = (3..=5)
            .map(|n| {
                (
                    format!("modal {n}"),
                    base.with_modes(n).with_payload(payload),
                )
            })
            .collect();
        // The basis at the nominal payload, the payload changed afterwards (affine in m_p).
        variants.push(("modal 3, nominal basis".into(), base.with_modes(3)));
        for e in [4, 10, 20] {
            variants.push((
                format!("fem {e}"),
                base.with_beam(BeamModel::Fem { elements: e }),
            ));
        }
        for (what, rig) in variants {
            let got = -tip_deflection(&rig, payload);
            assert!(
                ((got - want) / want).abs() < 0.01,
                "{what}, payload {payload}: δ = {got} m, cantilever {want} m"
            );
        }
    }
}

#[test]
fn horizontal_mounting_has_no_static_deflection_and_no_holding_input() {
    let rig = common::rig("rig2dof-horizontal");
    let lin = linearize(
        &rig,
        &OperatingPoint {
            theta: vec![0.4, -0.7],
            payload: 0.2,
        },
    )
    .unwrap();
    assert!(lin.u0.iter().all(|u| *u == 0.0));
    assert_eq!(lin.x0[0], 0.4);
    assert_eq!(lin.x0[1], -0.7);
    assert!(lin.x0.iter().skip(2).all(|v| *v == 0.0));
}

#[test]
fn holding_input_balances_the_rigid_gravity_torque_when_links_hang_down() {
    // θ = −π/2: the link hangs straight down, no bending load, no holding torque.
    let rig = common::rig("rig1dof-vertical").with_payload(0.0);
    let mut r = rig.clone();
    r.joints[0].range = [-2.0, 2.0];
    let lin = linearize(
        &r,
        &OperatingPoint {
            theta: vec![-std::f64::consts::FRAC_PI_2],
            payload: 0.2,
        },
    )
    .unwrap();
    assert!(lin.u0[0].abs() < 1e-12, "u0 = {}", lin.u0[0]);
    assert!(lin.x0.iter().skip(1).all(|v| v.abs() < 1e-12));
}
