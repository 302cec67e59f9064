//! The simulated rig: determinism, sensor noise and converters, holding input, payload changes.
#![allow(clippy::needless_range_loop)]

mod common;
use model::SimRig;

fn run(rig: &model::Rig, seed: u64, steps: usize) -> (Vec<f64>, Vec<f64>) {
    let mut s = SimRig::new(rig, seed).unwrap();
    let ny = s.measurements().len();
    let mut y = vec![0.0; ny];
    let mut log = Vec::new();
    for k in 0..steps {
        s.read(&mut y);
        log.extend_from_slice(&y);
        let u: Vec<f64> = (0..s.n_inputs())
            .map(|j| s.u_hold()[j] + if k < 50 { 2.0 } else { -1.0 } * (j as f64 + 1.0))
            .collect();
        s.write(&u, 1e-3);
    }
    (log, s.state().to_vec())
}

#[test]
fn same_seed_gives_bit_identical_runs_and_another_seed_differs() {
    let rig = common::rig("rig2dof-vertical");
    let (y1, x1) = run(&rig, 7, 200);
    let (y2, x2) = run(&rig, 7, 200);
    assert!(y1.iter().zip(&y2).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(x1.iter().zip(&x2).all(|(a, b)| a.to_bits() == b.to_bits()));
    let (y3, x3) = run(&rig, 8, 200);
    assert!(
        y1.iter().zip(&y3).any(|(a, b)| a != b),
        "noise does not depend on the seed"
    );
    // the plant itself is noise-free: same trajectory
    assert!(x1.iter().zip(&x3).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn measurements_follow_the_fixed_order_and_units() {
    let s = SimRig::new(&common::rig("rig2dof-horizontal"), 1).unwrap();
    let names: Vec<&str> = s.measurements().iter().map(|m| m.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "pot1", "pot2", "tacho1", "tacho2", "sg1_1", "sg1_2", "sg2_1", "sg2_2"
        ]
    );
    let units: Vec<&str> = s.measurements().iter().map(|m| m.unit.as_str()).collect();
    assert_eq!(
        units,
        [
            "rad", "rad", "rad/s", "rad/s", "ustrain", "ustrain", "ustrain", "ustrain"
        ]
    );
    assert_eq!(s.n_inputs(), 2);
    let (lo, hi) = s.dac_limits();
    assert_eq!((lo, hi), (&[-10.0, -10.0][..], &[10.0, 10.0][..]));
}

#[test]
fn sensor_noise_has_the_configured_spread_and_no_bias() {
    let rig = common::rig("rig1dof-horizontal");
    let mut s = SimRig::new(&rig, 42).unwrap();
    let ny = s.measurements().len();
    let mut y = vec![0.0; ny];
    let n = 20_000;
    let mut sum = vec![0.0; ny];
    let mut sq = vec![0.0; ny];
    for _ in 0..n {
        s.read(&mut y);
        for i in 0..ny {
            sum[i] += y[i];
            sq[i] += y[i] * y[i];
        }
    }
    let stds = [
        rig.joints[0].pot.noise_std,
        rig.joints[0].tacho.noise_std,
        0.5,
        0.5,
    ];
    for i in 0..ny {
        let mean = sum[i] / n as f64;
        let std = (sq[i] / n as f64 - mean * mean).sqrt();
        assert!(
            mean.abs() < 5.0 * stds[i] / (n as f64).sqrt() + 1e-4 * stds[i],
            "{i}: mean {mean}"
        );
        // ADC steps are far below the noise for these 16-bit channels
        assert!(
            (std / stds[i] - 1.0).abs() < 0.05,
            "{i}: std {std} vs {}",
            stds[i]
        );
    }
}

#[test]
fn adc_clips_to_its_range_and_quantises() {
    let mut rig = common::rig("rig1dof-horizontal");
    rig.joints[0].tacho.noise_std = 0.0;
    rig.joints[0].pot.noise_std = 0.0;
    rig.joints[0].pot.adc_bits = 8;
    let mut s = SimRig::new(&rig, 1).unwrap();
    let (_, hi) = s.sensor_ranges();
    let tacho_max = hi[1];
    assert!((tacho_max - 10.0 / 1.2).abs() < 1e-12);
    let mut x = s.state().to_vec();
    x[0] = 0.1234;
    let nd = s.arm().ndof;
    x[nd] = 50.0; // θ̇ far beyond the tacho range
    s.set_initial(&x);
    let mut y = vec![0.0; 4];
    s.read(&mut y);
    assert!((y[1] - tacho_max).abs() < 1e-9, "tacho {}", y[1]);
    let step = 20.0 / 255.0 / 1.7; // 8-bit over ±10 V at 1.7 V/rad
    assert!(
        (y[0] - 0.1234).abs() <= 0.5 * step + 1e-12 && (y[0] - 0.1234).abs() > 1e-6,
        "pot {}",
        y[0]
    );
    assert!(
        ((y[0] + 10.0 / 1.7) / step - ((y[0] + 10.0 / 1.7) / step).round()).abs() < 1e-6,
        "not on an ADC level"
    );
}

#[test]
fn dac_saturates_at_its_range() {
    let rig = common::rig("rig1dof-horizontal");
    let mut a = SimRig::new(&rig, 1).unwrap();
    let mut b = SimRig::new(&rig, 1).unwrap();
    for _ in 0..20 {
        a.write(&[100.0], 1e-3);
        b.write(&[10.0], 1e-3);
    }
    assert_eq!(a.state(), b.state());
    assert!(a.state()[0] > 0.01);
}

#[test]
fn starts_at_the_gravity_equilibrium_and_the_holding_input_keeps_it() {
    let rig = common::rig("rig1dof-vertical").with_friction(false);
    let mut s = SimRig::new(&rig, 3).unwrap();
    let x0 = s.state().to_vec();
    assert!(x0[1] < 0.0, "the link sags under gravity");
    let u = s.u_hold().to_vec();
    assert!(u[0] > 0.0);
    for _ in 0..500 {
        s.write(&u, 1e-3);
    }
    // only the DAC's quantisation of u_hold (half a 12-bit step) moves it
    let mut tip = [0.0];
    s.tip_angles(&mut tip);
    assert!(
        (s.state()[0] - x0[0]).abs() < 0.05,
        "θ drifted to {}",
        s.state()[0]
    );
    assert!(s.state()[2].abs() < 0.1);
    assert!((s.time() - 0.5).abs() < 1e-9);
    // without the holding input it falls
    let mut f = SimRig::new(&rig, 3).unwrap();
    for _ in 0..300 {
        f.write(&[0.0], 1e-3);
    }
    // ... at the terminal velocity of the tacho loop, gravity torque / loop damping
    let act = f.arm().joints[0].actuator;
    let v_term = -u[0] * act.torque_gain / act.damping;
    let v = f.state()[f.arm().ndof];
    assert!(f.state()[0] < 0.5 * v_term * 0.3, "θ = {}", f.state()[0]);
    assert!(
        (v / v_term - 1.0).abs() < 0.1,
        "falls at {v} rad/s, terminal {v_term}"
    );
}

#[test]
fn heavier_payload_and_disturbance_pull_the_arm_down() {
    let rig = common::rig("rig1dof-vertical").with_friction(false);
    let mut light = SimRig::new(&rig, 1).unwrap();
    let mut heavy = SimRig::new(&rig, 1).unwrap();
    let mut pushed = SimRig::new(&rig, 1).unwrap();
    heavy.set_payload(0.3);
    pushed.set_disturbance(&[-0.5]);
    let u = light.u_hold().to_vec();
    for _ in 0..200 {
        light.write(&u, 1e-3);
        heavy.write(&u, 1e-3);
        pushed.write(&u, 1e-3);
    }
    assert!(heavy.state()[0] < light.state()[0] - 1e-3);
    assert!(pushed.state()[0] < light.state()[0] - 1e-3);
}

#[test]
fn energy_decays_when_the_arm_swings_freely_with_damping() {
    let rig = common::rig("rig2dof-horizontal");
    let mut s = SimRig::new(&rig, 1).unwrap();
    let mut x = s.state().to_vec();
    x[6] = 1.0;
    x[7] = -1.0;
    s.set_initial(&x);
    let mut e = s.energy();
    assert!(e > 0.0);
    for _ in 0..10 {
        for _ in 0..10 {
            s.write(&[0.0, 0.0], 1e-3);
        }
        let e1 = s.energy();
        assert!(e1 < e);
        e = e1;
    }
}

#[test]
fn bad_inputs_do_not_panic() {
    let mut s = SimRig::new(&common::rig("rig2dof-vertical"), 1).unwrap();
    s.write(&[f64::NAN], f64::NAN);
    s.write(&[], 1e-3);
    s.write(&[1.0, 2.0, 3.0], -1.0);
    s.set_initial(&[0.0; 100]);
    s.set_disturbance(&[f64::INFINITY]);
    s.set_payload(f64::NAN);
    let mut y = vec![0.0; 2];
    s.read(&mut y);
    let mut t = vec![0.0; 7];
    s.tip_angles(&mut t);
    assert!(s.state().iter().all(|v| v.is_finite()));
}

#[test]
fn small_steps_follow_the_linearisation() {
    // A 0.05 V step on top of the holding input: the nonlinear plant and e^{At} of the linear model
    // agree (the step is small, so the nonlinearity is second order).
    use model::{OperatingPoint, linearize};
    use nalgebra::DMatrix;
    for name in ["rig1dof-vertical", "rig2dof-vertical"] {
        let mut rig = common::rig(name).with_friction(false);
        for j in &mut rig.joints {
            j.dac.bits = 24; // keep the DAC's rounding of u0 out of the comparison
        }
        let nj = rig.n_joints();
        let lin = linearize(
            &rig,
            &OperatingPoint {
                theta: vec![0.0; nj],
                payload: rig.payload,
            },
        )
        .unwrap();
        let mut s = SimRig::new(&rig, 1).unwrap();
        let du = 0.05;
        let u: Vec<f64> = (0..nj).map(|j| lin.u0[j] + du).collect();
        for _ in 0..200 {
            s.write(&u, 1e-3);
        }
        let ns = lin.a.nrows();
        let mut aug = DMatrix::zeros(ns + 1, ns + 1);
        aug.view_mut((0, 0), (ns, ns)).copy_from(&lin.a);
        for r in 0..ns {
            aug[(r, ns)] = (0..nj).map(|j| lin.b[(r, j)] * du).sum();
        }
        let phi = (aug * 0.2).exp();
        let dx_lin: Vec<f64> = (0..ns).map(|r| phi[(r, ns)]).collect();
        let mut tips = vec![0.0; nj];
        s.tip_angles(&mut tips);
        let x0_tips = &lin.c_c * &lin.x0;
        for j in 0..nj {
            let d_sim = tips[j] - x0_tips[j];
            let d_lin: f64 = (0..ns).map(|c| lin.c_c[(j, c)] * dx_lin[c]).sum();
            assert!(
                d_lin.abs() > 1e-3,
                "{name}: the step moved tip {j} by {d_lin}"
            );
            assert!(
                (d_sim - d_lin).abs() < 0.02 * d_lin.abs(),
                "{name} tip {j}: nonlinear {d_sim} vs linear {d_lin}"
            );
        }
    }
}
