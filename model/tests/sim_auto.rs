//! `Integrator::Auto`, the simulator's default: the exponential rule's substeps, each taken by
//! classical RK4 where RK4's own rule admits it (the 3-mode 2DOF rig: three substeps a
//! millisecond either way) and by the exponential step where it does not (the shipped 2-mode
//! rig: one substep, where RK4 would need two). Its accuracy against a fine-step reference is
//! design/tests/sim_fidelity.rs's (which runs the default integrator); model/tests/substep.rs
//! bounds both integrators at their rules.

mod common;
use model::{Integrator, SimRig};

/// The joint voltages of a back-and-forth move, per millisecond.
fn u(k: usize) -> [f64; 2] {
    let t = k as f64 * 1e-3;
    [2.0 * (6.0 * t).sin(), -1.5 * (9.0 * t).cos()]
}

fn run(sim: &mut SimRig, samples: usize) -> Vec<f64> {
    for k in 0..samples {
        sim.write(&u(k), 1e-3);
    }
    sim.state().to_vec()
}

#[test]
fn auto_takes_rk4_where_its_rule_admits_the_substep_and_the_exponential_step_elsewhere() {
    let rig3 = common::rig("rig2dof-horizontal").with_modes(3);
    let mut auto = SimRig::new(&rig3, 1).unwrap();
    assert_eq!(auto.substeps(1e-3), (Integrator::Rk4, 3));
    let mut rk4 = auto.clone();
    rk4.set_integrator(Integrator::Rk4);
    assert_eq!(rk4.substeps(1e-3), (Integrator::Rk4, 3));
    // The same steps, so the same bits.
    assert_eq!(run(&mut auto, 500), run(&mut rk4, 500));

    let rig2 = common::rig("rig2dof-horizontal");
    let mut auto = SimRig::new(&rig2, 1).unwrap();
    assert_eq!(auto.substeps(1e-3), (Integrator::Exponential, 1));
    let mut exp = auto.clone();
    exp.set_integrator(Integrator::Exponential);
    assert_eq!(run(&mut auto, 500), run(&mut exp, 500));
    // At 10 kHz (rtd's fastest period) RK4's rule admits the 0.1 ms step.
    assert_eq!(auto.substeps(1e-4), (Integrator::Rk4, 1));
}
