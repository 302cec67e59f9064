//! The floating-frame assembly (closed-form sums over modes) equals the reference point-by-point
//! assembly: ẋ and the energy at many seeded random states, inputs and payloads, for 1DOF and 2DOF,
//! horizontal and vertical, modal and FEM bases.

mod common;
use model::arm::{ArmModel, Workspace};
use model::config::BeamModel;
use model::sim::Rng;

fn sym(rng: &mut Rng, a: f64) -> f64 {
    a * (2.0 * rng.uniform() - 1.0)
}

/// max over the seeded states of ‖ẋ − ẋ_ref‖∞/‖ẋ_ref‖∞ (acceleration half) and of the energy's relative
/// difference, for `rig` at each payload.
fn worst(rig: &model::Rig, seed: u64) -> (f64, f64) {
    let arm0 = ArmModel::new(rig).unwrap();
    let (mut wd, mut we): (f64, f64) = (0.0, 0.0);
    let mut rng = Rng::new(seed);
    for payload in [0.0, rig.payload, rig.payload_max, 0.37] {
        let mut arm = arm0.clone();
        arm.payload = payload;
        let n = arm.ndof;
        let nj = arm.n_joints();
        let mut ws = Workspace::new(&arm);
        let mut ws_ref = Workspace::new(&arm);
        let mut f = vec![0.0; 2 * n];
        let mut f_ref = vec![0.0; 2 * n];
        for _ in 0..40 {
            let mut x = vec![0.0; 2 * n];
            for i in 0..n {
                let (pos, vel) = if i < nj { (3.1, 4.0) } else { (0.03, 2.0) };
                x[i] = sym(&mut rng, pos);
                x[n + i] = sym(&mut rng, vel);
            }
            let u: Vec<f64> = (0..nj).map(|_| sym(&mut rng, 8.0)).collect();
            let dist: Vec<f64> = (0..nj).map(|_| sym(&mut rng, 0.2)).collect();
            assert!(arm.deriv(&mut ws, &x, &u, &dist, &mut f));
            assert!(arm.deriv_reference(&mut ws_ref, &x, &u, &dist, &mut f_ref));
            assert_eq!(f[..n], f_ref[..n], "ż is copied unchanged");
            let scale = f_ref[n..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 0.0);
            let diff = f[n..]
                .iter()
                .zip(&f_ref[n..])
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            wd = wd.max(diff / scale);
            let (e, e_ref) = (
                arm.energy(&mut ws, &x),
                arm.energy_reference(&mut ws_ref, &x),
            );
            we = we.max((e - e_ref).abs() / e_ref.abs().max(1e-300));
        }
    }
    (wd, we)
}

fn check(name: &str, rig: &model::Rig, seed: u64) {
    let (wd, we) = worst(rig, seed);
    assert!(wd < 1e-12, "{name}: ẋ differs by {wd:e} relative");
    assert!(we < 1e-12, "{name}: energy differs by {we:e} relative");
}

#[test]
fn floating_frame_equals_reference_1dof() {
    for name in ["rig1dof-horizontal", "rig1dof-vertical"] {
        let r = common::rig(name);
        for modes in [1, 2, 3, 5] {
            check(
                &format!("{name} {modes} modes"),
                &r.with_modes(modes),
                modes as u64,
            );
        }
        let fem = r.with_beam(BeamModel::Fem { elements: 3 });
        check(&format!("{name} fem"), &fem, 11);
    }
}

#[test]
fn floating_frame_equals_reference_2dof() {
    for name in ["rig2dof-horizontal", "rig2dof-vertical"] {
        let r = common::rig(name);
        for modes in [1, 2, 3, 5] {
            check(
                &format!("{name} {modes} modes"),
                &r.with_modes(modes),
                7 + modes as u64,
            );
        }
        let fem = r
            .with_beam(BeamModel::Fem { elements: 3 })
            .with_friction(false);
        check(&format!("{name} fem"), &fem, 23);
    }
}
