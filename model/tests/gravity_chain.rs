//! The arm under gravity against an independent, geometrically exact model (`chain`: rigid segments
//! and rotational springs, exact kinematics, Newton equilibrium, linearised about it).
//! Without the links' foreshortening gravity moved the first mode the wrong way (hanging down instead
//! of up, upright up instead of down, −2.4 % held horizontal), the 2DOF locked-link modes were
//! 16–44 % high (no static moment in link 1's tip body) and the 1DOF tacho pole moved by 6.4 %.
//!
//! Compared system: both joints free with their hub and reflected rotor inertia, the holding torques
//! constant, undamped (tacho-loop damping and modal damping removed): the eigenproblem
//! (M, K + ∂²V_g) at the static equilibrium of the pose. The flexarm side uses 5 modes per link, so
//! that modal truncation is not the error; the chain side is extrapolated in N (Richardson over
//! 50, 100, 200 segments per link with the observed order; `chain_converges_and_its_extrapolation_
//! is_settled` shows the convergence).

#![allow(clippy::needless_range_loop)]

mod chain;
mod common;

use chain::{Chain, richardson};
use model::Rig;
use model::arm::ArmModel;
use model::linalg::gen_sym_eig;
use model::linear::{OperatingPoint, linearize, linearize_arm};
use std::f64::consts::{FRAC_PI_2, TAU};

/// The shipped rig `name` with the second-order kinematics of the bent link, the physics under test
/// (the default; explicit, so that a rig file's `kinematics` cannot change what is tested).
fn rig_of(name: &str) -> Rig {
    common::rig(name).with_kinematics(model::config::Kinematics::SecondOrder)
}

/// Signed natural frequencies (Hz) of the flexarm linearisation: joints free, undamped.
fn model_hz(rig: &Rig, theta: &[f64], payload: f64) -> Vec<f64> {
    let lin = linearize(
        rig,
        &OperatingPoint {
            theta: theta.to_vec(),
            payload,
        },
    )
    .unwrap();
    let (lam, _) = gen_sym_eig(&lin.mass, &lin.stiffness).unwrap();
    lam.iter()
        .map(|l| l.signum() * l.abs().sqrt() / TAU)
        .collect()
}

fn chain_hz(rig: &Rig, theta: &[f64], payload: f64, segments: usize) -> Vec<f64> {
    let c = Chain::arm(rig, segments, payload);
    let y = c.equilibrium(theta);
    c.frequencies(&y, &c.all())
}

/// The chain's first `k` frequencies extrapolated from 50, 100, 200 segments (and the worst order).
fn chain_converged(rig: &Rig, theta: &[f64], payload: f64, k: usize) -> Vec<f64> {
    let f: Vec<Vec<f64>> = [50, 100, 200]
        .iter()
        .map(|&n| chain_hz(rig, theta, payload, n))
        .collect();
    (0..k)
        .map(|i| richardson(f[0][i], f[1][i], f[2][i]).1)
        .collect()
}

struct Row {
    pose: &'static str,
    payload: f64,
    model: [f64; 2],
    chain: [f64; 2],
}

/// The first two elastic frequencies (after the nj joint modes) of the rig's vertical mounting
/// hanging, upright and horizontal at payload 0, nominal and maximum; the model within 0.5 %.
fn compare(name: &str) -> Vec<Row> {
    let rig = rig_of(name).with_modes(5);
    let nj = rig.n_joints();
    let poses: [(&str, f64); 3] = [
        ("hanging", -FRAC_PI_2),
        ("upright", FRAC_PI_2),
        ("horizontal", 0.0),
    ];
    let mut rows = Vec::new();
    for (pose, t1) in poses {
        let mut theta = vec![t1];
        theta.resize(nj, 0.0);
        for payload in [0.0, rig.payload, rig.payload_max] {
            let m = model_hz(&rig, &theta, payload);
            let c = chain_converged(&rig, &theta, payload, nj + 2);
            rows.push(Row {
                pose,
                payload,
                model: [m[nj], m[nj + 1]],
                chain: [c[nj], c[nj + 1]],
            });
        }
    }
    println!("{name}: pose, payload kg, f1 model/chain Hz (err %), f2 model/chain Hz (err %)");
    for r in &rows {
        println!(
            "{:10} {:5.3}  {:8.4} {:8.4} ({:+.3})  {:8.4} {:8.4} ({:+.3})",
            r.pose,
            r.payload,
            r.model[0],
            r.chain[0],
            100.0 * (r.model[0] / r.chain[0] - 1.0),
            r.model[1],
            r.chain[1],
            100.0 * (r.model[1] / r.chain[1] - 1.0)
        );
    }
    rows
}

fn assert_within(rows: &[Row], tol: f64) {
    for r in rows {
        for i in 0..2 {
            let err = (r.model[i] / r.chain[i] - 1.0).abs();
            assert!(
                err < tol,
                "{} at {} kg: elastic mode {} model {} Hz vs chain {} Hz ({:.3} %)",
                r.pose,
                r.payload,
                i + 1,
                r.model[i],
                r.chain[i],
                100.0 * err
            );
        }
    }
}

#[test]
fn vertical_1dof_frequencies_match_the_exact_chain_hanging_upright_and_horizontal() {
    let rows = compare("rig1dof-vertical");
    assert_within(&rows, 5e-3);
    // The physics the chain shows: tension stiffens, compression softens.
    let f = |pose: &str| {
        rows.iter()
            .find(|r| r.pose == pose && r.payload > 0.0)
            .unwrap()
    };
    assert!(f("hanging").model[0] > f("horizontal").model[0]);
    assert!(f("upright").model[0] < f("horizontal").model[0]);
}

#[test]
fn vertical_2dof_frequencies_match_the_exact_chain_hanging_upright_and_horizontal() {
    let rows = compare("rig2dof-vertical");
    assert_within(&rows, 5e-3);
}

/// Held horizontal in the vertical plane the link carries no axial load: its first elastic mode is
/// within 0.1 % of the same arm without gravity (it was −2.4 % for 1DOF and −3.3 % for 2DOF).
#[test]
fn holding_the_arm_horizontal_in_the_vertical_plane_leaves_its_first_mode() {
    for name in ["rig1dof-vertical", "rig2dof-vertical"] {
        let rig = rig_of(name).with_modes(5);
        let nj = rig.n_joints();
        let theta = vec![0.0; nj];
        for payload in [0.0, rig.payload, rig.payload_max] {
            let mut arm = ArmModel::new(&rig).unwrap();
            arm.payload = payload;
            let hz = |arm: &ArmModel| {
                let lin = linearize_arm(&rig, arm, &theta).unwrap();
                let (lam, _) = gen_sym_eig(&lin.mass, &lin.stiffness).unwrap();
                lam[nj].sqrt() / TAU
            };
            let vertical = hz(&arm);
            arm.gravity = 0.0;
            let flat = hz(&arm);
            let shift = vertical / flat - 1.0;
            println!("{name} {payload} kg: {vertical} Hz vs {flat} Hz without gravity");
            assert!(
                shift.abs() < 1e-3,
                "{name} at {payload} kg: first mode {vertical} Hz held horizontal vs {flat} Hz \
                 without gravity ({:.3} %)",
                100.0 * shift
            );
        }
    }
}

/// The 1DOF tacho-loop pole (the fast real pole of A, default fidelity) at 0.3 kg does not move when
/// the vertical rig is held horizontal (it fell by 6.4 %).
#[test]
fn tacho_pole_of_the_vertical_1dof_rig_held_horizontal_stays_put() {
    let pole = |name: &str| {
        let rig = rig_of(name);
        let lin = linearize(
            &rig,
            &OperatingPoint {
                theta: vec![0.0],
                payload: 0.3,
            },
        )
        .unwrap();
        let ev = lin.a.complex_eigenvalues();
        ev.iter()
            .filter(|e| e.im.abs() < 1e-9 * e.re.abs().max(1.0))
            .map(|e| e.re)
            .fold(0.0, f64::min)
    };
    let (vertical, horizontal) = (pole("rig1dof-vertical"), pole("rig1dof-horizontal"));
    println!("tacho pole: vertical {vertical} rad/s, horizontal {horizontal} rad/s");
    assert!(horizontal < -1.0);
    assert!(
        (vertical / horizontal - 1.0).abs() < 5e-3,
        "tacho pole {vertical} rad/s held horizontal vs {horizontal} rad/s mounted horizontally"
    );
}

/// Link 1's clamped modes with link 2 locked (the locked-link column of `design modes`, exact modes
/// and FEM) against link 1 as a clamped chain carrying the elbow motor, hub 2, rotor 2 and link 2
/// as one rigid piece with the payload: within 1 % (they were 16–44 % high without the static moment).
#[test]
fn locked_link_modes_of_link_1_match_a_clamped_chain_carrying_link_2() {
    let rig = rig_of("rig2dof-vertical").with_modes(3);
    for payload in [0.0, rig.payload, rig.payload_max] {
        let report = model::modes::mode_report(&rig, &[0.0, 0.0], payload, 20).unwrap();
        let link1 = &report.links[0];
        let f: Vec<Vec<f64>> = [50, 100, 200]
            .iter()
            .map(|&n| {
                let c = Chain::locked_link1(&rig, n, payload);
                c.frequencies(&vec![0.0; n + 1], &c.unheld())
            })
            .collect();
        for i in 0..2 {
            let want = richardson(f[0][i], f[1][i], f[2][i]).1;
            for (what, got) in [("modal", link1.modal_hz[i]), ("fem", link1.fem_hz[i])] {
                println!(
                    "locked link 1, {payload} kg, mode {}: {what} {got} Hz, chain {want} Hz",
                    i + 1
                );
                assert!(
                    (got / want - 1.0).abs() < 1e-2,
                    "{payload} kg mode {}: {what} {got} Hz vs chain {want} Hz",
                    i + 1
                );
            }
        }
    }
}

/// The reference converges (each halving of the segment shrinks the change by ≥ 1.5×) and its
/// extrapolation is settled: from N = 50, 100, 200 and from 100, 200, 400 within 1e-4. Shown on both
/// rigs hanging at the nominal payload.
#[test]
fn chain_converges_and_its_extrapolation_is_settled() {
    for name in ["rig1dof-vertical", "rig2dof-vertical"] {
        let rig = rig_of(name);
        let nj = rig.n_joints();
        let mut theta = vec![-FRAC_PI_2];
        theta.resize(nj, 0.0);
        let f: Vec<Vec<f64>> = [50, 100, 200, 400]
            .iter()
            .map(|&n| chain_hz(&rig, &theta, rig.payload, n))
            .collect();
        for i in nj..nj + 2 {
            let (p1, r1) = richardson(f[0][i], f[1][i], f[2][i]);
            let (p2, r2) = richardson(f[1][i], f[2][i], f[3][i]);
            println!(
                "{name} elastic mode {}: N=50 {:.6} 100 {:.6} 200 {:.6} 400 {:.6} Hz; \
                 order {p1:.2}, {p2:.2}; extrapolated {r1:.6}, {r2:.6}",
                i - nj + 1,
                f[0][i],
                f[1][i],
                f[2][i],
                f[3][i]
            );
            for k in 0..2 {
                let (d0, d1) = (f[k][i] - f[k + 1][i], f[k + 1][i] - f[k + 2][i]);
                assert!(
                    d1.abs() * 1.5 < d0.abs(),
                    "{name}: no convergence: {d0} then {d1}"
                );
            }
            assert!(
                (r1 / r2 - 1.0).abs() < 1e-4,
                "{name}: extrapolations {r1} vs {r2}"
            );
        }
    }
}

/// The `kinematics = "first-order"` switch gives back the seed's assumed modes, with its
/// wrong-way shift: hanging, the 1DOF link's first mode below the exact model's by more than 2 %
/// (7.379 against 7.543 Hz at 0.1 kg), where the second-order kinematics are within 0.5 %.
#[test]
fn first_order_kinematics_move_the_hanging_mode_the_wrong_way() {
    let rig = rig_of("rig1dof-vertical").with_modes(5);
    let theta = [-FRAC_PI_2];
    let c = chain_converged(&rig, &theta, rig.payload, 3);
    let second = model_hz(&rig, &theta, rig.payload);
    let first = model_hz(
        &rig.with_kinematics(model::config::Kinematics::FirstOrder),
        &theta,
        rig.payload,
    );
    println!(
        "hanging, f1: chain {} Hz, second-order {}, first-order {}",
        c[1], second[1], first[1]
    );
    assert!(
        (second[1] / c[1] - 1.0).abs() < 5e-3,
        "{} vs {}",
        second[1],
        c[1]
    );
    assert!(first[1] / c[1] - 1.0 < -0.02, "{} vs {}", first[1], c[1]);
}
