//! Run files: writer → reader round trip, malformed files, metrics of whole runs.

#[path = "eval_support.rs"]
mod support;

use design::eval::evaluate;
use design::run::{Role, Run, RunError, RunRow, RunSchema, RunWriter};
use support::{Synth, csv_with, schema_1dof};

/// A deterministic generator of awkward floats (tiny, huge, negative, many digits).
fn awkward(k: u64) -> f64 {
    let mut x = k.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    x ^= x >> 29;
    let mant = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
    mant * 10f64.powi((x % 40) as i32 - 20)
}

#[test]
fn round_trip_is_exact() {
    let schema = schema_1dof();
    let mut w = RunWriter::new(Vec::new(), schema.clone()).unwrap();
    let mut k = 0;
    let mut rows = Vec::new();
    for i in 0..200 {
        let mut v = |n: usize| -> Vec<f64> {
            (0..n)
                .map(|_| {
                    k += 1;
                    awkward(k)
                })
                .collect()
        };
        let row = (
            i as f64 * 0.002 + 1e-7,
            v(1),
            v(3),
            v(1),
            v(2),
            v(2),
            v(1),
            v(2),
        );
        rows.push(row.clone());
        w.write_row(&RunRow {
            t: row.0,
            refs: &row.1,
            unshaped: &[],
            y: &row.2,
            u: &row.3,
            xhat: &row.4,
            yc: &row.5,
            truth: &[],
            sched: &row.6,
            fault: i * 7,
            payload_est: row.7[0],
            payload_conf: row.7[1],
        })
        .unwrap();
    }
    let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
    let run = Run::parse(&text, "rt.csv").unwrap();
    assert_eq!(run.schema, schema);
    assert_eq!(run.len(), 200);
    let names: Vec<_> = run.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "t",
            "ref_theta1",
            "pot1",
            "tacho1",
            "sg1",
            "u_motor1",
            "xhat_theta_b1",
            "xhat_q1",
            "yc_tip1",
            "yc_tipv1",
            "sched_payload",
            "fault",
            "payload_est",
            "payload_conf"
        ]
    );
    for (i, r) in rows.iter().enumerate() {
        let flat: Vec<f64> = std::iter::once(r.0)
            .chain(
                r.1.iter()
                    .chain(&r.2)
                    .chain(&r.3)
                    .chain(&r.4)
                    .chain(&r.5)
                    .chain(&r.6)
                    .copied(),
            )
            .chain([(i * 7) as f64, r.7[0], r.7[1]])
            .collect();
        let read: Vec<f64> = run.data.iter().map(|c| c[i]).collect();
        // Bit for bit.
        assert_eq!(
            flat.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            read.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
    assert_eq!(run.by_role(Role::Input(0)).unwrap().0.unit, "V");
    // Writing the same rows again gives the same bytes.
    assert_eq!(text, String::from_utf8(rewrite(&run)).unwrap());
}

fn rewrite(run: &Run) -> Vec<u8> {
    let mut w = RunWriter::new(Vec::new(), run.schema.clone()).unwrap();
    for k in 0..run.len() {
        let v: Vec<f64> = run.data.iter().map(|c| c[k]).collect();
        w.write_row(&RunRow {
            t: v[0],
            refs: &v[1..2],
            unshaped: &[],
            y: &v[2..5],
            u: &v[5..6],
            xhat: &v[6..8],
            yc: &v[8..10],
            truth: &[],
            sched: &v[10..11],
            fault: v[11] as u32,
            payload_est: v[12],
            payload_conf: v[13],
        })
        .unwrap();
    }
    w.into_inner().unwrap()
}

#[test]
fn writer_rejects_a_row_of_the_wrong_shape() {
    let mut w = RunWriter::new(Vec::new(), schema_1dof()).unwrap();
    let e = w
        .write_row(&RunRow {
            t: 0.0,
            refs: &[0.0],
            unshaped: &[],
            y: &[0.0, 0.0],
            u: &[0.0],
            xhat: &[0.0, 0.0],
            yc: &[0.0, 0.0],
            truth: &[],
            sched: &[0.0],
            fault: 0,
            payload_est: 0.0,
            payload_conf: 0.0,
        })
        .unwrap_err();
    assert!(
        matches!(
            e,
            RunError::RowShape {
                group: "measurements",
                found: 2,
                expected: 3
            }
        ),
        "{e}"
    );
}

const HEADER: &str = "t [s],ref_theta1 [rad],pot1 [rad],u_motor1 [V],yc_tip1 [rad],fault [1],payload_est [kg],payload_conf [1]";

fn err(text: &str) -> String {
    Run::parse(text, "bad.csv").unwrap_err().to_string()
}

#[test]
fn malformed_files_name_line_and_column() {
    let ok = format!("{HEADER}\n0,0.5,0,1,0,0,0,1\n0.01,0.5,0,1,0,0,0,1\n");
    assert_eq!(Run::parse(&ok, "ok.csv").unwrap().len(), 2);

    let missing = ok.replace(",fault [1]", "").replace(",0,0,1\n", ",0,1\n");
    assert_eq!(err(&missing), "bad.csv: missing column `fault`");
    let no_ref = "t [s],fault [1],payload_est [kg],payload_conf [1]\n0,0,0,1\n";
    assert!(
        err(no_ref).contains("missing column `ref_<joint>`"),
        "{}",
        err(no_ref)
    );

    let nan = format!("{HEADER}\n0,0.5,0,1,0,0,0,1\n0.01,0.5,abc,1,0,0,0,1\n");
    assert_eq!(
        err(&nan),
        "bad.csv: line 3, column 3 (`pot1`): `abc` is not a number"
    );
    let empty_cell = format!("{HEADER}\n0,0.5,,1,0,0,0,1\n");
    assert_eq!(
        err(&empty_cell),
        "bad.csv: line 2, column 3 (`pot1`): `` is not a number"
    );

    let ragged = format!("{HEADER}\n0,0.5,0,1,0,0,0,1\n0.01,0.5,0,1,0,0,0\n");
    assert_eq!(err(&ragged), "bad.csv: line 3: 7 cells, the header has 8");

    let header = HEADER.replace("pot1 [rad]", "pot1");
    assert_eq!(
        err(&format!("{header}\n")),
        "bad.csv: line 1, column 3: header cell `pot1` is not of the form `name [unit]`"
    );
    let dup = HEADER.replace("pot1 [rad]", "u_motor1 [V]");
    assert!(
        err(&dup).contains("duplicate column `u_motor1`"),
        "{}",
        err(&dup)
    );
    let unit = HEADER.replace("t [s]", "t [ms]");
    assert!(
        err(&unit).contains("column `t` has unit `ms`, expected `s`"),
        "{}",
        err(&unit)
    );
    let back = format!("{HEADER}\n0,0.5,0,1,0,0,0,1\n0,0.5,0,1,0,0,0,1\n");
    assert!(
        err(&back).contains("line 3: time 0 s does not increase"),
        "{}",
        err(&back)
    );
    assert_eq!(
        err("\n\n"),
        "bad.csv: empty file, expected a header row of `name [unit]` columns"
    );
    // Comments and blank lines are skipped but counted.
    let commented = format!("# rig: test\n{HEADER}\n\n0,0.5,x,1,0,0,0,1\n");
    assert!(
        err(&commented).starts_with("bad.csv: line 4, column 3"),
        "{}",
        err(&commented)
    );
}

#[test]
fn metrics_of_a_first_order_run() {
    // tip = A(1 − e^{−t/τ}): ∫(r − y)² = A²τ/2 (1 − e^{−2T/τ}); u = 5 e^{−t} cos 3t.
    let (n, dt, a, tau) = (2001, 1e-3, 0.5, 0.2);
    let csv = csv_with(
        n,
        dt,
        a,
        |t| a * (1.0 - (-t / tau).exp()),
        |_| 0.0,
        |t| 5.0 * (-t).exp() * (3.0 * t).cos(),
    );
    let m = evaluate(&Run::parse(&csv, "fo.csv").unwrap()).unwrap();
    let big_t = (n - 1) as f64 * dt;
    let rms = (a * a * tau / 2.0 * (1.0 - (-2.0 * big_t / tau).exp()) / big_t).sqrt();
    let j = &m.joints[0];
    assert_eq!((j.joint.as_str(), j.tip.as_str()), ("theta1", "yc_tip1"));
    // Left Riemann sum: relative error ≈ dt/τ.
    assert!(
        (j.rms_tip_error_rad - rms).abs() / rms < dt / tau,
        "{} vs {rms}",
        j.rms_tip_error_rad
    );
    let s = j.steps[0];
    assert!((s.settling_time.unwrap() - tau * 50f64.ln()).abs() < 1e-5);
    // ∫ 25 e^{−2t} cos² 3t dt = 12.5[(1 − e^{−2T})/2 + (e^{−2T}(6 sin 6T − 2 cos 6T) + 2)/40].
    let e2 = (-2.0 * big_t).exp();
    let effort = 12.5
        * ((1.0 - e2) / 2.0
            + (e2 * (6.0 * (6.0 * big_t).sin() - 2.0 * (6.0 * big_t).cos()) + 2.0) / 40.0);
    let u = &m.inputs[0];
    assert!(
        (u.effort_v2s - effort).abs() < 0.5 * dt * 25.0 + 1e-3,
        "{} vs {effort}",
        u.effort_v2s
    );
    assert_eq!(u.peak_abs_v, 5.0);
    assert_eq!(m.strains[0].rms, Some(0.0));
}

#[test]
fn residual_strain_ignores_static_bending_and_decays() {
    let base = Synth::default();
    let biased = Synth {
        strain_bias: 3e-3,
        ..Synth::default()
    };
    let m0 = evaluate(&Run::parse(&base.csv(), "a.csv").unwrap()).unwrap();
    let m1 = evaluate(&Run::parse(&biased.csv(), "b.csv").unwrap()).unwrap();
    let (s0, s1) = (&m0.strains[0], &m1.strains[0]);
    assert_eq!(s0.name, "sg1");
    let from = s0.from_s.unwrap();
    let settle = m0.joints[0].steps[0].settling_time.unwrap();
    assert!((from - settle).abs() < 1e-12);
    assert!((s0.rms.unwrap() - s1.rms.unwrap()).abs() < 1e-12);
    assert!((s0.peak.unwrap() - s1.peak.unwrap()).abs() < 1e-12);
    // Below the envelope at the window start, above zero: the vibration is still there.
    let env = base.strain_amp * (-from).exp();
    assert!(
        s0.peak.unwrap() <= 1.01 * env && s0.peak.unwrap() > 0.3 * env,
        "{s0:?} env {env}"
    );
    assert!(s0.rms.unwrap() < s0.peak.unwrap());
    // Not settled → residual vibration undefined.
    let slow = Synth {
        zeta: 0.02,
        n: 1000,
        ..Synth::default()
    };
    let m = evaluate(&Run::parse(&slow.csv(), "slow.csv").unwrap()).unwrap();
    assert_eq!((m.strains[0].from_s, m.strains[0].rms), (None, None));
}

#[test]
fn a_joint_without_tip_angle_is_an_error() {
    let schema = RunSchema {
        controlled: vec![],
        ..schema_1dof()
    };
    let mut w = RunWriter::new(Vec::new(), schema).unwrap();
    for k in 0..5 {
        w.write_row(&RunRow {
            t: k as f64,
            refs: &[1.0],
            unshaped: &[],
            y: &[0.0; 3],
            u: &[0.0],
            xhat: &[0.0; 2],
            yc: &[],
            truth: &[],
            sched: &[0.0],
            fault: 0,
            payload_est: 0.0,
            payload_conf: 0.0,
        })
        .unwrap();
    }
    let run = Run::parse(
        &String::from_utf8(w.into_inner().unwrap()).unwrap(),
        "x.csv",
    )
    .unwrap();
    let e = evaluate(&run).unwrap_err().to_string();
    assert!(
        e.contains("x.csv: missing column: joint 0 (`theta1`) has no tip angle"),
        "{e}"
    );
}

#[test]
fn two_joints_are_evaluated_separately_and_vibration_waits_for_the_slower() {
    let sig = support::sig;
    let schema = RunSchema {
        joints: vec!["theta1".into(), "theta2".into()],
        measurements: vec![
            sig("pot1", "rad"),
            sig("pot2", "rad"),
            sig("sg1", "1"),
            sig("sg2", "1"),
        ],
        inputs: vec![sig("motor1", "V"), sig("motor2", "V")],
        states: vec![],
        controlled: vec![
            sig("tip1", "rad"),
            sig("tip2", "rad"),
            sig("tipv1", "rad/s"),
            sig("tipv2", "rad/s"),
        ],
        sched: vec![sig("theta_b2", "rad")],
        unshaped: vec![],
        truth: vec![],
    };
    let (tau1, tau2, dt) = (0.1, 0.3, 1e-3);
    let mut w = RunWriter::new(Vec::new(), schema).unwrap();
    for k in 0..3000 {
        let t = k as f64 * dt;
        let (y1, y2) = (
            0.5 * (1.0 - (-t / tau1).exp()),
            -0.3 * (1.0 - (-t / tau2).exp()),
        );
        let s = 1e-4 * (-t).exp() * (30.0 * t).sin();
        w.write_row(&RunRow {
            t,
            refs: &[0.5, -0.3],
            unshaped: &[],
            y: &[y1, y2, s, 2.0 * s],
            u: &[1.0, -2.0 * (-t).exp()],
            xhat: &[],
            yc: &[y1, y2, 0.0, 0.0],
            truth: &[],
            sched: &[y2],
            fault: 0,
            payload_est: 0.0,
            payload_conf: 0.0,
        })
        .unwrap();
    }
    let run = Run::parse(
        &String::from_utf8(w.into_inner().unwrap()).unwrap(),
        "2dof.csv",
    )
    .unwrap();
    let m = evaluate(&run).unwrap();
    let ts: Vec<f64> = m
        .joints
        .iter()
        .map(|j| j.steps[0].settling_time.unwrap())
        .collect();
    assert!(
        (ts[0] - tau1 * 50f64.ln()).abs() < 1e-5 && (ts[1] - tau2 * 50f64.ln()).abs() < 1e-5,
        "{ts:?}"
    );
    assert_eq!(
        (m.joints[1].tip.as_str(), m.joints[1].steps[0].r_final),
        ("yc_tip2", -0.3)
    );
    assert!((m.joints[1].steps[0].rise_time.unwrap() - tau2 * 9f64.ln()).abs() < 1e-5);
    for s in &m.strains {
        assert!((s.from_s.unwrap() - ts[1]).abs() < 1e-12, "{s:?}");
    }
    // The second gauge reads twice the first: twice the residual vibration.
    let (a, b) = (m.strains[0].rms.unwrap(), m.strains[1].rms.unwrap());
    assert!((b - 2.0 * a).abs() < 1e-12 * b, "{a} {b}");
    assert_eq!(
        m.inputs.iter().map(|u| u.peak_abs_v).collect::<Vec<_>>(),
        [1.0, 2.0]
    );
    assert!((m.inputs[0].effort_v2s - 2.999).abs() < 1e-9);
}
