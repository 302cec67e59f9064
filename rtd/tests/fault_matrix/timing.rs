//! A CPU hog that causes a storm of overruns, modelled by a law that sleeps 3 periods per step
//! (the loop cannot tell a slow step from a CPU taken away; nothing spins): the overrun policy
//! must fault. Loop level, real-time pacing, normal priority; a 5 ms period so that the noise
//! of a loaded shared machine does not trip the policy before the hog does.

use crate::common::*;
use crate::loop_common::RecTel;
use rtd::looping::{Law, LoopConfig, Monotonic, OverrunPolicy, RtLoop, Shared};
use rtd::state::{State, fault};
use rtd::telemetry::{Command, Event, EventKind, Sample};
use std::time::Duration;

/// The real law, made to sleep `hog` in every step from step `from` on.
struct Hogged {
    inner: rtd::looping::CtlLaw,
    steps: u64,
    from: u64,
    hog: Duration,
}

impl Law for Hogged {
    fn step(&mut self, t: f64, y: &[f64], u: &mut [f64]) -> Result<(), u32> {
        self.steps += 1;
        if self.steps > self.from {
            std::thread::sleep(self.hog);
        }
        self.inner.step(t, y, u)
    }
    fn start(&mut self, y: &[f64]) {
        self.inner.start(y)
    }
    fn command(&mut self, c: &Command) -> Result<(), &'static str> {
        self.inner.command(c)
    }
    fn fill(&self, s: &mut Sample) {
        self.inner.fill(s)
    }
    fn fault_reason(&self, e: &mut Event) {
        self.inner.fault_reason(e)
    }
}

#[test]
fn an_overrun_storm_trips_the_overrun_policy_and_ends_safe() {
    let a = artifact(2.0, 0.0);
    let (mut r, log) = rec();
    let mut law = Hogged {
        inner: law(&a),
        steps: 0,
        from: 50,
        hog: Duration::from_millis(15),
    };
    let mut cfg = LoopConfig::new(5_000_000);
    cfg.max_cycles = Some(400);
    cfg.overrun = OverrunPolicy {
        max_consecutive: 3,
        max_per_second: 10,
    };
    let (mut tel, shared) = (RecTel::default(), Shared::default());
    let out =
        RtLoop::new(cfg, 4, 1).run(&mut Monotonic, &mut r, &mut law, &mut tel, &shared, &mut ());
    assert_eq!((out.final_state, out.fault), (State::Fault, fault::OVERRUN));
    // 50 good cycles, then three hogged cycles in a row trip it (a loaded machine may add an
    // overrun or two just before the hog and trip it a cycle or two earlier).
    assert!((51..=53).contains(&out.cycles), "{} cycles", out.cycles);
    let (_, reason) = fault_event(&tel);
    assert_eq!(reason, "overrun policy: 3 consecutive");
    // Overruns were announced (throttled: one event per second at most), with skipped periods.
    let ov = tel.events_of(EventKind::Overrun);
    assert!(!ov.is_empty() && ov.len() <= 2, "{ov:?}");
    // Each reports the overruns since the last one and the periods they skipped (≥ 1 each).
    let mut reported = 0;
    for e in &ov {
        let r = e.reason_str();
        let n: Vec<u64> = r
            .split(|c: char| !c.is_ascii_digit())
            .filter_map(|w| w.parse().ok())
            .collect();
        assert!(
            r.ends_with("period(s) skipped") && n.len() == 2 && n[1] >= n[0],
            "{r}"
        );
        reported += n[0];
    }
    assert!(reported >= 1 && reported <= shared.stats.overruns());
    assert!(shared.stats.overruns() >= 3 && shared.stats.skipped_periods() >= 6);
    assert!(
        tel.samples.lock().unwrap().len() as u64 == out.cycles + 1,
        "one sample per cycle, no burst of catch-up cycles"
    );
    assert_ends_safe(&log);
    assert_final_sample(&tel, State::Fault);
}
