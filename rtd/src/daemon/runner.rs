//! Steps 2 to 10 of the start-up and the run itself, for any backend and law.

use super::loop_thread::{self, Order, Report};
use super::{DaemonError, Port, RtOptions, RunSummary, Step, StepReport, degrade, log_step};
use crate::io::Backend;
use crate::looping::{
    Law, LoopConfig, NullTelemetry, Observer, Pacing, SafeOutput, Shared, StatsJson,
};
use crate::rt::{self, SetupError};
use crate::state::State;
use crate::supervisor::{Notifier, Reporter, StatsReport, Supervisor, SupervisorConfig};
use crate::telemetry::{self, CommandLimits, Event, EventKind, EventSender, TelemetryConfig};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

/// The supervisor's reporter in the daemon: logs once a second and publishes an info event.
struct DaemonReporter {
    events: Option<EventSender>,
}

impl Reporter for DaemonReporter {
    fn stats(&mut self, r: &StatsReport) {
        // Counted since the first cycle: a page fault or involuntary switch in steady state is a
        // real-time defect worth seeing.
        let (minflt, nivcsw) = r.since_first_cycle.or(r.usage).map_or((0, 0), |u| {
            (u.minor_faults + u.major_faults, u.involuntary_switches)
        });
        tracing::debug!(
            cycles = r.cycles,
            overruns = r.overruns,
            latency_p99_ns = r.latency_ns.p99,
            latency_max_ns = r.latency_ns.max,
            compute_p99_ns = r.compute_ns.p99,
            page_faults = minflt,
            involuntary_switches = nivcsw,
            "loop statistics"
        );
        if let Some(ev) = &self.events {
            let mut e = Event::new(EventKind::Info, State::Running, 0, r.cycles, "");
            e.set_reason_fmt(format_args!(
                "stats c={} o={} l99={}us l={}us c99={}us pf={} iv={}",
                r.cycles,
                r.overruns,
                r.latency_ns.p99 / 1000,
                r.latency_ns.max / 1000,
                r.compute_ns.p99 / 1000,
                minflt,
                nivcsw
            ));
            ev.send(e);
        }
    }

    fn stalled(&mut self, forced: Option<bool>) {
        tracing::error!(
            ?forced,
            "loop stalled: safe output forced, loop asked to stop"
        );
    }
}

/// Steps 2 (report) to 10 and the run, for any backend and law (tests use doubles).
///
/// `steps` holds the reports of what the caller did before (step 1); `backend_detail` is the
/// report line of step 2.
#[allow(clippy::too_many_arguments)]
pub fn run_with<B, L, O>(
    art: &ctl::Artifact,
    law: L,
    backend: B,
    safe: Option<Arc<dyn SafeOutput>>,
    backend_detail: String,
    steps: Vec<StepReport>,
    opts: &RtOptions,
    observer: O,
) -> Result<RunSummary, DaemonError>
where
    B: Backend + 'static,
    L: Law + 'static,
    O: Observer + Send + 'static,
{
    run_with_port(
        art,
        law,
        backend,
        safe,
        backend_detail,
        steps,
        opts,
        observer,
        None,
    )
}

/// As [`run_with`], with a caller's telemetry port instead of iceoryx2 (tests record with it).
#[allow(clippy::too_many_arguments)]
pub fn run_with_port<B, L, O>(
    art: &ctl::Artifact,
    law: L,
    backend: B,
    safe: Option<Arc<dyn SafeOutput>>,
    backend_detail: String,
    mut steps: Vec<StepReport>,
    opts: &RtOptions,
    observer: O,
    custom_port: Option<Box<dyn crate::looping::TelemetryPort>>,
) -> Result<RunSummary, DaemonError>
where
    B: Backend + 'static,
    L: Law + 'static,
    O: Observer + Send + 'static,
{
    let push = |steps: &mut Vec<StepReport>, s: StepReport| {
        log_step(&s);
        steps.push(s);
    };
    // 2. Backend opened by the caller: check it against the controller.
    let names = |v: &[ctl::Signal]| {
        v.iter()
            .map(|s| s.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if backend.n_measurements() != art.measurements.len() {
        return Err(DaemonError::Mismatch {
            what: "measurements",
            expected: art.measurements.len(),
            got: backend.n_measurements(),
            names: names(&art.measurements),
        });
    }
    if backend.n_outputs() != art.inputs.len() {
        return Err(DaemonError::Mismatch {
            what: "inputs",
            expected: art.inputs.len(),
            got: backend.n_outputs(),
            names: names(&art.inputs),
        });
    }
    push(
        &mut steps,
        StepReport::ok(Step::OpenBackend, backend_detail),
    );

    // 3. Preallocate.
    let period_ns = ctl::runner::period_ns(art.ts);
    let mut cfg = LoopConfig::new(period_ns);
    cfg.pacing = if opts.fast {
        Pacing::Fast
    } else {
        Pacing::RealTime
    };
    cfg.max_cycles = opts.duration.map(|d| cfg.cycles_for(d));
    cfg.autostart = !opts.wait_for_start;
    cfg.overrun = opts.overrun;
    cfg.stuck_samples = opts.stuck_samples;
    let cpu = opts.cpu.or_else(|| rt::isolated_cpus().first().copied());
    cfg.cpu = if opts.fast { None } else { cpu };
    cfg.priority = if opts.fast { None } else { Some(opts.priority) };
    let shared = Arc::new(Shared::default());
    let lp =
        crate::looping::RtLoop::new(cfg.clone(), backend.n_measurements(), backend.n_outputs());
    push(
        &mut steps,
        StepReport::ok(
            Step::Preallocate,
            format!(
                "period {} µs, {} cycles",
                period_ns / 1000,
                cfg.max_cycles.map_or("unbounded".into(), |c| c.to_string())
            ),
        ),
    );

    let allow = opts.allow_non_rt;
    let rt_step = |steps: &mut Vec<StepReport>,
                   step: Step,
                   r: Result<String, SetupError>|
     -> Result<(), DaemonError> {
        let s = degrade(step, r, allow).map_err(DaemonError::Setup)?;
        log_step(&s);
        steps.push(s);
        Ok(())
    };
    // 4. Lock memory.
    if opts.fast {
        push(&mut steps, StepReport::skipped(Step::LockMemory, "--fast"));
    } else {
        rt::tune_malloc();
        rt_step(
            &mut steps,
            Step::LockMemory,
            rt::lock_memory().map(|_| "all current and future pages".into()),
        )?;
    }
    // 5. Prefault: heap here, stack on the loop thread (spawned now, it waits for orders).
    let heap = rt::prefault_heap(16 << 20).map(|_| "16 MiB heap".to_string());
    let heap_detail = match heap {
        Ok(d) => d,
        Err(e) => return Err(DaemonError::Setup(e)),
    };
    let th = loop_thread::spawn(lp, backend, law, shared.clone(), observer)
        .map_err(|e| DaemonError::Thread(format!("spawning the loop thread: {e}")))?;
    let tid = match th.reports.recv() {
        Ok(Report::StackPrefaulted { tid }) => tid,
        _ => {
            return Err(DaemonError::Thread(
                "the loop thread ended during start-up".into(),
            ));
        }
    };
    push(
        &mut steps,
        StepReport::ok(
            Step::Prefault,
            format!(
                "{heap_detail}, {} KiB loop stack (tid {tid})",
                loop_thread::PREFAULT_STACK_BYTES >> 10
            ),
        ),
    );
    let abort = |th: &loop_thread::LoopThread, e: DaemonError| {
        let _ = th.orders.send(Order::Abort);
        e
    };
    // 6. PM QoS.
    let _dma = if opts.fast {
        push(
            &mut steps,
            StepReport::skipped(Step::CpuDmaLatency, "--fast"),
        );
        None
    } else {
        match rt::hold_cpu_dma_latency(0) {
            Ok(h) => {
                push(
                    &mut steps,
                    StepReport::ok(Step::CpuDmaLatency, "held at 0 µs while running"),
                );
                Some(h)
            }
            Err(e) => {
                rt_step(&mut steps, Step::CpuDmaLatency, Err(e)).map_err(|e| abort(&th, e))?;
                None
            }
        }
    };
    // 7, 8. Pin and SCHED_FIFO, on the loop thread.
    let _ = th.orders.send(Order::Setup {
        cpu: cfg.cpu,
        priority: cfg.priority,
    });
    let setup = match th.reports.recv() {
        Ok(Report::Setup(s)) => s,
        _ => {
            return Err(DaemonError::Thread(
                "the loop thread ended during start-up".into(),
            ));
        }
    };
    match (setup.pin, cfg.cpu) {
        (Some(r), Some(c)) => {
            let pinned = r.map(|_| match rt::keep_off_cpu(c) {
                Some(rest) => format!("CPU {c}; the other threads on CPUs {rest:?}"),
                None => format!("CPU {c} (shared with the other threads: no other CPU)"),
            });
            rt_step(&mut steps, Step::PinCpu, pinned).map_err(|e| abort(&th, e))?
        }
        _ if opts.fast => push(&mut steps, StepReport::skipped(Step::PinCpu, "--fast")),
        _ => push(
            &mut steps,
            StepReport::skipped(Step::PinCpu, "no --cpu and no isolated CPU: not pinned"),
        ),
    }
    match setup.fifo {
        Some(r) => rt_step(
            &mut steps,
            Step::SchedFifo,
            r.map(|_| format!("priority {}", opts.priority)),
        )
        .map_err(|e| abort(&th, e))?,
        None => push(
            &mut steps,
            StepReport::skipped(Step::SchedFifo, "--fast: normal priority"),
        ),
    }
    // 9. Telemetry.
    let (tel_thread, port) = match (custom_port, &opts.telemetry_rig) {
        (Some(p), _) => {
            push(
                &mut steps,
                StepReport::skipped(Step::Telemetry, "caller's telemetry port"),
            );
            (None, Port::Custom(p))
        }
        (None, Some(rig)) => {
            let limits = match &opts.guards {
                Some(g) => CommandLimits::new(art, g),
                None => CommandLimits::from_artifact(art),
            };
            let mut tc = TelemetryConfig::new(rig.clone(), limits);
            let mut header = ctl::run::RunSchema::from_artifact(art).header();
            for note in &opts.run_notes {
                header.push_str("\n#");
                header.push_str(note);
            }
            tc.csv_header = Some(header);
            let (t, rt_port) = telemetry::start(&tc).map_err(|e| abort(&th, e.into()))?;
            let c = t.cleanup_report();
            push(
                &mut steps,
                StepReport::ok(
                    Step::Telemetry,
                    format!("services flexarm/{rig}/*; dead nodes cleaned: {c:?}"),
                ),
            );
            (Some(t), Port::Ice(rt_port))
        }
        (None, None) => {
            push(
                &mut steps,
                StepReport::skipped(Step::Telemetry, "telemetry off"),
            );
            (None, Port::Null(NullTelemetry))
        }
    };
    // 10. Arm: signals, supervisor, go.
    crate::signals::install().map_err(|e| {
        abort(
            &th,
            DaemonError::Thread(format!("installing signal handlers: {e}")),
        )
    })?;
    let notifier = match Notifier::from_env() {
        Some(Ok(n)) => Some(n),
        Some(Err(e)) => {
            tracing::warn!("NOTIFY_SOCKET set but unusable: {e}");
            None
        }
        None => None,
    };
    let waited = match (&tel_thread, opts.wait_for_subscribers) {
        (Some(t), n) if n > 0 => {
            let seen = t.wait_for_subscribers(n, opts.subscriber_timeout, || {
                crate::signals::received().is_some()
            });
            if seen < n {
                tracing::warn!(
                    "{seen} of {n} telemetry subscribers after {:?}: running anyway; the late ones miss the first samples",
                    opts.subscriber_timeout
                );
            }
            format!("; {seen} of {n} telemetry subscribers connected")
        }
        _ => String::new(),
    };
    let sup_cfg = SupervisorConfig::for_period(Duration::from_nanos(period_ns));
    let stall_timeout = sup_cfg.stall_timeout;
    let reporter = Box::new(DaemonReporter {
        events: tel_thread.as_ref().map(|t| t.event_sender()),
    });
    let sup =
        Supervisor::spawn(shared.clone(), safe, sup_cfg, notifier, reporter).map_err(|e| {
            abort(
                &th,
                DaemonError::Thread(format!("spawning the supervisor: {e}")),
            )
        })?;
    push(
        &mut steps,
        StepReport::ok(
            Step::Arm,
            format!(
                "supervisor stall timeout {} ms{waited}",
                stall_timeout.as_millis()
            ),
        ),
    );
    let _ = th.orders.send(Order::Run(port));

    // Wait for the loop; if it stalled and does not come back, give up (the safe output was
    // forced by the supervisor) and let the process end.
    let grace = (stall_timeout * 10).max(Duration::from_secs(1));
    let mut stalled_since = None;
    let outcome = loop {
        match th.reports.recv_timeout(Duration::from_millis(50)) {
            Ok(Report::Done(o)) => break o,
            Ok(_) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                let rep = sup.stop();
                return Err(DaemonError::LoopDied(format!("{rep:?}")));
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if sup.stalled() {
                    let since = *stalled_since.get_or_insert_with(std::time::Instant::now);
                    if since.elapsed() > grace {
                        let rep = sup.stop();
                        return Err(DaemonError::Stalled(format!("forced: {:?}", rep.stall)));
                    }
                }
            }
        }
    };
    let _ = th.handle.join();
    let supervisor = sup.stop();
    if let Some(t) = tel_thread {
        match t.shutdown() {
            Ok(ps) => tracing::info!(?ps, "telemetry publisher stopped"),
            Err(e) => tracing::warn!("telemetry publisher: {e}"),
        }
    }
    let stats = StatsJson::new(&shared.stats, outcome.final_state);
    if let Some(path) = &opts.stats_json {
        write_stats(path, &stats)?;
    }
    Ok(RunSummary {
        steps,
        outcome,
        stats,
        supervisor,
    })
}

/// Writes `--stats-json`.
pub fn write_stats(path: &Path, stats: &StatsJson) -> Result<(), DaemonError> {
    let text = serde_json::to_string_pretty(stats).map_err(|e| DaemonError::StatsJson {
        path: path.into(),
        what: e.to_string(),
    })?;
    std::fs::write(path, text + "\n").map_err(|e| DaemonError::StatsJson {
        path: path.into(),
        what: e.to_string(),
    })
}
