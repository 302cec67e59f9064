//! Closed-loop simulation: linear exactness against A_cl, integral
//! action under disturbance and payload mismatch, anti-windup, the default designs on a plant with
//! more modes than their design model, reproducibility, and `design simulate`'s bad input.
//!
//! Every artifact is synthesised once per test binary (OnceLock). The 2DOF schedules are the
//! design files' weights on a coarser grid (3 points per axis over the range the step visits) to
//! keep the suite fast; the full grids are certified by `design synth`.

use ctl::{Artifact, Axis, AxisVar, Reference, ReferenceContext};
use design::eval::{Goals, check, evaluate_with, gauge_noise};
use design::lti::closed_loop::{ControllerMatrices, closed_loop_matrix};
use design::run::{Run, RunSchema, RunWriter};
use design::simulate::{SimSpec, simulate, simulate_linear, simulate_to_run};
use design::synth::{Design, synth_rig};
use model::Rig;
use nalgebra::{DMatrix, DVector};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

fn synth(rig: &str, design: &str, integral: bool, axes: Option<Vec<Axis>>) -> Artifact {
    let path = cfg(design);
    let text = std::fs::read_to_string(&path).unwrap();
    let text = if integral {
        text
    } else {
        text.replace("integral = true", "integral = false")
    };
    let mut d = Design::parse(&text, &path.display().to_string()).unwrap();
    assert_eq!(d.integral, integral);
    if axes.is_some() {
        d.axes = axes;
    }
    synth_rig(&cfg(rig), &d).unwrap().artifact
}

fn axis(var: AxisVar, grid: &[f64]) -> Axis {
    Axis {
        var,
        grid: grid.to_vec(),
    }
}

macro_rules! artifact {
    ($name:ident, $rig:expr, $design:expr, $integral:expr, $axes:expr) => {
        fn $name() -> &'static Artifact {
            static A: OnceLock<Artifact> = OnceLock::new();
            A.get_or_init(|| synth($rig, $design, $integral, $axes))
        }
    };
}

artifact!(
    h1,
    "rig1dof-horizontal.toml",
    "design-1dof.toml",
    true,
    None
);
artifact!(
    h1_noint,
    "rig1dof-horizontal.toml",
    "design-1dof.toml",
    false,
    None
);
artifact!(
    h1_fast,
    "rig1dof-horizontal.toml",
    "design-1dof-fast.toml",
    true,
    None
);
artifact!(
    v1,
    "rig1dof-vertical.toml",
    "design-1dof-vertical.toml",
    true,
    None
);
artifact!(
    v1_noint,
    "rig1dof-vertical.toml",
    "design-1dof-vertical.toml",
    false,
    None
);
artifact!(
    h2,
    "rig2dof-horizontal.toml",
    "design-2dof.toml",
    true,
    Some(vec![
        axis(AxisVar::Theta2, &[-0.25, 0.25, 0.75]),
        axis(AxisVar::Payload, &[0.0, 0.1, 0.2])
    ])
);
artifact!(
    v2,
    "rig2dof-vertical.toml",
    "design-2dof-vertical.toml",
    true,
    Some(vec![
        axis(AxisVar::Theta1, &[-0.25, 0.25, 0.75]),
        axis(AxisVar::Theta2, &[-0.25, 0.25, 0.75]),
        axis(AxisVar::Payload, &[0.0, 0.125, 0.25]),
    ])
);

fn rig(name: &str) -> Rig {
    model::load_rig(&cfg(name)).unwrap()
}

fn mat(m: &ctl::Mat) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

fn run_of(rig: &Rig, art: &Artifact, reference: &str, spec: &SimSpec) -> Run {
    run_and_tip(rig, art, reference, spec).0
}

fn run_and_tip(rig: &Rig, art: &Artifact, reference: &str, spec: &SimSpec) -> (Run, Vec<f64>) {
    let r = Reference::parse(reference, &ReferenceContext::from_artifact(art)).unwrap();
    let (run, summary) = simulate_to_run(rig, art, r, spec).unwrap();
    assert_eq!(summary.faults, 0, "the controller faulted");
    (run, summary.true_tip(0).collect())
}

/// Mean of the true tip angle minus the reference over t ≥ `from`.
fn tip_error(rig: &Rig, art: &Artifact, spec: &SimSpec, from: f64) -> f64 {
    let (run, tip) = run_and_tip(rig, art, "step:0.5@0.2", spec);
    let (t, r) = (run.time(), run.column("ref_tip1").unwrap());
    let idx: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= from).collect();
    idx.iter().map(|&k| tip[k] - r[k]).sum::<f64>() / idx.len() as f64
}

#[test]
fn linear_plant_matches_the_closed_loop_matrix_to_1e_9() {
    let art = h1();
    let pt = &art.points[0];
    let (n, cz) = (pt.a_d.rows, pt.k_z.cols);
    let c = art.joint_angle_measurement.len();
    let cc = mat(&pt.c_c);
    let k = ControllerMatrices {
        a_d: mat(&pt.a_d),
        b_d: mat(&pt.b_d),
        c_m: mat(&pt.c_m),
        c_p: cc.rows(0, c).into_owned(),
        k_est: mat(&pt.k_est),
        k_c: mat(&pt.k_c),
        k_z: mat(&pt.k_z),
    };
    let a_cl = closed_loop_matrix(&k.a_d, &k.b_d, &k.c_m, &k).unwrap();
    // A small deflected, moving start with an estimator that is off and a non-zero integrator,
    // small enough that no input saturates.
    let dx: Vec<f64> = (0..n).map(|i| 1e-3 * ((i as f64 * 1.7).sin())).collect();
    let dxh: Vec<f64> = (0..n).map(|i| 5e-4 * ((i as f64 * 0.9).cos())).collect();
    let z0 = vec![1e-3; cz];
    let steps = 600;
    let sim = simulate_linear(art, 0, &dx, &dxh, &z0, steps).unwrap();
    let mut s = DVector::from_iterator(2 * n + cz, dx.iter().chain(&dxh).chain(&z0).copied());
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for (kk, row) in sim.states.iter().enumerate() {
        for (i, v) in row.iter().enumerate() {
            worst = worst.max((v - s[i]).abs());
            scale = scale.max(s[i].abs());
        }
        if kk < steps {
            s = &a_cl * s;
        }
    }
    assert!(sim.u.iter().all(|u| u[0].abs() < 9.0), "an input saturated");
    // The state moved: the comparison is not between two zero vectors.
    assert!(
        scale > 1e-3
            && sim.states[steps]
                .iter()
                .zip(&sim.states[0])
                .any(|(a, b)| (a - b).abs() > 1e-5)
    );
    assert!(
        worst <= 1e-9,
        "simulated vs A_cl^k: max deviation {worst:e}"
    );
}

#[test]
fn integral_action_removes_the_error_under_a_constant_torque() {
    let rig = rig("rig1dof-horizontal.toml");
    // 2 N·m at the joint (≈ 0.6 V of the 10 V the controller has), from t = 0.5 s.
    let mut spec = SimSpec::new(10.0, 3);
    spec.disturbance = vec![2.0];
    spec.disturbance_at = 0.5;
    let e_with = tip_error(&rig, h1(), &spec, 8.0);
    let e_without = tip_error(&rig, h1_noint(), &spec, 8.0);
    eprintln!("torque: e_ss with integral {e_with:e}, without {e_without:e}");
    assert!(e_with.abs() < 1e-3, "with integral action e_ss = {e_with}");
    // Not asserted: that the design without integral action keeps an error here. On this rig it
    // does not (|e_ss| ≈ 4e-5 rad at 2 N·m; the stiff tacho loop and gear hold the joint torque),
    // which is reported as an open question. The payload-mismatch test below shows the contrast.
}

#[test]
fn integral_action_removes_the_error_under_a_payload_mismatch() {
    let rig = rig("rig1dof-vertical.toml");
    let nominal = rig.payload.max(0.1);
    let mut spec = SimSpec::new(10.0, 4);
    spec.controller_payload = Some(nominal);
    spec.plant_payload = Some(1.2 * nominal);
    let e_with = tip_error(&rig, v1(), &spec, 8.0);
    let e_without = tip_error(&rig, v1_noint(), &spec, 8.0);
    eprintln!("payload: e_ss with integral {e_with:e}, without {e_without:e}");
    assert!(e_with.abs() < 1e-3, "with integral action e_ss = {e_with}");
    assert!(
        e_without.abs() > 5.0 * e_with.abs().max(2e-4),
        "without integral action e_ss = {e_without}"
    );
}

#[test]
fn anti_windup_bounds_the_overshoot_after_a_long_saturation() {
    let rig = rig("rig1dof-horizontal.toml");
    // A torque beyond what the saturated motor can hold, for 2 s, then released.
    let run = |aw: bool| {
        let mut spec = SimSpec::new(6.0, 5);
        spec.disturbance = vec![-stall_torque(&rig, 10.0)];
        spec.disturbance_at = 1.0;
        spec.disturbance_until = 3.0;
        spec.anti_windup = aw;
        run_of(&rig, h1(), "step:0@0", &spec)
    };
    let overshoot = |r: &Run| {
        let (t, y) = (r.time(), r.column("pot1").unwrap());
        let u = r.column("u_u1").unwrap();
        let saturated = (0..t.len())
            .filter(|&k| t[k] > 1.0 && t[k] < 3.0 && u[k].abs() > 9.99)
            .count();
        let peak = (0..t.len())
            .filter(|&k| t[k] > 3.0)
            .map(|k| y[k])
            .fold(f64::NEG_INFINITY, f64::max);
        (saturated, peak)
    };
    let (sat_aw, peak_aw) = overshoot(&run(true));
    let (sat_no, peak_no) = overshoot(&run(false));
    eprintln!(
        "anti-windup: saturated {sat_aw}/{sat_no} samples, peak after release {peak_aw} vs {peak_no} rad"
    );
    assert!(
        sat_aw > 1000 && sat_no > 1000,
        "the input did not saturate for long"
    );
    assert!(
        peak_aw < 0.5 * peak_no,
        "anti-windup peak {peak_aw} rad vs {peak_no} rad without"
    );
}

/// The most torque the drive of joint 1 delivers at rest at the input `u` (V), by hand from the
/// motor's catalogue values: η N k_t times the current the amplifier gives, k_p u/R_a within the
/// supply and the current limit (36 N·m at 10 V before the drive had limits).
fn stall_torque(rig: &Rig, u: f64) -> f64 {
    let m = &rig.joints[0].motor;
    let volts = (m.amplifier_gain * u).min(m.supply_voltage);
    let amps = (volts / m.resistance).min(m.current_limit);
    m.gear_efficiency * m.gear_ratio * m.torque_constant * amps
}

fn tracks_with_more_modes(rig_name: &str, design: &str, art: &Artifact, reference: &str) {
    let base = rig(rig_name);
    let plant = base.with_modes(base.fidelity.modes_per_link + 1);
    let goals = Goals::read(&cfg(design)).unwrap();
    let grid = &art
        .axes
        .iter()
        .find(|a| a.var == ctl::AxisVar::Payload)
        .expect("a payload axis")
        .grid;
    // At the rig's nominal payload and at both ends of the schedule, the plant and the controller
    // agreeing on it (the online estimator starts there and has nothing to correct).
    for payload in [base.payload, grid[0], grid[grid.len() - 1]] {
        let mut spec = SimSpec::new(4.0, 9);
        spec.controller_payload = Some(payload);
        spec.plant_payload = Some(payload);
        let run = run_of(&plant, art, reference, &spec);
        let m = evaluate_with(&run, &gauge_noise(&base)).unwrap();
        let rows = check(&m, &goals);
        for r in &rows {
            eprintln!(
                "{rig_name} {payload} kg {} {} {:?} ≤ {} {}",
                r.goal, r.channel, r.value, r.bound, r.pass
            );
        }
        assert!(rows.len() >= 5, "{design}: goals missing");
        assert!(
            rows.iter().all(|r| r.pass),
            "{design} on {} modes at {payload} kg: {rows:#?}",
            plant.fidelity.modes_per_link
        );
    }
}

#[test]
fn default_1dof_horizontal_meets_its_goals_on_three_modes() {
    tracks_with_more_modes(
        "rig1dof-horizontal.toml",
        "design-1dof.toml",
        h1(),
        "r2r:0.5,0.55@0.5",
    );
}

/// The demanding design that shows when payload estimation pays (tests/payload.rs): scheduled
/// at the true payload it too meets its (tighter) goals over the schedule on 3 modes.
#[test]
fn fast_1dof_horizontal_meets_its_goals_on_three_modes() {
    tracks_with_more_modes(
        "rig1dof-horizontal.toml",
        "design-1dof-fast.toml",
        h1_fast(),
        "step:0.5@0.5",
    );
}

#[test]
fn default_1dof_vertical_meets_its_goals_on_three_modes() {
    tracks_with_more_modes(
        "rig1dof-vertical.toml",
        "design-1dof-vertical.toml",
        v1(),
        "r2r:0.5,0.55@0.5",
    );
}

#[test]
fn default_2dof_horizontal_meets_its_goals_on_three_modes() {
    tracks_with_more_modes(
        "rig2dof-horizontal.toml",
        "design-2dof.toml",
        h2(),
        "r2r:0.5,0.73@0.5|r2r:0.5,0.73@0.5",
    );
}

#[test]
fn default_2dof_vertical_meets_its_goals_on_three_modes() {
    tracks_with_more_modes(
        "rig2dof-vertical.toml",
        "design-2dof-vertical.toml",
        v2(),
        "r2r:0.5,0.73@0.5|r2r:0.5,0.73@0.5",
    );
}

fn csv_bytes(seed: u64) -> Vec<u8> {
    let rig = rig("rig1dof-horizontal.toml");
    let art = h1();
    let r = Reference::parse("step:0.5@0.1", &ReferenceContext::from_artifact(art)).unwrap();
    let mut w = RunWriter::new(Vec::new(), RunSchema::from_artifact(art)).unwrap();
    simulate(&rig, art, r, &SimSpec::new(0.5, seed), &mut w).unwrap();
    w.into_inner().unwrap()
}

#[test]
fn same_seed_same_bytes_other_seed_differs() {
    let a = csv_bytes(11);
    assert_eq!(a, csv_bytes(11));
    assert_ne!(a, csv_bytes(12));
    assert!(a.len() > 10_000);
}

fn design_cli(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_design"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn simulate_refuses_bad_input_with_exit_2() {
    let dir = std::env::temp_dir().join(format!("flexarm-sim-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let c1 = dir.join("ctl1.bin");
    let c2 = dir.join("ctl2.bin");
    ctl::save(&c1, h1()).unwrap();
    ctl::save(&c2, h2()).unwrap();
    let out = dir.join("run.csv");
    let rig1 = cfg("rig1dof-horizontal.toml");
    let (r1, c1s, o) = (
        rig1.to_str().unwrap(),
        c1.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    for (reference, needle) in [
        ("stp:0.5", "stp"),
        ("step:abc", "abc"),
        ("step:0.5|step:0.5", "joint"),
    ] {
        let (code, err) = design_cli(&[
            "simulate",
            r1,
            "--controller",
            c1s,
            "--reference",
            reference,
            "--duration",
            "0.1",
            "-o",
            o,
        ]);
        assert_eq!(code, 2, "{reference}: {err}");
        assert!(
            err.contains(needle),
            "{reference}: message {err:?} does not name {needle:?}"
        );
    }
    let (code, err) = design_cli(&[
        "simulate",
        r1,
        "--controller",
        c2.to_str().unwrap(),
        "--duration",
        "0.1",
        "-o",
        o,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("does not fit the rig"), "{err}");
    let (code, err) = design_cli(&[
        "simulate",
        r1,
        "--controller",
        c1s,
        "--duration=-1",
        "-o",
        o,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("duration"), "{err}");
    let good = design_cli(&[
        "simulate",
        r1,
        "--controller",
        c1s,
        "--duration",
        "0.1",
        "-o",
        o,
    ]);
    assert_eq!(good.0, 0, "{}", good.1);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn controller_payload_fixes_the_scheduled_payload_and_refuses_values_off_the_axis() {
    let dir = std::env::temp_dir().join(format!("flexarm-sim-fix-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let c1 = dir.join("ctl1.bin");
    ctl::save(&c1, h1()).unwrap();
    let out = dir.join("run.csv");
    let (lo, hi) = h1().payload_range().unwrap();
    let fixed = 0.5 * (lo + hi);
    let rig1 = cfg("rig1dof-horizontal.toml");
    let args = |payload: &str| {
        vec![
            "simulate".to_string(),
            rig1.display().to_string(),
            "--controller".into(),
            c1.display().to_string(),
            "--reference".into(),
            "step:0.5@0.1".into(),
            "--duration".into(),
            "1.5".into(),
            "--plant-payload".into(),
            hi.to_string(),
            format!("--controller-payload={payload}"),
            "-o".into(),
            out.display().to_string(),
        ]
    };
    let run_with = |payload: &str| {
        let a = args(payload);
        design_cli(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };

    let (code, err) = run_with(&fixed.to_string());
    assert_eq!(code, 0, "{err}");
    let run = Run::read(&out).unwrap();
    let sched = run
        .column("sched_payload")
        .expect("a scheduled payload column");
    assert!(sched.iter().all(|&p| p == fixed), "the override held");
    // The estimator keeps fitting behind the override: it moves off the nominal towards the
    // heavier plant.
    let est = run.column("payload_est").unwrap();
    assert!(
        est.last().unwrap() > &(fixed + 0.01),
        "estimate {:?}",
        est.last()
    );

    for bad in ["NaN", "-0.1", &(hi + 0.1).to_string()] {
        let (code, err) = run_with(bad);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains("--controller-payload"), "{bad}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The simulation reports the drive's limits. The anti-windup scenario (the
/// stall torque against the joint for 2 s) holds the drive in its limits; the standard move of
/// the shipped 1DOF design stays inside them.
#[test]
fn simulation_reports_the_samples_in_the_drive_limits_and_the_peaks() {
    let rig = rig("rig1dof-horizontal.toml");
    let m = &rig.joints[0].motor;
    let mut spec = SimSpec::new(4.0, 5);
    spec.disturbance = vec![-stall_torque(&rig, 10.0)];
    spec.disturbance_at = 1.0;
    spec.disturbance_until = 3.0;
    let r = Reference::parse("step:0@0", &ReferenceContext::from_artifact(h1())).unwrap();
    let (_, s) = simulate_to_run(&rig, h1(), r, &spec).unwrap();
    let d = &s.drive[0];
    assert_eq!(d.samples, s.samples as u64);
    // Held at the limit for most of the 2 s (1 kHz).
    assert!(d.current_limited > 1000, "{d:?}");
    assert!(d.current_limited <= d.samples && d.voltage_limited <= d.samples);
    assert_eq!(d.peak_current, m.current_limit);
    assert!(d.peak_voltage <= m.supply_voltage, "{d:?}");
    assert_eq!(
        d.peak_power,
        m.current_limit * m.current_limit * m.resistance
    );
    let report = design::cmd::simulate::drive_report(&s.drive, s.samples);
    assert!(
        report.starts_with(&format!(
            "joint 1: {} sample(s) in the voltage limit, {} in the current limit",
            d.voltage_limited, d.current_limited
        )),
        "{report}"
    );

    let r = Reference::parse("r2r:0.5,0.55@0.5", &ReferenceContext::from_artifact(h1())).unwrap();
    let (_, s) = simulate_to_run(&rig, h1(), r, &SimSpec::new(2.0, 5)).unwrap();
    let d = &s.drive[0];
    assert!(!d.limited(), "{d:?}");
    assert!(
        d.peak_current > 0.0 && d.peak_current < m.current_limit,
        "{d:?}"
    );
}
