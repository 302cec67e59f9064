//! The simulator's RK4 substep rule (`modes::rk4_substep_limit`): at its h_max the nonlinear arm is
//! stable and accurate against an 8× finer step, also away from the linearisation point (a folded
//! 2DOF arm, where the joint-1 inertia and so the friction pole differ) and with friction on.

mod common;
use model::arm::{ArmModel, Workspace};

/// max |x_h − x_fine| / max |x_fine − x0| after `t` seconds of RK4 at the simulator's h_max, with
/// u = 0.3 V from x0.
fn error_vs_fine(s: &model::SimRig, x0: &[f64], t: f64) -> f64 {
    let arm: &ArmModel = s.arm();
    let run = |h: f64| {
        let mut ws = Workspace::new(arm);
        let mut x = x0.to_vec();
        let u = vec![0.3; arm.n_joints()];
        for _ in 0..(t / h).round() as usize {
            assert!(arm.rk4_step(&mut ws, &mut x, &u, &[], h));
        }
        x
    };
    // A step that divides t: the simulator's ⌈dt/h_max⌉ substeps per millisecond.
    let h = 1e-3 / (1e-3 / s.max_substep()).ceil();
    let (coarse, fine) = (run(h), run(h / 8.0));
    let moved = fine
        .iter()
        .zip(x0)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let err = coarse
        .iter()
        .zip(&fine)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(moved > 1e-3, "the arm moved by {moved}");
    err / moved
}

#[test]
fn substep_rule_is_stable_and_accurate() {
    for name in [
        "rig1dof-horizontal",
        "rig1dof-vertical",
        "rig2dof-horizontal",
        "rig2dof-vertical",
    ] {
        for modes in [1, 2, 3] {
            let rig = common::rig(name).with_modes(modes);
            let s = model::SimRig::new(&rig, 1).unwrap();
            let n = s.arm().ndof;
            let mut x0 = s.state().to_vec();
            x0[n] = 0.5; // moving joint 1
            if s.arm().n_joints() == 2 {
                x0[1] = 2.8; // folded elbow
            }
            let e = error_vs_fine(&s, &x0, 0.2);
            // Measured: ≤ 9.2e-5 (the old rule h = 0.5/ρ gave ≤ 1.7e-5); an unstable step gives ≫ 1.
            assert!(
                e < 3e-4,
                "{name} {modes} modes: relative error {e:e} at h_max"
            );
        }
    }
}
