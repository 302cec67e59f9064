//! Sensors and outputs, all linear in the state x = [z; ż]:
//! pots y = θ_bj (rad), tachos y = θ̇_bj (rad/s, at the joint), strain gauges y = s·10⁶·(t/2)·w_j''(l)
//! (µstrain at the surface, t = link thickness in the bending plane, s the gauge's calibrated `scale`) — C_m of §19.4.2;
//! controlled outputs: the tip angle of each link relative to its base direction,
//! θ_bj + w_j(L_j)/L_j (for 1DOF the seed's C_p = [1, φ_i(L)/L …]; for 2DOF link 2's tip angle is measured
//! from link 1's tip tangent, like θ_b2), then their rates — C_c.
//!
//! Measurement order (fixed): pot of each joint, tacho of each joint, strain gauges link by link in
//! config order.

use crate::Signal;
use crate::arm::ArmModel;
use crate::config::{Rig, Sensor};
use nalgebra::DMatrix;

fn sig(name: String, unit: &str) -> Signal {
    Signal {
        name,
        unit: unit.to_string(),
    }
}

/// The measured signals in their fixed order.
pub fn measurement_signals(rig: &Rig) -> Vec<Signal> {
    let nj = rig.n_joints();
    let mut v: Vec<Signal> = (1..=nj).map(|j| sig(format!("pot{j}"), "rad")).collect();
    v.extend((1..=nj).map(|j| sig(format!("tacho{j}"), "rad/s")));
    for (j, l) in rig.links.iter().enumerate() {
        v.extend((1..=l.strain_gauges.len()).map(|g| sig(format!("sg{}_{g}", j + 1), "ustrain")));
    }
    v
}

/// The sensor parameters of each measurement, in the same order.
pub fn measurement_sensors(rig: &Rig) -> Vec<&Sensor> {
    let mut v: Vec<&Sensor> = rig.joints.iter().map(|j| &j.pot).collect();
    v.extend(rig.joints.iter().map(|j| &j.tacho));
    for l in &rig.links {
        v.extend(l.strain_gauges.iter().map(|g| &g.sensor));
    }
    v
}

/// What each measurement reads at zero (the gauges' `offset`; 0 for pots and tachos), same order.
pub fn measurement_offsets(rig: &Rig) -> Vec<f64> {
    let mut v = vec![0.0; 2 * rig.n_joints()];
    for l in &rig.links {
        v.extend(l.strain_gauges.iter().map(|g| g.offset));
    }
    v
}

/// The inputs: one tacho-loop reference voltage per joint.
pub fn input_signals(rig: &Rig) -> Vec<Signal> {
    (1..=rig.n_joints())
        .map(|j| sig(format!("u{j}"), "V"))
        .collect()
}

/// The controlled outputs: tip angles, then their rates.
pub fn controlled_signals(rig: &Rig) -> Vec<Signal> {
    let nj = rig.n_joints();
    let mut v: Vec<Signal> = (1..=nj).map(|j| sig(format!("tip{j}"), "rad")).collect();
    v.extend((1..=nj).map(|j| sig(format!("dtip{j}"), "rad/s")));
    v
}

/// C_m (measurements × 2·ndof).
pub fn c_m(rig: &Rig, arm: &ArmModel) -> DMatrix<f64> {
    let nj = rig.n_joints();
    let n = arm.ndof;
    let ng: usize = rig.links.iter().map(|l| l.strain_gauges.len()).sum();
    let mut c = DMatrix::zeros(2 * nj + ng, 2 * n);
    for j in 0..nj {
        c[(j, j)] = 1.0;
        c[(nj + j, n + j)] = 1.0;
    }
    let mut row = 2 * nj;
    for (l, link) in arm.links.iter().zip(&rig.links) {
        for g in &link.strain_gauges {
            for k in 0..l.basis.n() {
                c[(row, l.offset + k)] =
                    g.scale * 1e6 * l.half_thickness * l.basis.eval(k, g.position)[2];
            }
            row += 1;
        }
    }
    c
}

/// C_c (2·joints × 2·ndof).
pub fn c_c(arm: &ArmModel) -> DMatrix<f64> {
    let nj = arm.n_joints();
    let n = arm.ndof;
    let mut c = DMatrix::zeros(2 * nj, 2 * n);
    for (j, l) in arm.links.iter().enumerate() {
        c[(j, j)] = 1.0;
        c[(nj + j, n + j)] = 1.0;
        for (k, p) in l.tip_psi.iter().enumerate() {
            c[(j, l.offset + k)] = p / l.length;
            c[(nj + j, n + l.offset + k)] = p / l.length;
        }
    }
    c
}
