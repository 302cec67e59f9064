//! Tracking of planned moves, regulation of held joints, residual strain over the gauge's noise:
//! synthetic runs whose metrics are known in closed form (docs/evaluation.md).

use ctl::Signal;
use design::eval::{Goals, TipSource, check, evaluate, evaluate_with};
use design::run::{Run, RunRow, RunSchema, RunWriter};

const DT: f64 = 1e-3;
/// The planned move: from 0 at T0 to A at T0 + T, at constant rate A/T.
const T0: f64 = 0.5;
const T: f64 = 0.5;
const A: f64 = 0.5;

fn sig(n: &str, u: &str) -> Signal {
    Signal {
        name: n.into(),
        unit: u.into(),
    }
}

fn ramp(t: f64) -> f64 {
    (A / T * (t - T0)).clamp(0.0, A)
}

/// One synthetic sample of every joint: (reference, unshaped reference, estimated tip, true
/// tip), and the strain of the one gauge.
struct Sample {
    r: Vec<f64>,
    unshaped: Option<Vec<f64>>,
    estimate: Vec<f64>,
    truth: Option<Vec<f64>>,
    strain: f64,
}

/// A run of `n` samples; the schema carries the unshaped reference and the truth when the
/// first sample has them.
fn run_of(n: usize, sample: impl Fn(f64) -> Sample) -> Run {
    let first = sample(0.0);
    let nj = first.r.len();
    let names: Vec<String> = (1..=nj).map(|j| format!("tip{j}")).collect();
    let mut controlled: Vec<Signal> = names.iter().map(|j| sig(j, "rad")).collect();
    controlled.extend(names.iter().map(|j| sig(&format!("d{j}"), "rad/s")));
    let schema = RunSchema {
        joints: names.clone(),
        measurements: vec![sig("sg1_1", "ustrain")],
        inputs: names.iter().map(|j| sig(&format!("m{j}"), "V")).collect(),
        states: vec![],
        controlled,
        sched: vec![],
        unshaped: match first.unshaped {
            Some(_) => names.clone(),
            None => vec![],
        },
        truth: match first.truth {
            Some(_) => names.iter().map(|j| sig(j, "rad")).collect(),
            None => vec![],
        },
    };
    let mut w = RunWriter::new(Vec::new(), schema).unwrap();
    for k in 0..n {
        let t = k as f64 * DT;
        let s = sample(t);
        let mut yc = s.estimate.clone();
        yc.extend(vec![0.0; nj]);
        w.write_row(&RunRow {
            t,
            refs: &s.r,
            unshaped: s.unshaped.as_deref().unwrap_or(&[]),
            y: &[s.strain],
            u: &vec![0.0; nj],
            xhat: &[],
            yc: &yc,
            truth: s.truth.as_deref().unwrap_or(&[]),
            sched: &[],
            fault: 0,
            payload_est: 0.0,
            payload_conf: 0.0,
        })
        .unwrap();
    }
    Run::parse(
        &String::from_utf8(w.into_inner().unwrap()).unwrap(),
        "synthetic.csv",
    )
    .unwrap()
}

/// A true tip that lags the planned ramp by `d`: y(t) = r(t − d). The estimate follows the
/// reference exactly, so a metric taken from it would be 0.
///
/// During the move the error is v·τ for τ < d, then v·d (v = A/T): peak v·d, RMS
/// v·d·√(1 − 2d/(3T)); at the arrival the tip is v·d short; it enters ±1 % of A when
/// r(t − d) = 0.99·A, at d − 0.01·T after the arrival.
#[test]
fn a_tip_that_lags_the_planned_move_by_a_delay() {
    let d = 0.05;
    let v = A / T;
    let run = run_of(3000, |t| Sample {
        r: vec![ramp(t)],
        unshaped: None,
        estimate: vec![ramp(t)],
        truth: Some(vec![ramp(t - d)]),
        strain: 0.0,
    });
    let m = evaluate(&run).unwrap();
    let j = &m.joints[0];
    assert_eq!(
        (j.tip.as_str(), j.tip_source),
        ("true_tip1", TipSource::True)
    );
    assert!(j.hold.is_none());
    assert_eq!(j.moves.len(), 1, "{:?}", j.moves);
    let mv = j.moves[0].tracking;
    let (t_move, t_arrival) = (j.moves[0].t_move, j.moves[0].t_arrival);
    assert!((t_move - T0).abs() < 1e-12 && (t_arrival - (T0 + T)).abs() < 1e-12);
    assert!((mv.peak_tracking_error_rad - v * d).abs() < 1e-12, "{mv:?}");
    // The left-rectangle sum over the first d of the move is off by O(DT/d) of that part, which
    // is d/(3T) of the whole: 1e-3 relative bounds it.
    let rms = v * d * (1.0 - 2.0 * d / (3.0 * T)).sqrt();
    assert!(
        (mv.rms_tracking_error_rad - rms).abs() < 1e-3 * rms,
        "{} vs {rms}",
        mv.rms_tracking_error_rad
    );
    assert!((mv.arrival_error_rad - v * d).abs() < 1e-12, "{mv:?}");
    assert_eq!(mv.overshoot_pct, 0.0);
    let settle = mv.settle_1pct_after_arrival_s.unwrap();
    assert!((settle - (d - 0.01 * T)).abs() < 1e-9, "{settle}");
}

/// A true tip that follows the move exactly and then swings past the target by a·sin(π τ/w)
/// over τ ∈ [0, w] after the arrival: overshoot 100·a/A %, and it stays inside ±1 % of A from
/// the falling crossing of a·sin = 0.01·A on: τ = w·(1 − asin(0.01·A/a)/π).
#[test]
fn a_known_overshoot_after_the_arrival() {
    let (a, w) = (0.025, 0.4);
    let ta = T0 + T;
    let bump = |t: f64| {
        if (ta..=ta + w).contains(&t) {
            a * (std::f64::consts::PI * (t - ta) / w).sin()
        } else {
            0.0
        }
    };
    let run = run_of(3000, |t| Sample {
        r: vec![ramp(t)],
        unshaped: None,
        estimate: vec![0.0],
        truth: Some(vec![ramp(t) + bump(t)]),
        strain: 0.0,
    });
    let m = evaluate(&run).unwrap();
    let mv = m.joints[0].moves[0].tracking;
    assert!((mv.overshoot_pct - 100.0 * a / A).abs() < 1e-6, "{mv:?}");
    assert!(mv.peak_tracking_error_rad < 1e-12 && mv.arrival_error_rad < 1e-12);
    let tau = w * (1.0 - (0.01 * A / a).asin() / std::f64::consts::PI);
    let settle = mv.settle_1pct_after_arrival_s.unwrap();
    // Linear interpolation of a sine between samples: error ≤ DT²·a·(π/w)²/8.
    assert!((settle - tau).abs() < 1e-6, "{settle} vs {tau}");
    // The goal table takes the worst move, and compares with the bound.
    let g = Goals::parse(
        "[goals]\novershoot_pct = 5.1\nsettle_1pct_after_arrival_s = 0.3\n",
        "d.toml",
    )
    .unwrap();
    let rows = check(&m, &g);
    assert_eq!(rows.len(), 2);
    assert!(rows[0].pass && rows[0].goal == "overshoot_pct");
    assert!(!rows[1].pass && rows[1].goal == "settle_1pct_after_arrival_s");
}

/// Joint 2 is told to hold (its reference is constant, the tip starts 0.1 mrad off it as an
/// estimate does) while joint 1 moves; its tip swings by e·sin²(π (t − T0)/T) during the move:
/// excursion e from the move's start. It is never judged as a step: before, this run gave the
/// held joint an "overshoot" of e over the 0.1 mrad offset, ≈ 3000 %, and no settling time.
#[test]
fn a_held_joint_is_judged_on_its_excursion_never_as_a_step() {
    let e = 3e-3;
    let hold = 0.2;
    let swing = |t: f64| {
        if (T0..=T0 + T).contains(&t) {
            e * (std::f64::consts::PI * (t - T0) / T).sin().powi(2)
        } else {
            0.0
        }
    };
    let run = run_of(3000, |t| Sample {
        r: vec![ramp(t), hold],
        unshaped: None,
        estimate: vec![ramp(t), hold + 1e-4 + swing(t)],
        truth: None,
        strain: 0.0,
    });
    let m = evaluate(&run).unwrap();
    let held = &m.joints[1];
    assert_eq!(held.tip_source, TipSource::Estimate);
    assert!(held.steps.is_empty() && held.moves.is_empty() && held.worst.is_none());
    let h = held.hold.unwrap();
    assert!((h.from_s - T0).abs() < 1e-12, "{h:?}");
    assert!((h.excursion_rad - e).abs() < 1e-12, "{h:?}");
    assert!(m.joints[0].hold.is_none() && m.joints[0].moves.len() == 1);

    let g = |bound: f64| {
        Goals::parse(
            &format!(
                "[goals]\novershoot_pct = 1.0\nsettling_time_s = 5.0\nrise_time_s = 5.0\nhold_excursion_rad = {bound}\n"
            ),
            "d.toml",
        )
        .unwrap()
    };
    let rows = check(&m, &g(3.1e-3));
    // The moving joint gets the move and step rows, the held one only its excursion.
    let of = |ch: &str| rows.iter().filter(|r| r.channel == ch).count();
    assert_eq!((of("tip1"), of("tip2")), (3, 1), "{rows:#?}");
    let hold_row = rows.iter().find(|r| r.channel == "tip2").unwrap();
    assert_eq!(hold_row.goal, "hold_excursion_rad");
    assert!(rows.iter().all(|r| r.pass), "{rows:#?}");
    assert!(check(&m, &g(2.9e-3)).iter().any(|r| !r.pass));
}

/// `step:` as the controller saw it (the shaper's ramp at 2 rad/s) and as it was asked for:
/// the steps are measured against the unshaped step and the run says the limits shaped it.
#[test]
fn a_step_is_measured_against_the_unshaped_step() {
    let rate = 2.0;
    let shaped = |t: f64| (rate * (t - T0)).clamp(0.0, A);
    let step = |t: f64| if t >= T0 { A } else { 0.0 };
    let run = run_of(3000, |t| Sample {
        r: vec![shaped(t)],
        unshaped: Some(vec![step(t)]),
        estimate: vec![shaped(t)],
        truth: None,
        strain: 0.0,
    });
    let m = evaluate(&run).unwrap();
    let j = &m.joints[0];
    assert_eq!(j.step_reference, "unshaped_tip1");
    assert!(
        j.shaped && (j.shaped_by_rad.unwrap() - A).abs() < 1e-12,
        "{j:?}"
    );
    let s = j.steps[0];
    // The step is at T0 (the first sample of the new value); the tip, the ramp itself, rises
    // from 10 % to 90 % in 0.8·A/rate and enters ±2 % at 0.98·A/rate.
    assert!((s.t_step - T0).abs() < 1e-12, "{s:?}");
    assert!(
        (s.rise_time.unwrap() - 0.8 * A / rate).abs() < 1e-9,
        "{s:?}"
    );
    assert!(
        (s.settling_time.unwrap() - 0.98 * A / rate).abs() < 1e-9,
        "{s:?}"
    );
    // The planned move is the ramp: followed exactly.
    assert!(j.moves[0].tracking.peak_tracking_error_rad < 1e-12);

    // Without the unshaped column the steps are measured against the logged reference.
    let plain = run_of(3000, |t| Sample {
        r: vec![shaped(t)],
        unshaped: None,
        estimate: vec![shaped(t)],
        truth: None,
        strain: 0.0,
    });
    let p = evaluate(&plain).unwrap();
    assert_eq!(p.joints[0].step_reference, "ref_tip1");
    assert!(!p.joints[0].shaped && p.joints[0].shaped_by_rad.is_none());
}

/// After the planned arrival the gauge reads b·sin(2π·10 t) on a bias (whole periods to the
/// end of the run), and garbage during the move: RMS b/√2 from the arrival on, over σ.
#[test]
fn residual_strain_after_arrival_over_the_gauge_noise() {
    let (b, sigma, bias) = (0.9, 0.5, 30.0);
    let ta = T0 + T;
    let run = run_of(3000, |t| Sample {
        r: vec![ramp(t)],
        unshaped: None,
        estimate: vec![ramp(t)],
        truth: None,
        strain: if t < ta {
            1e3 * (t * 77.0).sin()
        } else {
            bias + b * (2.0 * std::f64::consts::PI * 10.0 * t).sin()
        },
    });
    let m = evaluate_with(&run, &[("sg1_1".into(), sigma)]).unwrap();
    let s = &m.strains[0];
    assert!(
        (s.after_arrival_from_s.unwrap() - ta).abs() < 1e-12,
        "{s:?}"
    );
    let rms = b / 2f64.sqrt();
    assert!((s.after_arrival_rms.unwrap() - rms).abs() < 1e-9, "{s:?}");
    assert!(
        (s.residual_sigma.unwrap() - rms / sigma).abs() < 1e-9,
        "{s:?}"
    );
    let g = Goals::parse("[goals]\nresidual_strain_sigma = 1.3\n", "d.toml").unwrap();
    let rows = check(&m, &g);
    assert!(rows.len() == 1 && rows[0].pass, "{rows:?}");

    // Without the rig's σ the goal is undefined and fails, saying why.
    let bare = evaluate(&run).unwrap();
    let rows = check(&bare, &g);
    assert!(!rows[0].pass && rows[0].value.is_none() && rows[0].note.contains("--rig"));
}

#[test]
fn every_goal_name_parses_and_an_unknown_one_is_refused_by_name() {
    for name in design::eval::GOAL_NAMES {
        let g = Goals::parse(&format!("[goals]\n{name} = 1.0\n"), "d.toml").unwrap();
        assert_eq!(g.entries(), vec![(name, 1.0)]);
    }
    let e = Goals::parse("[goals]\npeak_tracking_eror_rad = 0.01\n", "d.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("d.toml") && e.contains("peak_tracking_eror_rad"),
        "{e}"
    );
}

/// A constant reference is a hold when the run carries the unshaped reference (a simulated run
/// starts its reference at the measured joint, so only the tip's static sag separates them:
/// 51 mrad for the vertical 2DOF shoulder), or when it is within 0.1 rad of the tip's start;
/// farther, in a run without it, it is a step from the tip's start.
#[test]
fn a_constant_reference_is_a_hold_unless_it_is_a_step_from_the_start() {
    let held = |offset: f64, unshaped: bool| {
        let run = run_of(500, |t| Sample {
            r: vec![0.3],
            unshaped: unshaped.then(|| vec![0.3]),
            estimate: vec![0.3 - offset * (-t / 0.05).exp()],
            truth: None,
            strain: 0.0,
        });
        evaluate(&run).unwrap().joints[0].hold.is_some()
    };
    assert!(held(0.0, false) && held(0.09, false) && held(0.2, true));
    assert!(!held(0.11, false));
}

/// The tip starts 50 mrad below a reference that holds, then moves by 0.2 rad: without the
/// unshaped reference the first plateau counts as a move from the tip's start (50 mrad is ≥ 20 %
/// of the later change, as a step at t = 0 of a synthetic run); a simulated run starts its
/// reference at the measured joint, so there it is where the arm stood, and only the move counts.
#[test]
fn a_simulated_run_s_first_plateau_is_not_a_move() {
    let moves = |unshaped: bool| {
        let r = |t: f64| 0.3 + (0.2 / T * (t - T0)).clamp(0.0, 0.2);
        let run = run_of(2000, |t| Sample {
            r: vec![r(t)],
            unshaped: unshaped.then(|| vec![r(t)]),
            estimate: vec![r(t) - 0.05],
            truth: None,
            strain: 0.0,
        });
        evaluate(&run).unwrap().joints[0].moves.len()
    };
    assert_eq!((moves(false), moves(true)), (2, 1));
}
