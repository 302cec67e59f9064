//! Telemetry faults, against real iceoryx2 services and the `rtd-log` binary: a subscriber
//! that never reads (and the claim that it changes nothing in the loop), `rtd-log`
//! killed and restarted mid-run, a command flood with malformed commands among it.

use crate::common::*;
use crate::loop_common::Log;
use crate::telemetry_common::{RigGuard, config, remove_run_files, wait_until};
use iceoryx2::prelude::*;
use rtd::looping::{LoopConfig, Monotonic, Outcome, Percentiles, RtLoop, Shared};
use rtd::state::State;
use rtd::telemetry::{
    self, Command, CommandKind, Event, EventKind, PublisherStats, Sample, services,
};
use std::path::PathBuf;
use std::process::{Child, Command as Proc, Stdio};
use std::sync::Arc;
use std::time::Duration;

/// What one real-time run of the loop with iceoryx2 telemetry gave.
struct LoopRun {
    out: Outcome,
    overruns: u64,
    latency: Percentiles,
    compute: Percentiles,
    publisher: PublisherStats,
    log: Log,
    fifo: bool,
}

/// Runs the loop (real controller, simulated rig) at 1 kHz for `cycles` on its own thread —
/// under SCHED_FIFO 50 where this process may (it sleeps every period), else normal priority —
/// publishing through `rig`'s services. `before` runs once the services exist and before the
/// first cycle, `during` while the loop runs; the publisher thread is shut down after the loop.
fn run_loop<T>(
    rig: &str,
    cycles: u64,
    before: impl FnOnce() -> T,
    during: impl FnOnce(&mut T),
) -> (LoopRun, T) {
    let a = artifact(0.5, 1.0);
    // The controller's CSV header on the schema service, as the daemon publishes it: a logger
    // names its columns at once instead of waiting for it.
    let mut tc = config(rig);
    tc.csv_header = Some(ctl::run::RunSchema::from_artifact(&a).header());
    let (thread, mut port) = telemetry::start(&tc).expect("telemetry");
    let mut env = before();
    let (mut r, log) = rec();
    let mut law = law(&a);
    let shared = Arc::new(Shared::default());
    let mut cfg = LoopConfig::new(1_000_000);
    cfg.max_cycles = Some(cycles);
    cfg.overrun.max_consecutive = 0;
    cfg.overrun.max_per_second = 0;
    let sh = shared.clone();
    let lp = std::thread::spawn(move || {
        let fifo = rtd::rt::set_fifo(50).is_ok();
        let mut lp = RtLoop::new(cfg, 4, 1);
        let out = lp.run(&mut Monotonic, &mut r, &mut law, &mut port, &sh, &mut ());
        (out, fifo)
    });
    during(&mut env);
    let (out, fifo) = lp.join().unwrap();
    let publisher = thread.shutdown().expect("publisher");
    let run = LoopRun {
        out,
        overruns: shared.stats.overruns(),
        latency: shared.stats.latency.snapshot().percentiles(),
        compute: shared.stats.compute.snapshot().percentiles(),
        publisher,
        log,
        fifo,
    };
    (run, env)
}

/// An `rtd-log` child writing `rig` into a temporary CSV; killed and its files removed on drop.
struct Logger {
    child: Child,
    csv: PathBuf,
    json: PathBuf,
}

impl Logger {
    fn spawn(rig: &str, tag: &str) -> Logger {
        let dir = std::env::temp_dir();
        let csv = dir.join(format!("{rig}-{tag}.csv"));
        let json = dir.join(format!("{rig}-{tag}.json"));
        let child = Proc::new(env!("CARGO_BIN_EXE_rtd-log"))
            .args([
                "--rig",
                rig,
                "--until-daemon-exits",
                "--duration",
                "60",
                "-o",
            ])
            .arg(&csv)
            .arg("--summary-json")
            .arg(&json)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("rtd-log");
        Logger { child, csv, json }
    }

    /// Waits for the logger to end; its summary JSON and printed text.
    fn finish(mut self) -> (serde_json::Value, String) {
        let ok = wait_until(Duration::from_secs(10), || {
            self.child.try_wait().unwrap().is_some()
        });
        assert!(ok, "rtd-log did not end after the publisher left");
        let mut text = String::new();
        use std::io::Read;
        self.child
            .stdout
            .take()
            .unwrap()
            .read_to_string(&mut text)
            .unwrap();
        let json = std::fs::read_to_string(&self.json).expect("summary json");
        (serde_json::from_str(&json).unwrap(), text)
    }
}

impl Drop for Logger {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        remove_run_files(&self.csv);
        let _ = std::fs::remove_file(&self.json);
    }
}

fn node() -> Node<ipc::Service> {
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

/// Waits until `n` subscribers are connected to `rig`'s telemetry (the service exists).
fn wait_subscribers(rig: &str, n: usize) {
    let node = node();
    // rtd-log subscribes to the logger's own copy of the telemetry.
    let f = [services::LOG_TELEMETRY, "telemetry"]
        .map(|leaf| services::open::<Sample>(&node, rig, leaf).unwrap().unwrap());
    assert!(
        wait_until(Duration::from_secs(5), || f
            .iter()
            .map(|f| f.dynamic_config().number_of_subscribers())
            .sum::<usize>()
            >= n),
        "{n} subscribers never connected"
    );
}

/// The loop ran all its cycles and ended safe, the safe output written last, every sample
/// handed to iceoryx2.
fn assert_loop_untouched(r: &LoopRun, cycles: u64) {
    assert_eq!((r.out.final_state, r.out.cycles), (State::Safe, cycles));
    assert_ends_safe(&r.log);
    assert_eq!(r.publisher.samples_dropped_in_ring, 0, "{:?}", r.publisher);
    assert_eq!(r.publisher.send_failures, 0, "{:?}", r.publisher);
    assert_eq!(
        r.publisher.samples_published,
        cycles + 1,
        "and the final sample"
    );
}

/// One 3 s run with `rtd-log` attached and, if `stalled`, a subscriber that never reads.
fn run_beside_logger(stalled: bool) -> LoopRun {
    const CYCLES: u64 = 3000;
    let rig = RigGuard::new(if stalled { "stalled" } else { "base" });
    let node = node();
    let (run, (logger, stuck)) = run_loop(
        &rig.0,
        CYCLES,
        || {
            let logger = Logger::spawn(&rig.0, "log");
            let f = services::open::<Sample>(&node, &rig.0, "telemetry")
                .unwrap()
                .unwrap();
            let stuck = stalled.then(|| services::telemetry_subscriber(&f, &rig.0).unwrap());
            wait_subscribers(&rig.0, 1 + stalled as usize);
            // Let rtd-log read the schema and settle.
            std::thread::sleep(Duration::from_millis(300));
            (logger, stuck)
        },
        |_| {},
    );
    let (summary, _) = logger.finish();
    assert_loop_untouched(&run, CYCLES);
    assert_eq!(summary["lost"], 0, "rtd-log lost samples: {summary}");
    assert_eq!(summary["samples"], CYCLES + 1, "{summary}");
    if let Some(sub) = stuck {
        // It never read: its queue overflowed (safe overflow dropped the oldest), so it holds
        // the last 1024 samples only.
        let first = sub
            .receive()
            .unwrap()
            .expect("queued samples")
            .payload()
            .seq;
        assert!(first >= CYCLES + 1 - 1024, "first queued seq {first}");
    }
    run
}

/// A subscriber that never reads does not change the loop's wake-up latency or
/// compute time beyond noise, and `rtd-log` beside it loses nothing. Two 3 s runs at the same
/// time (so that both see the same load of a shared machine), one with the stalled subscriber,
/// one without. The bounds are loose, but far below what a loop that waited for the
/// subscriber would show: its queue (1024 samples) is full after ~1 s, and from then on every
/// cycle would block or overrun.
#[test]
fn a_subscriber_that_never_reads_changes_nothing_and_rtd_log_loses_nothing() {
    let with = std::thread::spawn(|| run_beside_logger(true));
    let base = run_beside_logger(false);
    let stalled = with.join().expect("the stalled run");
    let (base, stalled) = (&base, &stalled);
    eprintln!(
        "latency p50 {} → {} ns, p99 {} → {} ns, compute p99 {} → {} ns, overruns {} → {} (fifo {})",
        base.latency.p50,
        stalled.latency.p50,
        base.latency.p99,
        stalled.latency.p99,
        base.compute.p99,
        stalled.compute.p99,
        base.overruns,
        stalled.overruns,
        stalled.fifo
    );
    // A loop that waited for the subscriber would show it in its cycle body (the push into
    // the ring is timed in the compute time) and, once the subscriber's queue is full (~1 s),
    // as an overrun on nearly every cycle (~2000 here). Wake-up latency is compared at the
    // median: the loop does not touch the subscriber while it sleeps, and on a shared virtual
    // machine the tail of either run is set by the hypervisor (seen: p99 of 1–3 ms in either
    // run, at random); the p99 comparison is in rtd/benches/latency.sh.
    assert!(
        stalled.compute.p99 <= 3 * base.compute.p99 + 50_000,
        "compute p99 {} ns vs {} ns",
        stalled.compute.p99,
        base.compute.p99
    );
    assert!(
        stalled.latency.p50 <= 3 * base.latency.p50 + 50_000,
        "wake-up latency p50 {} ns with the stalled subscriber vs {} ns without",
        stalled.latency.p50,
        base.latency.p50
    );
    assert!(
        stalled.overruns <= base.overruns + 100,
        "{} overruns with the stalled subscriber, {} without",
        stalled.overruns,
        base.overruns
    );
}

/// `rtd-log` killed (SIGKILL) a second into the run and restarted half a second later: the
/// loop is untouched, the new logger resumes with the next samples, loses none from there and
/// reports what it missed.
#[test]
fn rtd_log_killed_and_restarted_mid_run_resumes_and_reports_the_gap() {
    const CYCLES: u64 = 4000;
    let rig = RigGuard::new("relog");
    let (run, second) = run_loop(
        &rig.0,
        CYCLES,
        || {
            let first = Logger::spawn(&rig.0, "first");
            wait_subscribers(&rig.0, 1);
            first
        },
        |first| {
            std::thread::sleep(Duration::from_millis(1000));
            nix::sys::signal::kill(
                nix::unistd::Pid::from_raw(first.child.id() as i32),
                nix::sys::signal::Signal::SIGKILL,
            )
            .unwrap();
            first.child.wait().unwrap();
            std::thread::sleep(Duration::from_millis(500));
            let second = Logger::spawn(&rig.0, "second");
            // Swap the restarted logger in; the killed one is dropped (its files removed).
            let _killed = std::mem::replace(first, second);
        },
    );
    assert_loop_untouched(&run, CYCLES);
    let (summary, text) = second.finish();
    let first_seq = summary["first_seq"].as_u64().unwrap();
    assert!(
        (1000..2000).contains(&first_seq),
        "resumed at seq {first_seq}"
    );
    assert_eq!(summary["last_seq"], CYCLES, "{summary}");
    assert_eq!(summary["lost"], 0, "{summary}");
    assert_eq!(summary["samples"], CYCLES - first_seq + 1, "{summary}");
    assert!(
        text.contains(&format!(
            "joined mid-run: seq 0..{} ({first_seq} samples) not seen",
            first_seq - 1
        )),
        "{text}"
    );
}

/// A flood of valid commands with malformed ones among it: the malformed are rejected with
/// their reasons and never reach the loop; the flood is bounded (the loop takes at most 4
/// commands a cycle, the queues drop what does not fit, answered `CommandDropped`); the loop
/// runs every cycle and ends safe.
#[test]
fn a_command_flood_with_malformed_commands_is_bounded_and_rejected() {
    const CYCLES: u64 = 1500;
    let rig = RigGuard::new("flood");
    let node = node();
    let (run, (_, answers)) = run_loop(
        &rig.0,
        CYCLES,
        || {
            let events = services::open::<Event>(&node, &rig.0, "events")
                .unwrap()
                .unwrap();
            let sub = events
                .subscriber_builder()
                .buffer_size(256)
                .create()
                .unwrap();
            (sub, Vec::new())
        },
        |(events, answers)| {
            let cmd = services::open::<Command>(&node, &rig.0, "command")
                .unwrap()
                .unwrap();
            let client = cmd.publisher_builder().create().unwrap();
            let bad = [
                Command {
                    kind: 42,
                    id: 1,
                    args: [0.0; 4],
                },
                Command::new(CommandKind::Reference, 2, [f64::NAN, 0.0, 0.0, 0.0]),
                Command::new(CommandKind::Reference, 3, [9.0, 0.0, 0.0, 0.0]),
                Command::new(CommandKind::PayloadOverride, 4, [-1.0, 0.0, 0.0, 0.0]),
                Command::new(CommandKind::Stop, 5, [f64::INFINITY, 0.0, 0.0, 0.0]),
            ];
            let drain = |answers: &mut Vec<Event>| {
                while let Some(e) = events.receive().unwrap() {
                    answers.push(*e.payload());
                }
            };
            for (i, c) in bad.iter().enumerate() {
                // 200 valid references back to back, then a malformed one: the command queue
                // (64) keeps the newest, so the flood's oldest are what it drops.
                for k in 0..200u32 {
                    let id = 1000 + i as u32 * 200 + k;
                    let target = 0.1 * ((k % 10) as f64);
                    client
                        .send_copy(Command::new(
                            CommandKind::Reference,
                            id,
                            [target, 0.0, 0.0, 0.0],
                        ))
                        .unwrap();
                }
                client.send_copy(*c).unwrap();
                std::thread::sleep(Duration::from_millis(20));
                drain(answers);
            }
            std::thread::sleep(Duration::from_millis(100));
            drain(answers);
        },
    );
    assert_loop_untouched(&run, CYCLES);
    let of = |kind: EventKind| answers.iter().filter(|e| e.kind == kind as u32).count() as u64;
    // Each malformed one answered with its reason.
    let reason = |id: u32| {
        answers
            .iter()
            .find(|e| e.command_id == id)
            .map(|e| (e.kind, e.reason_str().into_owned()))
    };
    for (id, want) in [
        (1, "unknown command kind 42"),
        (2, "not finite"),
        (3, "9 rad outside"),
        (4, "payload -1 kg outside"),
        (5, "not finite"),
    ] {
        let (kind, r) = reason(id).unwrap_or_else(|| panic!("command {id} not answered"));
        assert_eq!(kind, EventKind::CommandRejected as u32, "{id}: {r}");
        assert!(r.contains(want), "command {id}: {r}");
    }
    assert_eq!(run.publisher.commands_rejected, 5, "{:?}", run.publisher);
    // The flood: everything the publisher received was either accepted or dropped, answered.
    let p = &run.publisher;
    assert!(p.commands_accepted >= 16, "{p:?}");
    assert_eq!(of(EventKind::CommandAccepted), p.commands_accepted);
    assert_eq!(of(EventKind::CommandDropped), p.commands_dropped);
    assert!(p.commands_accepted + p.commands_dropped <= 1000, "{p:?}");
}

/// `rtd --sim` run twice (a clean exit, then a new start, as `rtd.service` restarts it) under
/// one `rtd-log`: two run files, each read whole with its time increasing, each with the
/// events of its own run beside it. The old logger appended the second run to the first file
/// with time back at 0, and the reader refused the file.
#[test]
fn an_rtd_restart_under_one_rtd_log_starts_a_new_run_file() {
    let rig = RigGuard::new("rtdrestart");
    let dir = std::env::temp_dir().join(format!("fault-matrix-rtdrestart-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    struct Clean(PathBuf);
    impl Drop for Clean {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
    let _clean = Clean(dir.clone());
    let ctl = dir.join("ctl.bin");
    ctl::save(&ctl, &bound_artifact(0.5, 1.0)).unwrap();
    let csv = dir.join("run.csv");
    let json = dir.join("s.json");
    let mut logger = Proc::new(env!("CARGO_BIN_EXE_rtd-log"))
        .args(["--rig", &rig.0, "--duration", "60", "-o"])
        .arg(&csv)
        .arg("--summary-json")
        .arg(&json)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    for run in 0..2 {
        let mut rtd = Proc::new(env!("CARGO_BIN_EXE_rtd"));
        rtd.arg("--controller")
            .arg(&ctl)
            .arg("--sim")
            .arg(rig_file())
            .args(["--allow-non-rt", "--duration", "0.5"])
            .args(["--wait-for-subscribers", "1", "--telemetry-name", &rig.0])
            .arg("--state-dir")
            .arg(dir.join("state"))
            .arg("--lock-dir")
            .arg(dir.join("lock"));
        if nix::unistd::geteuid().is_root() {
            rtd.arg("--allow-root");
        }
        let out = rtd.output().unwrap();
        assert!(
            out.status.success(),
            "rtd run {run}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    std::thread::sleep(Duration::from_millis(300));
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(logger.id() as i32),
        nix::sys::signal::Signal::SIGTERM,
    )
    .unwrap();
    assert!(logger.wait().unwrap().success());

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(summary["restarts"], 1, "{summary}");
    assert_eq!(summary["lost"], 0, "{summary}");
    for (file, events) in [
        ("run.csv", "run.events.jsonl"),
        ("run.1.csv", "run.1.events.jsonl"),
    ] {
        let run = ctl::run::Run::read(&dir.join(file)).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            run.len() >= 500 && run.cut.is_none(),
            "{file}: {} rows",
            run.len()
        );
        assert_eq!(run.time()[0], 0.0, "{file} starts its run at t = 0");
        let text = std::fs::read_to_string(dir.join(events)).unwrap();
        assert!(
            text.lines().any(|l| l.contains("\"state\":\"safe\"")),
            "{events}: the run's end is recorded: {text}"
        );
    }
    assert!(!dir.join("run.2.csv").exists());
}
