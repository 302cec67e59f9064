//! The loop thread allocates nothing after arming: a counting global allocator records every
//! allocation made on a thread whose flag is set; the loop's observer sets the flag when the
//! loop is armed and clears it when the last cycle is done. The real parts run: the simulated
//! rig (model's nonlinear plant), ctl's controller step with reference and shaper, and the
//! telemetry rings of the iceoryx2 publisher.

use counting_alloc::allocations as allocs_here;
use rtd::io::Backend;
use rtd::io::sim::SimBackend;
use rtd::looping::{CtlLaw, LoopConfig, Monotonic, Observer, RtLoop, Shared, TelemetryPort};
use rtd::state::State;
use std::path::Path;

#[global_allocator]
static ALLOC: counting_alloc::Counting = counting_alloc::Counting;

struct Flag;
impl Observer for Flag {
    fn armed(&mut self) {
        counting_alloc::arm();
    }
    fn finished(&mut self) {
        counting_alloc::disarm();
    }
}

/// A port that allocates nothing: counts samples and events, serves fixed commands at set
/// sequence numbers (a reference move, a payload override, a bad start, a stop).
struct FixedPort {
    samples: u64,
    events: u64,
    commands: [(u64, rtd::telemetry::Command); 4],
    next: usize,
}

impl TelemetryPort for FixedPort {
    fn push_sample(&mut self, _: &rtd::telemetry::Sample) -> bool {
        self.samples += 1;
        true
    }
    fn push_event(&mut self, _: rtd::telemetry::Event) -> bool {
        self.events += 1;
        true
    }
    fn poll_command(&mut self) -> Option<rtd::telemetry::Command> {
        let (at, c) = *self.commands.get(self.next)?;
        (self.samples >= at).then(|| {
            self.next += 1;
            c
        })
    }
}

fn rig_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/rig1dof-horizontal.toml")
}

#[test]
fn the_counter_sees_an_allocation_on_an_armed_thread() {
    let n = std::thread::spawn(|| {
        Flag.armed();
        std::hint::black_box(vec![0u8; 10]);
        Flag.finished();
        std::hint::black_box(vec![0u8; 10]); // not counted: disarmed
        allocs_here()
    })
    .join()
    .unwrap();
    assert_eq!(n, 1);
}

#[test]
fn the_loop_thread_allocates_nothing_after_arming() {
    let period = 1e-3;
    let sim = SimBackend::open(&rig_path(), 3, period).expect("rig config");
    let (p, m) = (sim.n_measurements(), sim.n_outputs());
    // A controller of the rig's dimensions that moves the arm: constant feed-forward voltage,
    // a Kalman gain and a state feedback so every matrix product runs.
    let b = ctl::testing::ArtifactBuilder::new(6, m, p, 1);
    let mut limits = b.default_limits();
    limits.y_min = vec![-1e6; p];
    limits.y_max = vec![1e6; p];
    let a = b
        .limits(limits)
        .ts(period)
        .point(|_, g| {
            g.u0 = vec![0.2; g.u0.len()];
            for v in &mut g.k_est.data {
                *v = 0.05;
            }
            for v in &mut g.k_c.data {
                *v = 0.01;
            }
        })
        .build();
    let reference =
        ctl::Reference::parse("move:0.3", &ctl::ReferenceContext::from_artifact(&a)).unwrap();
    let law = CtlLaw::new(&a, reference).unwrap();
    let tc = rtd::telemetry::TelemetryConfig::new(
        format!("alloctest{}", std::process::id()),
        rtd::telemetry::CommandLimits::from_artifact(&a),
    );
    let (tel_thread, tel) = rtd::telemetry::start(&tc).expect("telemetry");
    let mut cfg = LoopConfig::new(1_000_000);
    cfg.max_cycles = Some(300);
    cfg.overrun.max_consecutive = 0;
    cfg.overrun.max_per_second = 0;
    // The stuck-sensor check runs every cycle (a limit it never reaches).
    cfg.stuck_samples = 1_000_000;
    let (out, allocs) = std::thread::spawn(move || {
        let (mut sim, mut law, mut tel) = (sim, law, tel);
        let shared = Shared::default();
        let mut lp = RtLoop::new(cfg, p, m);
        let out = lp.run(
            &mut Monotonic,
            &mut sim,
            &mut law,
            &mut tel as &mut dyn TelemetryPort,
            &shared,
            &mut Flag,
        );
        ((out, shared.stats.cycles()), allocs_here())
    })
    .join()
    .unwrap();
    tel_thread.shutdown().unwrap();
    assert_eq!(out.0.final_state, State::Safe, "{:?}", out.0);
    assert_eq!(out.1, 300);
    assert_eq!(
        allocs, 0,
        "the loop thread allocated {allocs} times after arming"
    );
}

#[test]
fn commands_and_events_allocate_nothing_on_the_loop_thread() {
    use rtd::telemetry::{Command, CommandKind};
    let period = 1e-3;
    let sim = SimBackend::open(&rig_path(), 5, period).expect("rig config");
    let (p, m) = (sim.n_measurements(), sim.n_outputs());
    let b = ctl::testing::ArtifactBuilder::new(6, m, p, 1).axis(ctl::AxisVar::Payload, &[0.0, 0.5]);
    let mut limits = b.default_limits();
    limits.y_min = vec![-1e6; p];
    limits.y_max = vec![1e6; p];
    let a = b.limits(limits).ts(period).build();
    let reference =
        ctl::Reference::parse("hold", &ctl::ReferenceContext::from_artifact(&a)).unwrap();
    let law = CtlLaw::new(&a, reference).unwrap();
    let port = FixedPort {
        samples: 0,
        events: 0,
        commands: [
            (
                20,
                Command::new(CommandKind::Reference, 1, [0.2, 0.0, 0.0, 0.0]),
            ),
            (
                40,
                Command::new(CommandKind::PayloadOverride, 2, [0.3, 0.0, 0.0, 0.0]),
            ),
            (60, Command::new(CommandKind::Start, 3, [0.0; 4])), // rejected: not armed
            (80, Command::new(CommandKind::Stop, 4, [0.0; 4])),
        ],
        next: 0,
    };
    let mut cfg = LoopConfig::new(1_000_000);
    cfg.overrun.max_consecutive = 0;
    cfg.overrun.max_per_second = 0;
    let (out, port, allocs) = std::thread::spawn(move || {
        let (mut sim, mut law, mut port) = (sim, law, port);
        let shared = Shared::default();
        let mut lp = RtLoop::new(cfg, p, m);
        let out = lp.run(
            &mut Monotonic,
            &mut sim,
            &mut law,
            &mut port,
            &shared,
            &mut Flag,
        );
        (out, port, allocs_here())
    })
    .join()
    .unwrap();
    assert_eq!(
        (out.final_state, out.stop),
        (State::Safe, rtd::state::StopReason::Command),
        "{out:?}"
    );
    assert_eq!(port.next, 4, "every command was taken");
    // armed, running, rejected start, stopping, safe.
    assert!(port.events >= 5, "{} events", port.events);
    assert_eq!(
        allocs, 0,
        "the loop thread allocated {allocs} times after arming"
    );
}
