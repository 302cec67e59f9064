//! With damping, friction and input off the nonlinear models conserve their total energy.
#![allow(clippy::needless_range_loop)]

mod common;
use model::arm::{ArmModel, Workspace};

fn drift(name: &str, modes: usize, x_init: &dyn Fn(&ArmModel) -> Vec<f64>) -> (f64, f64) {
    let rig = common::rig(name).with_modes(modes);
    let arm = ArmModel::new(&rig).unwrap().conservative();
    let mut ws = Workspace::new(&arm);
    let mut x = x_init(&arm);
    let u = vec![0.0; arm.n_joints()];
    let e0 = arm.energy(&mut ws, &x);
    let h: f64 = std::env::var("EH")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2.5e-4);
    let steps = (10.0 / h).round() as usize;
    let mut worst: f64 = 0.0;
    // The energy scale: kinetic + elastic at the start, so that a gravity offset cannot mask a drift.
    let v0 = {
        let mut xs = x.clone();
        for v in xs.iter_mut().take(arm.ndof) {
            *v = 0.0;
        }
        arm.energy(&mut ws, &xs)
    };
    let scale = (e0 - v0).abs().max(e0.abs());
    for step in 0..steps {
        assert!(arm.rk4_step(&mut ws, &mut x, &u, &[], h));
        if step % 100 == 99 {
            worst = worst.max((arm.energy(&mut ws, &x) - e0).abs() / scale);
        }
    }
    let moved = x[0].abs() + x[arm.ndof].abs();
    (worst, moved)
}

fn swing(arm: &ArmModel) -> Vec<f64> {
    let n = arm.ndof;
    let mut x = vec![0.0; 2 * n];
    x[n] = 1.5; // θ̇_b1
    if arm.n_joints() == 2 {
        x[1] = 0.4;
        x[n + 1] = -2.0;
    }
    let l = &arm.links[0];
    x[l.offset] = 0.01; // first mode of link 1 deflected
    x[n + l.offset + 1] = 0.05;
    x
}

#[test]
fn energy_is_conserved_1dof_horizontal() {
    let (d, moved) = drift("rig1dof-horizontal", 2, &swing);
    assert!(d < 1e-6, "relative energy drift {d}");
    assert!(moved > 0.1);
}

#[test]
fn energy_is_conserved_1dof_vertical() {
    let (d, _) = drift("rig1dof-vertical", 2, &swing);
    assert!(d < 1e-6, "relative energy drift {d}");
}

#[test]
fn energy_is_conserved_2dof_horizontal() {
    let (d, _) = drift("rig2dof-horizontal", 2, &swing);
    assert!(d < 1e-6, "relative energy drift {d}");
}

#[test]
fn energy_is_conserved_2dof_vertical() {
    let (d, _) = drift("rig2dof-vertical", 2, &swing);
    assert!(d < 1e-6, "relative energy drift {d}");
}

#[test]
fn dissipation_removes_energy() {
    // The same swing with damping on loses energy monotonically (sampled), u = 0.
    let rig = common::rig("rig2dof-vertical");
    let arm = ArmModel::new(&rig).unwrap();
    let mut ws = Workspace::new(&arm);
    let mut x = swing(&arm);
    let mut e = arm.energy(&mut ws, &x);
    for _ in 0..20 {
        for _ in 0..50 {
            arm.rk4_step(&mut ws, &mut x, &[0.0, 0.0], &[], 1e-4);
        }
        let e1 = arm.energy(&mut ws, &x);
        assert!(e1 < e, "energy rose from {e} to {e1}");
        e = e1;
    }
}
