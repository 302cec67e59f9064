//! Deadlines, EINTR, skipped periods and the overrun policy, on a virtual clock (exact and
//! independent of the machine's load).

mod loop_common;

use loop_common::*;
use rtd::looping::{LoopConfig, OverrunPolicy, RtLoop, Shared};
use rtd::state::{State, fault};
use rtd::telemetry::EventKind;
use std::sync::Arc;

const P: u64 = 1_000_000; // 1 ms
const T0: u64 = 5_000_000_000;

struct Run {
    clock: FakeClock,
    log: Log,
    tel: RecTel,
    shared: Shared,
    out: rtd::looping::Outcome,
}

fn run(
    cycles: u64,
    policy: OverrunPolicy,
    compute: impl FnMut(u64) -> u64 + Send + 'static,
    eintr_at: Option<(usize, u32)>,
) -> Run {
    let time = Arc::new(VTime::default());
    time.advance(T0);
    let mut clock = FakeClock::new(time.clone());
    clock.eintr_at = eintr_at;
    let log = new_log();
    let mut plant = Plant::new(1e-3, log.clone());
    plant.vtime = Some((time, Box::new(compute)));
    let mut cfg = LoopConfig::new(P);
    cfg.max_cycles = Some(cycles);
    cfg.overrun = policy;
    let shared = Shared::default();
    let mut tel = RecTel::default();
    let mut lp = RtLoop::new(cfg, 2, 1);
    let out = lp.run(
        &mut clock,
        &mut plant,
        &mut Pd::new(),
        &mut tel,
        &shared,
        &mut (),
    );
    Run {
        clock,
        log,
        tel,
        shared,
        out,
    }
}

const OFF: OverrunPolicy = OverrunPolicy {
    max_consecutive: 0,
    max_per_second: 0,
};

#[test]
fn deadlines_are_absolute_multiples_of_the_period() {
    // Compute time varies from cycle to cycle; deadlines must not drift with it.
    let r = run(50, OFF, |k| 50_000 + (k * 7919 % 400_000), None);
    let d = r.clock.deadlines();
    assert_eq!(d.len(), 50);
    for (k, &dl) in d.iter().enumerate() {
        assert_eq!(dl, T0 + (k as u64 + 1) * P, "deadline {k}");
    }
    let samples = r.tel.samples.lock().unwrap();
    for (k, s) in samples.iter().take(50).enumerate() {
        assert_eq!(s.t_ns, k as u64 * P);
        assert_eq!(s.seq, k as u64);
    }
    assert_eq!(r.out.final_state, State::Safe);
    assert_eq!(r.shared.stats.overruns(), 0);
    // Compute time is measured read → write: exactly the virtual advance.
    assert_eq!(samples[3].compute_ns as u64, 50_000 + (3 * 7919));
}

#[test]
fn eintr_is_retried_with_the_same_deadline() {
    let r = run(10, OFF, |_| 10_000, Some((4, 3)));
    // Cycle 4's deadline was passed 4 times (3 EINTR + the successful one), every other once.
    let target = T0 + 4 * P;
    assert_eq!(r.clock.sleeps.iter().filter(|&&d| d == target).count(), 4);
    assert_eq!(r.clock.sleeps.len(), 10 + 3);
    assert_eq!(
        r.clock.deadlines(),
        (1..=10).map(|k| T0 + k * P).collect::<Vec<_>>()
    );
    assert_eq!(r.out.cycles, 10);
}

#[test]
fn after_a_stall_whole_periods_are_skipped_and_the_phase_is_kept() {
    // Cycle 5 takes 3.5 periods: the deadlines of the 3 periods it covers are skipped.
    let r = run(
        20,
        OFF,
        |k| if k == 5 { 3 * P + P / 2 } else { 20_000 },
        None,
    );
    let d = r.clock.deadlines();
    for w in d.windows(2) {
        assert!(
            w[1] - w[0] >= P,
            "catch-up burst: deadlines {} apart",
            w[1] - w[0]
        );
        assert_eq!((w[1] - T0) % P, 0, "phase lost");
    }
    // Deadline of cycle 5 is T0 + 6P; it ended at T0 + 9.5P; next is T0 + 10P.
    assert_eq!(d[5], T0 + 6 * P);
    assert_eq!(d[6], T0 + 10 * P);
    assert_eq!(r.shared.stats.overruns(), 1);
    assert_eq!(r.shared.stats.skipped_periods(), 3);
    // The controller's time jumps with the skipped periods: no late cycles are run for them.
    let s = r.tel.samples.lock().unwrap();
    assert_eq!(s[6].t_ns - s[5].t_ns, 4 * P);
    // The backend is told of the skipped periods once, right after cycle 5's write: a simulated
    // plant catches up, so that its time stays the controller's.
    let log = r.log.lock().unwrap();
    let elapsed: Vec<(usize, u64)> = log
        .iter()
        .enumerate()
        .filter_map(|(i, op)| match op {
            Op::Elapse(n) => Some((i, *n)),
            _ => None,
        })
        .collect();
    assert_eq!(elapsed.len(), 1, "{elapsed:?}");
    let writes_before = log[..elapsed[0].0]
        .iter()
        .filter(|op| matches!(op, Op::Write(_)))
        .count();
    assert_eq!((writes_before, elapsed[0].1), (6, 3));
    assert_eq!(
        r.out.final_state,
        State::Safe,
        "one overrun under the default policy is not a fault"
    );
    assert_eq!(r.tel.events_of(EventKind::Overrun).len(), 1);
}

#[test]
fn n_consecutive_overruns_fault_and_end_with_the_safe_output() {
    let policy = OverrunPolicy {
        max_consecutive: 3,
        max_per_second: 0,
    };
    let r = run(
        100,
        policy,
        |k| if k >= 10 { P + P / 10 } else { 10_000 },
        None,
    );
    assert_eq!(r.out.final_state, State::Fault);
    assert_eq!(r.out.fault, fault::OVERRUN);
    // Cycles 10, 11, 12 overran: the third trips the policy right after its write.
    assert_eq!(r.out.cycles, 13);
    assert_eq!(last_output(&r.log), Some(Op::WriteSafe));
    let faults = r.tel.events_of(EventKind::Fault);
    assert_eq!(faults.len(), 1);
    assert!(
        faults[0].reason_str().contains("3 consecutive"),
        "{}",
        faults[0].reason_str()
    );
    assert_eq!(r.shared.fault(), fault::OVERRUN);
}

#[test]
fn m_overruns_per_second_fault_even_when_not_consecutive() {
    let policy = OverrunPolicy {
        max_consecutive: 0,
        max_per_second: 5,
    };
    // Every 10th cycle overruns by skipping one period: 5 overruns within ~45 ms.
    let r = run(
        1000,
        policy,
        |k| if k % 10 == 9 { P + 1 } else { 10_000 },
        None,
    );
    assert_eq!(r.out.final_state, State::Fault);
    assert_eq!(r.shared.stats.overruns(), 5);
    assert_eq!(last_output(&r.log), Some(Op::WriteSafe));
    // Sparse overruns (one per 300 ms) never trip it.
    let r = run(
        2000,
        policy,
        |k| if k % 300 == 299 { P + 1 } else { 10_000 },
        None,
    );
    assert_eq!(r.out.final_state, State::Safe);
    assert_eq!(r.shared.stats.overruns(), 6);
}

#[test]
fn overrun_events_are_throttled_to_one_per_second() {
    // Every other cycle overruns for 3 virtual seconds: hundreds of overruns, ≤ 4 events.
    let r = run(2000, OFF, |k| if k % 2 == 1 { P + 1 } else { 10_000 }, None);
    let n = r.shared.stats.overruns();
    assert!(n > 500, "{n}");
    let ev = r.tel.events_of(EventKind::Overrun);
    assert!(
        (2..=5).contains(&ev.len()),
        "{} overrun events for {n} overruns",
        ev.len()
    );
    assert!(ev.iter().all(|e| e.reason_str().contains("overrun")));
}
