//! The simulator's substep rules (`modes::exponential_substep_limit` for its default integrator,
//! `modes::rk4_substep_limit` for classical RK4): at its h_max each integrator keeps the nonlinear
//! arm stable and accurate against classical RK4 at an 8× finer step, also away from the
//! linearisation point (a folded 2DOF arm, where the joint-1 inertia and so the friction pole
//! differ) and with friction on.

mod common;
use model::Integrator;
use model::arm::{ArmModel, ArmStep, Workspace};

/// max |x_h − x_fine| / max |x_fine − x0| after `t` seconds of `integrator` at the simulator's
/// h_max for it, with u = 0.3 V from x0.
fn error_vs_fine(s: &model::SimRig, integrator: Integrator, x0: &[f64], t: f64) -> f64 {
    let arm: &ArmModel = s.arm();
    let run = |h: f64, step: ArmStep| {
        let mut ws = Workspace::new(arm);
        let mut x = x0.to_vec();
        let u = vec![0.3; arm.n_joints()];
        for _ in 0..(t / h).round() as usize {
            assert!(step(arm, &mut ws, &mut x, &u, &[], h));
        }
        x
    };
    let mut s = s.clone();
    s.set_integrator(integrator);
    let step = integrator.step();
    // A step that divides t: the simulator's ⌈dt/h_max⌉ substeps per millisecond.
    let h = 1e-3 / (1e-3 / s.max_substep()).ceil();
    let (coarse, fine) = (run(h, step), run(h / 8.0, ArmModel::rk4_step));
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
            for integrator in [Integrator::Exponential, Integrator::Rk4] {
                let e = error_vs_fine(&s, integrator, &x0, 0.2);
                // Measured: ≤ 9.2e-5 for RK4 (the old rule h = 0.5/ρ gave ≤ 1.7e-5); ≤ 1.4e-4
                // for the exponential step, which takes one substep where RK4 takes two (2DOF,
                // 2 modes). An unstable step gives ≫ 1.
                eprintln!("{name} {modes} modes {integrator:?}: relative error {e:e}");
                assert!(
                    e < 3e-4,
                    "{name} {modes} modes, {integrator:?}: relative error {e:e} at h_max"
                );
            }
        }
    }
}
