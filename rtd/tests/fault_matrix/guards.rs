//! The guards that do not trust the controller (`ctl::guard`), through the real controller step
//! on the simulated 1DOF rig, in the in-process daemon and in `design simulate`'s loop: a forged
//! positive-feedback controller whose certificate still passes ends in the guard's fault with
//! the safe output before 90 % of the joint range; a reference at the joint limit never faults;
//! the shipped design's normal moves never trip a guard.

use crate::common::*;
use crate::loop_common::Op;
use ctl::{Artifact, Reference, ReferenceContext};
use design::simulate::{SimSpec, simulate_to_run};
use rtd::state::{State, fault};
use rtd::telemetry::{Command, CommandKind};
use std::sync::OnceLock;

/// The 1DOF rig's joint range, rad (`configs/rig1dof-horizontal.toml`).
const JOINT_LIMIT: f64 = 2.5;
/// The excursion a guard must stop a runaway before: 90 % of the joint range from the centre.
const BEFORE: f64 = 0.9 * JOINT_LIMIT;

/// `design synth configs/rig1dof-horizontal.toml --design configs/design-1dof.toml`.
fn shipped() -> &'static Artifact {
    static A: OnceLock<Artifact> = OnceLock::new();
    A.get_or_init(|| {
        let cfg = |n: &str| rig_file().with_file_name(n);
        let d = design::synth::Design::load(&cfg("design-1dof.toml")).unwrap();
        design::synth::synth_rig(&rig_file(), &d).unwrap().artifact
    })
}

/// The shipped artifact with its feedback negated at every point (k_c, k_z and the feed-forward
/// n_u) — and its model's b_d negated to match, so that the closed loop recomputed from the
/// artifact's own matrices is exactly the certified one (every product b_d·k is unchanged): ρ
/// and the certificate still hold, a load-time check passes it, yet on the rig every volt has
/// the wrong sign. Positive feedback that no check of the file can see.
fn forged() -> Artifact {
    let mut a = shipped().clone();
    for p in &mut a.points {
        for m in [&mut p.k_c, &mut p.k_z, &mut p.n_u, &mut p.b_d] {
            m.data.iter_mut().for_each(|v| *v = -*v);
        }
        assert!(
            p.u0.iter().all(|&u| u == 0.0),
            "u0 = 0: the drive is −u exactly"
        );
    }
    assert!(a.worst_rho < 1.0 && a.points.iter().all(|p| p.rho < 1.0));
    a
}

fn law_for(a: &Artifact, spec: &str) -> rtd::looping::CtlLaw {
    let r = Reference::parse(spec, &ReferenceContext::from_artifact(a)).unwrap();
    rtd::looping::CtlLaw::new(a, r).unwrap()
}

/// The pot (joint angle) of every published sample.
fn pots(tel: &crate::loop_common::RecTel) -> Vec<f64> {
    tel.samples.lock().unwrap().iter().map(|s| s.y[0]).collect()
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The outputs the backend was given, safe output excluded.
fn writes(log: &crate::loop_common::Log) -> Vec<f64> {
    log.lock()
        .unwrap()
        .iter()
        .filter_map(|o| match o {
            Op::Write(u) => Some(u[0]),
            _ => None,
        })
        .collect()
}

#[test]
fn a_forged_positive_feedback_controller_trips_the_divergence_guard_before_90_percent_of_the_range()
{
    let a = forged();
    let (r, log) = rec();
    let (s, tel) = run_law(&a, law_for(&a, "hold"), r, &fast(5000));
    assert_eq!(
        (s.outcome.final_state, s.outcome.fault),
        (State::Fault, fault::DIVERGENCE),
        "{}",
        fault::describe(s.outcome.fault)
    );
    let (ev, reason) = fault_event(&tel);
    assert_eq!(ev.fault, fault::DIVERGENCE);
    assert!(
        reason.starts_with("diverging: saturated 0.05") && reason.contains("s, joint 0 error "),
        "{reason}"
    );
    // It was a runaway at full output when it tripped …
    let u = writes(&log);
    assert!(
        u.iter().rev().take(40).all(|v| v.abs() == 10.0),
        "{:?}",
        &u[u.len() - 40..]
    );
    // … stopped long before the end stop, the safe output last.
    let excursion = max_abs(pots(&tel));
    eprintln!(
        "forged controller: {} after {} cycles, max |joint| {excursion:.3} rad",
        reason, s.outcome.cycles
    );
    assert!(excursion < BEFORE, "max |joint| {excursion} rad");
    assert_ends_safe(&log);
    assert_final_sample(&tel, State::Fault);
}

#[test]
fn without_the_guards_the_forged_controller_runs_into_the_joint_limit() {
    // What the guards stop: the same forgery reaches the fault limit at full output.
    let a = forged();
    let (r, log) = rec();
    let (s, tel) = run_law(&a, law_unguarded(&a), r, &fast(5000));
    assert_eq!(
        (s.outcome.final_state, s.outcome.fault),
        (State::Fault, fault::JOINT_OUT_OF_RANGE)
    );
    assert!(max_abs(pots(&tel)) > JOINT_LIMIT);
    assert_ends_safe(&log);
}

#[test]
fn without_the_divergence_guard_the_following_error_guard_stops_the_forgery() {
    let a = forged();
    let (r, log) = rec();
    let mut law = law_for(&a, "hold");
    let mut g = ctl::GuardLimits::defaults_for(&a);
    g.divergence_time = f64::INFINITY;
    law.set_guards(&g).unwrap();
    let (s, tel) = run_law(&a, law, r, &fast(5000));
    assert_eq!(
        (s.outcome.final_state, s.outcome.fault),
        (State::Fault, fault::FOLLOWING_ERROR)
    );
    let (_, reason) = fault_event(&tel);
    assert!(
        reason.starts_with("joint 0 following error") && reason.contains(" rad > 1.000 rad for "),
        "{reason}"
    );
    let excursion = max_abs(pots(&tel));
    eprintln!("following error alone: {reason}, max |joint| {excursion:.3} rad");
    assert!(excursion < BEFORE, "max |joint| {excursion} rad");
    assert_ends_safe(&log);
}

#[test]
fn the_forged_controller_in_design_simulates_loop_ends_in_the_guard_fault_at_0_v() {
    let a = forged();
    let rig = model::load_rig(&rig_file()).unwrap();
    let r = Reference::parse("hold", &ReferenceContext::from_artifact(&a)).unwrap();
    let (run, summary) = simulate_to_run(&rig, &a, r, &SimSpec::new(5.0, 7)).unwrap();
    assert_eq!(summary.faults, fault::DIVERGENCE);
    let t_fault = summary.first_fault_t.unwrap();
    let (t, pot, u) = (
        run.time(),
        run.column("pot1").unwrap(),
        run.column("u_u1").unwrap(),
    );
    let k = t.iter().position(|&x| x >= t_fault).unwrap();
    assert!(u[k..].iter().all(|&v| v == 0.0), "0 V from the fault on");
    assert_eq!(u[k - 1].abs(), 10.0, "at full output just before");
    let excursion = max_abs(pot.iter().copied());
    assert!(excursion < BEFORE, "max |joint| {excursion} rad");
}

#[test]
fn a_reference_at_the_joint_limit_never_faults() {
    // `--reference step:2.49`, then a command at exactly the limit: both clamped inside the
    // shaped range (the limit less its 0.5 rad margin), never a joint-limit fault.
    let a = shipped();
    let (r, log) = rec();
    let tel = crate::loop_common::RecTel::default();
    let cmd = Command::new(CommandKind::Reference, 1, [-JOINT_LIMIT, 0.0, 0.0, 0.0]);
    tel.commands.lock().unwrap().push_back((3000, cmd));
    let s = rtd::daemon::run_with_port(
        a,
        law_for(a, "step:2.49"),
        r,
        None,
        "sim+rec".into(),
        Vec::new(),
        &fast(7000),
        (),
        Some(Box::new(tel.clone())),
    )
    .unwrap();
    assert_eq!(
        (s.outcome.final_state, s.outcome.fault),
        (State::Safe, 0),
        "{}",
        fault::describe(s.outcome.fault)
    );
    let samples = tel.samples.lock().unwrap().clone();
    let refs: Vec<f64> = samples.iter().map(|s| s.reference[0]).collect();
    assert_eq!(
        max_abs(refs.iter().copied()),
        2.0,
        "the shaped range is ±2.0 rad"
    );
    assert!(refs[2999] == 2.0 && refs[6999] == -2.0);
    let p = pots(&tel);
    let (up, down) = (
        max_abs(p[..3000].iter().copied()),
        max_abs(p[3000..].iter().copied()),
    );
    eprintln!("reference at the limit: max |joint| {up:.3} rad (up), {down:.3} rad (down)");
    assert!(up > 2.0 && up < JOINT_LIMIT && down > 2.0 && down < JOINT_LIMIT);
    assert_ends_safe(&log);
}

#[test]
fn a_reference_command_beyond_the_shaped_range_is_rejected_with_the_range() {
    let limits = rtd::telemetry::CommandLimits::from_artifact(shipped());
    let at_limit = Command::new(CommandKind::Reference, 1, [JOINT_LIMIT, 0.0, 0.0, 0.0]);
    let why = rtd::telemetry::validate(&at_limit, &limits)
        .unwrap_err()
        .to_string();
    assert_eq!(
        why,
        "reference joint 0: 2.5 rad outside shaped range [-2, 2]"
    );
    let inside = Command::new(CommandKind::Reference, 2, [2.0, 0.0, 0.0, 0.0]);
    assert!(rtd::telemetry::validate(&inside, &limits).is_ok());
}

#[test]
fn the_shipped_designs_normal_moves_never_trip_a_guard() {
    for spec in [
        "move:0.5",
        "step:0.5@0.5",
        "step:2.4",
        "seq:step:-2.4;step:2.4@2.5",
        "sine:0.5,1",
    ] {
        let a = shipped();
        let (r, _) = rec();
        let (s, tel) = run_law(a, law_for(a, spec), r, &fast(5000));
        assert_eq!(
            (s.outcome.final_state, s.outcome.fault),
            (State::Safe, 0),
            "{spec}: {}",
            fault::describe(s.outcome.fault)
        );
        assert!(tel.events_of(rtd::telemetry::EventKind::Fault).is_empty());
    }
}
