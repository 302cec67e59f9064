//! Sensor faults, through the real controller step: NaN, ±∞, out of range, stuck, a noise
//! burst, and a joint driven to its limit.

use crate::common::*;
use rtd::state::{State, fault};

/// Injects `value` on measurement `channel` from cycle 200 on; returns the fault word and the
/// event's reason after checking the common end: fault state, one fault event, the safe output
/// last, the final sample showing it.
fn bad_value(channel: usize, value: f64) -> (u32, String) {
    let (mut r, log) = rec();
    r.corrupt = Some(Box::new(move |k, y| {
        if k >= 200 {
            y[channel] = value;
        }
    }));
    let (s, tel) = run(&artifact(2.0, 0.0), r, &fast(2000));
    assert_eq!(s.outcome.final_state, State::Fault);
    assert_eq!(
        s.outcome.cycles, 200,
        "faulted in the cycle of the bad value"
    );
    let (ev, reason) = fault_event(&tel);
    assert_eq!(ev.fault, s.outcome.fault);
    assert_ends_safe(&log);
    assert_final_sample(&tel, State::Fault);
    (s.outcome.fault, reason)
}

#[test]
fn sensor_nan_faults_non_finite() {
    let (word, reason) = bad_value(1, f64::NAN);
    assert_eq!(word, fault::NON_FINITE_MEASUREMENT);
    assert!(reason.contains("channel 1 is not finite (NaN)"), "{reason}");
}

#[test]
fn sensor_plus_and_minus_infinity_fault_non_finite() {
    for (v, text) in [(f64::INFINITY, "(inf)"), (f64::NEG_INFINITY, "(-inf)")] {
        let (word, reason) = bad_value(2, v);
        assert_eq!(word, fault::NON_FINITE_MEASUREMENT);
        assert!(reason.contains(text), "{reason}");
    }
}

#[test]
fn sensor_out_of_range_faults_naming_the_channel() {
    let (word, reason) = bad_value(3, 2e4);
    assert_eq!(word, fault::MEASUREMENT_OUT_OF_RANGE);
    assert!(
        reason.contains("channel 3 = 20000 is outside its plausible range"),
        "{reason}"
    );
}

#[test]
fn a_sensor_stuck_at_a_constant_faults_after_the_configured_samples() {
    let (mut r, log) = rec();
    // The tacho freezes at its reading of cycle 300 while the arm keeps moving.
    let mut held = None;
    r.corrupt = Some(Box::new(move |k, y| {
        if k >= 300 {
            y[1] = *held.get_or_insert(y[1]);
        }
    }));
    let mut opts = fast(3000);
    opts.stuck_samples = 50;
    let (s, tel) = run(&artifact(2.0, 0.0), r, &opts);
    assert_eq!(
        (s.outcome.final_state, s.outcome.fault),
        (State::Fault, fault::STUCK)
    );
    // The frozen value is first read at cycle 300; the 50th identical read is cycle 349.
    assert_eq!(s.outcome.cycles, 349);
    let (_, reason) = fault_event(&tel);
    assert!(
        reason.starts_with("measurement 1 stuck at") && reason.ends_with("for 50 samples"),
        "{reason}"
    );
    assert_ends_safe(&log);
    // The same rig with its sensor noise never trips the check over the same run (a controller
    // that holds the arm: a constant drive would trip the following-error guard meanwhile).
    let (r, _) = rec();
    let (s, _) = run(&artifact(0.5, 2.0), r, &{
        let mut o = fast(1500);
        o.stuck_samples = 50;
        o
    });
    assert_eq!(
        s.outcome.final_state,
        State::Safe,
        "noise is not a stuck sensor"
    );
}

#[test]
fn a_noise_burst_within_the_plausible_range_is_ridden_through_with_bounded_outputs() {
    let (mut r, log) = rec();
    // ±5000 µstrain of noise on both strain gauges and ±30 rad/s on the tacho for 100 cycles:
    // the controller (which feeds the measurements back) saturates but never faults.
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    r.corrupt = Some(Box::new(move |k, y| {
        if (400..500).contains(&k) {
            for (i, scale) in [(1, 30.0), (2, 5000.0), (3, 5000.0)] {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                y[i] += scale * ((x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0);
            }
        }
    }));
    let (s, tel) = run(&artifact(0.5, 2.0), r, &fast(1000));
    assert_eq!(
        (s.outcome.final_state, s.outcome.fault),
        (State::Safe, 0),
        "{:?}",
        tel.events_of(rtd::telemetry::EventKind::Fault)
    );
    assert!(tel.events_of(rtd::telemetry::EventKind::Fault).is_empty());
    let ops = log.lock().unwrap().clone();
    let writes: Vec<f64> = ops
        .iter()
        .filter_map(|o| match o {
            crate::loop_common::Op::Write(u) => Some(u[0]),
            _ => None,
        })
        .collect();
    assert_eq!(writes.len(), 1000);
    let burst = &writes[400..500];
    assert!(
        burst.iter().all(|u| u.is_finite() && u.abs() <= 10.0),
        "outputs stay within the voltage limits"
    );
    assert!(
        burst.iter().any(|u| u.abs() >= 9.999),
        "the burst reached the output (saturated): {burst:?}"
    );
    assert_ends_safe(&log);
    assert_final_sample(&tel, State::Safe);
}

#[test]
fn a_joint_driven_to_its_limit_faults_at_the_limit() {
    let (r, log) = rec();
    // A constant 3 V on the tacho loop drives the joint at ~1.7 rad/s towards +π. Without the
    // following-error guard, which trips first (guards.rs), the joint limit is the last line.
    let a = artifact(3.0, 0.0);
    let (s, tel) = run_law(&a, law_unguarded(&a), r, &fast(5000));
    assert_eq!(
        (s.outcome.final_state, s.outcome.fault),
        (State::Fault, fault::JOINT_OUT_OF_RANGE)
    );
    let (_, reason) = fault_event(&tel);
    assert!(
        reason.starts_with("joint 0 angle 3.14") && reason.ends_with("outside the joint range"),
        "{reason}"
    );
    let samples = tel.samples.lock().unwrap();
    let before = &samples[samples.len() - 2];
    assert!(
        before.y[0] > 3.1 && before.y[0] <= std::f64::consts::PI,
        "{}",
        before.y[0]
    );
    drop(samples);
    assert_ends_safe(&log);
}
