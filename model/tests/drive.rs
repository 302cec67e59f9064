//! The drive's limits: the amplifier's supply and current limit, the gear's
//! efficiency, and what the simulated rig reports of them. Hand computations use the database
//! values only (`configs/params.toml` through the rig), never the actuator code under test.

mod common;
use model::arm::{ArmModel, Workspace};
use model::config::{Motor, Rig};
use model::{Integrator, SimRig, parse_rig};
use std::path::Path;

/// The armature by hand from the motor's catalogue values: V_a = k_p(u − k_tg N θ̇) clipped to the
/// supply, i = (V_a − k_e N θ̇)/R_a clipped to the current limit, torque η N k_t i − N² f θ̇.
/// Returns (V_a, i, torque).
fn by_hand(m: &Motor, u: f64, w: f64) -> (f64, f64, f64) {
    let wm = m.gear_ratio * w;
    let va =
        (m.amplifier_gain * (u - m.tacho_gain * wm)).clamp(-m.supply_voltage, m.supply_voltage);
    let i = (va - m.back_emf * wm) / m.resistance;
    let (va, i) = if i.abs() > m.current_limit {
        let i = m.current_limit.copysign(i);
        (m.resistance * i + m.back_emf * wm, i)
    } else {
        (va, i)
    };
    let n = m.gear_ratio;
    (
        va,
        i,
        m.gear_efficiency * n * m.torque_constant * i - n * n * m.viscous * w,
    )
}

/// The rig with the motors' limits removed (what the model was before the limits).
fn unlimited(rig: &Rig) -> Rig {
    let mut r = rig.clone();
    for j in &mut r.joints {
        j.motor.supply_voltage = f64::INFINITY;
        j.motor.current_limit = f64::INFINITY;
    }
    r
}

/// Drive `rig` with u = +10 V from rest for 0.15 s, then −10 V at speed for 0.15 s, one substep
/// per write; after every substep the armature must lie within the limits, agree with the hand
/// computation, and be the torque the dynamics apply.
fn saturating_run(name: &str) {
    let rig = common::rig(name);
    let mut sim = SimRig::new(&rig, 3).unwrap();
    let h = sim.max_substep();
    assert_eq!(sim.substeps(h).1, 1);
    let free = ArmModel::new(&unlimited(&rig)).unwrap();
    let mut ws = Workspace::new(&free);
    let arm = sim.arm().clone();
    let mut ws_lim = Workspace::new(&arm);
    let (n, nj) = (arm.ndof, rig.n_joints());
    let steps = (0.15 / h).round() as usize;
    let mut writes = 0u64;
    let mut peak_i = vec![0.0f64; nj];
    for sign in [1.0, -1.0] {
        let u = vec![10.0 * sign; nj];
        for _ in 0..steps {
            sim.write(&u, h);
            writes += 1;
            let x = sim.state().to_vec();
            for (j, jn) in rig.joints.iter().enumerate() {
                let m = &jn.motor;
                let a = sim.armature(j).unwrap();
                assert!(
                    a.voltage.abs() <= m.supply_voltage * (1.0 + 1e-12),
                    "{name} joint {j}: V_a = {} V on a {} V supply",
                    a.voltage,
                    m.supply_voltage
                );
                assert!(
                    a.current.abs() <= m.current_limit * (1.0 + 1e-12),
                    "{name} joint {j}: i = {} A, limit {} A",
                    a.current,
                    m.current_limit
                );
                let (va, i, t) = by_hand(m, u[j], x[n + j]);
                assert!((a.voltage - va).abs() <= 1e-9 * m.supply_voltage);
                assert!((a.current - i).abs() <= 1e-9 * m.current_limit);
                assert!((a.torque - t).abs() <= 1e-9 * t.abs().max(1.0));
                peak_i[j] = peak_i[j].max(i.abs());
            }
            // The dynamics apply that torque: the same accelerations as the unlimited law at the
            // input that gives it, u_eq = (τ + c θ̇)/b_u.
            let mut u_eq = vec![0.0; nj];
            for (j, jn) in rig.joints.iter().enumerate() {
                let m = &jn.motor;
                let (nr, kt) = (m.gear_ratio, m.gear_efficiency * m.torque_constant);
                let b_u = nr * kt * m.amplifier_gain / m.resistance;
                let c = nr
                    * nr
                    * (m.viscous
                        + kt * (m.amplifier_gain * m.tacho_gain + m.back_emf) / m.resistance);
                u_eq[j] = (by_hand(m, u[j], x[n + j]).2 + c * x[n + j]) / b_u;
            }
            let (mut f_lim, mut f_eq) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
            assert!(arm.deriv(&mut ws_lim, &x, &u, &[], &mut f_lim));
            assert!(free.deriv(&mut ws, &x, &u_eq, &[], &mut f_eq));
            for j in 0..nj {
                let (a, b) = (f_lim[n + j], f_eq[n + j]);
                assert!(
                    (a - b).abs() <= 1e-8 * b.abs().max(1.0),
                    "{name} joint {j}: θ̈ = {a} with the limits, {b} from the clipped torque"
                );
            }
        }
    }
    assert!(sim.armature(nj).is_none(), "no joint {nj}");
    for (j, (d, jn)) in sim.drive_stats().iter().zip(&rig.joints).enumerate() {
        let m = &jn.motor;
        assert_eq!(d.samples, writes);
        assert!(
            d.voltage_limited > 0 && d.current_limited > 0,
            "{name} joint {j}: ±10 V must hit both limits: {d:?}"
        );
        assert!(d.peak_voltage <= m.supply_voltage && d.peak_current <= m.current_limit);
        assert!((d.peak_current - m.current_limit).abs() <= 1e-12 * m.current_limit);
        assert!((d.peak_current - peak_i[j]).abs() <= 1e-9 * m.current_limit);
        let p = m.current_limit * m.current_limit * m.resistance;
        assert!((d.peak_power - p).abs() <= 1e-9 * p, "{d:?}");
    }
}

#[test]
fn saturating_command_stays_within_supply_and_current_limit_1dof() {
    saturating_run("rig1dof-horizontal");
}

#[test]
fn saturating_command_stays_within_supply_and_current_limit_2dof_vertical() {
    saturating_run("rig2dof-vertical");
}

#[test]
fn inside_the_limits_the_model_is_the_unlimited_law_bit_for_bit() {
    for name in ["rig1dof-vertical", "rig2dof-vertical"] {
        let rig = common::rig(name);
        let mut a = SimRig::new(&rig, 7).unwrap();
        let mut b = SimRig::new(&unlimited(&rig), 7).unwrap();
        let hold = a.u_hold().to_vec();
        for k in 0..500 {
            let t = k as f64 * 1e-3;
            let u: Vec<f64> = hold.iter().map(|h| h + 0.3 * (6.0 * t).sin()).collect();
            a.write(&u, 1e-3);
            b.write(&u, 1e-3);
        }
        for (p, q) in a.state().iter().zip(b.state()) {
            assert_eq!(p.to_bits(), q.to_bits(), "{name}");
        }
        assert!(
            a.drive_stats()
                .iter()
                .all(|d| !d.limited() && d.samples == 500)
        );
        assert!(a.drive_stats()[0].peak_current > 0.0);
    }
    // At η = 1 the constants are eq. 19.1's, the same bits as the formulas before the efficiency.
    let mut rig = common::rig("rig1dof-horizontal");
    rig.joints[0].motor.gear_efficiency = 1.0;
    let m = &rig.joints[0].motor;
    let a = model::actuator::Actuator::new(m, rig.fidelity.actuator);
    let n = m.gear_ratio;
    let loop_f = m.viscous
        + m.torque_constant * (m.amplifier_gain * m.tacho_gain + m.back_emf) / m.resistance;
    assert_eq!(
        a.torque_gain.to_bits(),
        (n * m.torque_constant * m.amplifier_gain / m.resistance).to_bits()
    );
    assert_eq!(a.damping.to_bits(), (n * n * loop_f).to_bits());
    assert_eq!(
        a.k1.to_bits(),
        (m.torque_constant * m.amplifier_gain / (m.resistance * m.inertia * n)).to_bits()
    );
    assert_eq!(a.k3.to_bits(), (-loop_f / m.inertia).to_bits());
}

#[test]
fn gear_efficiency_scales_the_motor_torque_at_the_joint() {
    let rig = common::rig("rig1dof-vertical");
    let eta = rig.joints[0].motor.gear_efficiency;
    assert!(eta > 0.0 && eta < 1.0);
    let mut ideal = rig.clone();
    ideal.joints[0].motor.gear_efficiency = 1.0;
    let order = rig.fidelity.actuator;
    let a = model::actuator::Actuator::new(&rig.joints[0].motor, order);
    let a1 = model::actuator::Actuator::new(&ideal.joints[0].motor, order);
    let m = &rig.joints[0].motor;
    let viscous = m.gear_ratio * m.gear_ratio * m.viscous;
    // b_u and the electrical part of c scale by η; the shaft's viscous friction does not.
    assert!((a.torque_gain - eta * a1.torque_gain).abs() <= 1e-14 * a1.torque_gain);
    assert!(
        ((a.damping - viscous) - eta * (a1.damping - viscous)).abs() <= 1e-12 * a1.damping,
        "{} {}",
        a.damping,
        a1.damping
    );
    // In the current limit the joint gets η N k_t i_max − N² f θ̇.
    for w in [-2.0, 0.0, 1.0] {
        let (t, t1) = (a.armature(10.0, w), a1.armature(10.0, w));
        assert!(t.current_limited && t1.current_limited);
        let want = eta * m.gear_ratio * m.torque_constant * m.current_limit - viscous * w;
        assert!((t.torque - want).abs() <= 1e-12 * want.abs(), "{t:?}");
        assert!(((t.torque + viscous * w) - eta * (t1.torque + viscous * w)).abs() <= 1e-12);
    }
    // Holding the same gravity torque takes 1/η the input.
    let op = model::OperatingPoint {
        theta: vec![0.0],
        payload: rig.payload,
    };
    let (u, u1) = (
        model::linearize(&rig, &op).unwrap().u0[0],
        model::linearize(&ideal, &op).unwrap().u0[0],
    );
    assert!((u * eta - u1).abs() <= 1e-12 * u1.abs(), "{u} vs {u1}/η");
}

#[test]
fn a_saturating_run_is_integrated_as_accurately_as_a_fine_reference() {
    // The drive's law has kinks where a limit engages; the substep rule was set without them.
    // The shipped vertical 2DOF rig, friction on, ±10 V: the rule's step against classical RK4
    // at an 8× finer step, as model/tests/substep.rs does for the unsaturated plant.
    let rig = common::rig("rig2dof-vertical");
    let mut fast = SimRig::new(&rig, 1).unwrap();
    let mut fine = SimRig::new(&rig, 1).unwrap();
    fine.set_integrator(Integrator::Rk4);
    fine.set_max_substep(fast.max_substep() / 8.0);
    let (mut ta, mut tb) = ([0.0; 2], [0.0; 2]);
    let mut worst: f64 = 0.0;
    for k in 0..200 {
        let u = if k < 100 {
            [10.0, -10.0]
        } else {
            [-10.0, 10.0]
        };
        fast.write(&u, 1e-3);
        fine.write(&u, 1e-3);
        fast.tip_angles(&mut ta);
        fine.tip_angles(&mut tb);
        for j in 0..2 {
            worst = worst.max((ta[j] - tb[j]).abs());
        }
    }
    assert!(fast.drive_stats().iter().all(|d| d.current_limited > 10));
    // The tips travel ≈ 1.5 rad; the bound is substep.rs's relative 1.4e-4 of that (measured
    // 1.33e-4 rad, 0.9e-4 relative).
    let travel = tb.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    assert!(travel > 0.1, "{travel}");
    assert!(
        worst <= 1.4e-4 * travel,
        "tip error {worst:e} rad over a travel of {travel} rad"
    );
}

#[test]
fn drive_fields_default_to_no_limit_and_bad_values_name_the_field() {
    let db_text = std::fs::read_to_string(common::configs().join("params.toml")).unwrap();
    let rig_text =
        std::fs::read_to_string(common::configs().join("rig1dof-horizontal.toml")).unwrap();
    // A database without the fields: no limits, η = 1, L = 0.
    let bare: String = db_text
        .lines()
        .filter(|l| {
            ![
                "supply_voltage",
                "current_limit",
                "continuous_current",
                "gear_efficiency",
                "inductance",
            ]
            .iter()
            .any(|k| l.starts_with(k))
        })
        .collect::<Vec<_>>()
        .join("\n");
    let db = model::config::ParamDb::parse(&bare, Path::new("db.toml")).unwrap();
    let r = parse_rig(&rig_text, Path::new("r.toml"), &db).unwrap();
    let m = &r.joints[0].motor;
    assert!(m.supply_voltage.is_infinite() && m.current_limit.is_infinite());
    assert!(m.continuous_current.is_infinite());
    assert_eq!((m.gear_efficiency, m.inductance), (1.0, 0.0));
    let db = model::config::ParamDb::parse(&db_text, Path::new("db.toml")).unwrap();
    for (field, value) in [
        ("supply_voltage", "-24.0"),
        ("supply_voltage", "nan"),
        ("current_limit", "0.0"),
        ("continuous_current", "-1.0"),
        ("gear_efficiency", "1.2"),
        ("gear_efficiency", "0.0"),
        ("inductance", "-1e-3"),
        ("inductance", "inf"),
    ] {
        let text = rig_text.replace(
            "motor = \"gm60\"",
            &format!("motor = {{ name = \"gm60\", {field} = {value} }}"),
        );
        let e = parse_rig(&text, Path::new("bad.toml"), &db)
            .unwrap_err()
            .to_string();
        let want = format!("joints[0].motor.{field}");
        assert!(e.contains("bad.toml") && e.contains(&want), "{e}");
    }
}
