//! The periodic loop itself.
//!
//! Each cycle: sleep until the absolute deadline → read every input → take pending commands →
//! stop if asked → compute (the controller in `running`, the safe output in `armed`) → write
//! the outputs → record wake-up latency and compute time → publish the sample → next deadline
//! (skipping whole periods after an overrun, see [`next_deadline`]) → apply the overrun policy.
//! On every way out the safe output is written last. Nothing here allocates, locks, logs or
//! makes a syscall other than the clock wait and what the backend's I/O needs.

use super::clock::{Clock, next_deadline};
use super::config::{LoopConfig, Pacing};
use super::overrun::{OverrunTracker, Trip};
use super::ports::{Law, Observer, TelemetryPort};
use super::shared::Shared;
use super::stuck::StuckDetector;
use crate::io::{Backend, IoFault};
use crate::state::{State, StopReason, fault};
use crate::telemetry::{Command, CommandKind, Event, EventKind, MAX_U, MAX_Y, Sample};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outcome {
    /// Cycles completed (samples published before the final one).
    pub cycles: u64,
    /// `Safe` or `Fault`.
    pub final_state: State,
    /// The fault word (0 if none).
    pub fault: u32,
    /// Why it stopped when it was not a fault.
    pub stop: StopReason,
    /// Whether the final `write_safe` succeeded.
    pub safe_ok: bool,
}

/// The loop with its preallocated buffers.
#[derive(Debug, Clone)]
pub struct RtLoop {
    cfg: LoopConfig,
    y: Vec<f64>,
    u: Vec<f64>,
    sample: Sample,
    tracker: OverrunTracker,
    stuck: StuckDetector,
    seq: u64,
    /// Controller time of the next cycle, ns since the first deadline (the final sample's time).
    next_t_ns: u64,
    state: State,
}

/// Why a cycle ended the loop.
enum Exit {
    Stop,
    Fault(u32, Event),
}

impl RtLoop {
    /// Allocates everything for `n_y` measurements and `n_u` outputs.
    pub fn new(cfg: LoopConfig, n_y: usize, n_u: usize) -> Self {
        let tracker = OverrunTracker::new(cfg.overrun);
        let stuck = StuckDetector::new(cfg.stuck_samples, n_y);
        RtLoop {
            cfg,
            y: vec![0.0; n_y],
            u: vec![0.0; n_u],
            sample: Sample::zeroed(),
            tracker,
            stuck,
            seq: 0,
            next_t_ns: 0,
            state: State::Idle,
        }
    }

    pub fn config(&self) -> &LoopConfig {
        &self.cfg
    }

    fn set_state<T: TelemetryPort + ?Sized>(
        &mut self,
        shared: &Shared,
        tel: &mut T,
        to: State,
        fault: u32,
        why: &str,
    ) {
        if shared.state.transition(to) {
            self.state = to;
            tel.push_event(Event::new(
                EventKind::StateChanged,
                to,
                fault,
                self.seq,
                why,
            ));
        }
    }

    /// Runs until stopped or faulted; always writes the safe output before returning.
    pub fn run<C, B, L, T, O>(
        &mut self,
        clock: &mut C,
        io: &mut B,
        law: &mut L,
        tel: &mut T,
        shared: &Shared,
        obs: &mut O,
    ) -> Outcome
    where
        C: Clock + ?Sized,
        B: Backend + ?Sized,
        L: Law + ?Sized,
        T: TelemetryPort + ?Sized,
        O: Observer + ?Sized,
    {
        self.set_state(shared, tel, State::Armed, 0, "armed");
        obs.armed();
        let exit = self.cycles(clock, io, law, tel, shared);
        obs.finished();
        let (mut word, mut ev) = match exit {
            Exit::Stop => (0, None),
            Exit::Fault(w, e) => (w, Some(e)),
        };
        let stop = shared.stop_reason();
        // A fault raised from outside (the supervisor's stall detection) ends in fault too.
        let external = shared.fault();
        if word == 0 && external != 0 {
            word = external;
            ev = Some(Event::new(
                EventKind::Fault,
                State::Fault,
                word,
                self.seq,
                "stalled: safe output forced by the supervisor",
            ));
        }
        if word == 0 {
            self.set_state(shared, tel, State::Stopping, 0, stop.name());
        }
        // The safe output, whatever happened; then a final sample showing it.
        let safe_ok = io.write_safe().is_ok();
        if !safe_ok {
            word |= fault::SAFE_OUTPUT;
            ev.get_or_insert_with(|| {
                Event::new(
                    EventKind::Fault,
                    State::Fault,
                    word,
                    self.seq,
                    "safe output failed",
                )
            });
        }
        if word != 0 {
            shared.add_fault(word);
            if let Some(mut e) = ev {
                e.fault = word;
                e.state = State::Fault as u32;
                e.seq = self.seq;
                tel.push_event(e);
            }
            self.set_state(shared, tel, State::Fault, word, "fault");
        } else {
            self.set_state(shared, tel, State::Safe, 0, "safe output written");
        }
        self.u.fill(0.0);
        let (t, overruns) = (self.next_t_ns, shared.stats.overruns());
        self.publish(tel, t, 0, 0, word, overruns, law);
        Outcome {
            cycles: self.seq,
            final_state: self.state,
            fault: word,
            stop,
            safe_ok,
        }
    }

    fn cycles<C, B, L, T>(
        &mut self,
        clock: &mut C,
        io: &mut B,
        law: &mut L,
        tel: &mut T,
        shared: &Shared,
    ) -> Exit
    where
        C: Clock + ?Sized,
        B: Backend + ?Sized,
        L: Law + ?Sized,
        T: TelemetryPort + ?Sized,
    {
        let period = self.cfg.period_ns;
        let realtime = self.cfg.pacing == Pacing::RealTime;
        let first = clock.now() + period;
        let mut deadline = first;
        let mut last_overrun_event = 0u64;
        let mut overruns_unreported = 0u64;
        let mut skipped_unreported = 0u64;
        loop {
            if realtime && let Err(errno) = clock.sleep_until(deadline) {
                let mut e = Event::new(EventKind::Fault, State::Fault, fault::CLOCK, self.seq, "");
                e.set_reason_fmt(format_args!("clock_nanosleep failed: errno {errno}"));
                return Exit::Fault(fault::CLOCK, e);
            }
            let wake = clock.now();
            let latency = if realtime {
                wake.saturating_sub(deadline)
            } else {
                0
            };
            if let Err(f) = io.read(&mut self.y) {
                return Exit::Fault(fault::io(f), io_event(f, self.seq, "read"));
            }
            if let Some(k) = self.stuck.check(&self.y) {
                let mut e = Event::new(EventKind::Fault, State::Fault, fault::STUCK, self.seq, "");
                e.set_reason_fmt(format_args!(
                    "measurement {k} stuck at {} for {} samples",
                    self.y[k],
                    self.stuck.limit()
                ));
                return Exit::Fault(fault::STUCK, e);
            }
            for _ in 0..self.cfg.commands_per_cycle {
                match tel.poll_command() {
                    Some(c) => self.command(&c, law, tel, shared),
                    None => break,
                }
            }
            if shared.stop_reason() != StopReason::None || shared.forced_safe() {
                return Exit::Stop;
            }
            if self.state == State::Armed && self.cfg.autostart && self.seq == 0 {
                law.start(&self.y);
                self.set_state(shared, tel, State::Running, 0, "autostart");
            }
            if self.state == State::Running {
                let t = ctl::runner::controller_time(deadline - first);
                if let Err(w) = law.step(t, &self.y, &mut self.u) {
                    let mut e = Event::new(EventKind::Fault, State::Fault, w, self.seq, "");
                    law.fault_reason(&mut e);
                    return Exit::Fault(w, e);
                }
            } else {
                self.u.fill(0.0);
            }
            // The supervisor may have forced the safe output meanwhile: never overwrite it.
            if shared.forced_safe() {
                return Exit::Stop;
            }
            if let Err(f) = io.write(&self.u) {
                return Exit::Fault(fault::io(f), io_event(f, self.seq, "write"));
            }
            let end = clock.now();
            let compute = end - wake;
            shared.stats.record_cycle(latency, compute);
            let t_ns = deadline - first;
            self.next_t_ns = t_ns + period;
            self.publish(tel, t_ns, latency, compute, 0, shared.stats.overruns(), law);
            self.seq += 1;
            shared.beat(self.seq);
            if self.cfg.max_cycles.is_some_and(|m| self.seq >= m) {
                shared.request_stop(StopReason::Duration);
                return Exit::Stop;
            }
            if !realtime {
                deadline += period;
                continue;
            }
            let done = clock.now();
            let (next, skipped) = next_deadline(deadline, period, done);
            deadline = next;
            let overran = skipped > 0;
            if overran {
                // The rig moved on meanwhile; a simulated one is told to (bounded work).
                io.elapse(skipped);
                shared.stats.record_overrun(skipped);
                overruns_unreported += 1;
                skipped_unreported += skipped;
            }
            if overruns_unreported > 0
                && done - last_overrun_event >= self.cfg.overrun_event_interval_ns
            {
                let mut e = Event::new(EventKind::Overrun, self.state, 0, self.seq, "");
                e.set_reason_fmt(format_args!(
                    "{overruns_unreported} overrun(s), {skipped_unreported} period(s) skipped"
                ));
                tel.push_event(e);
                last_overrun_event = done;
                overruns_unreported = 0;
                skipped_unreported = 0;
            }
            if let Some(trip) = self.tracker.record(done, overran) {
                let mut e =
                    Event::new(EventKind::Fault, State::Fault, fault::OVERRUN, self.seq, "");
                match trip {
                    Trip::Consecutive(n) => {
                        e.set_reason_fmt(format_args!("overrun policy: {n} consecutive"))
                    }
                    Trip::PerSecond(m) => {
                        e.set_reason_fmt(format_args!("overrun policy: {m} within 1 s"))
                    }
                }
                return Exit::Fault(fault::OVERRUN, e);
            }
        }
    }

    fn command<L, T>(&mut self, c: &Command, law: &mut L, tel: &mut T, shared: &Shared)
    where
        L: Law + ?Sized,
        T: TelemetryPort + ?Sized,
    {
        let reject = |tel: &mut T, state, seq, why: &str| {
            let mut e = Event::new(EventKind::CommandRejected, state, 0, seq, why);
            e.command_id = c.id;
            tel.push_event(e);
        };
        match c.kind() {
            Some(CommandKind::Start) if self.state == State::Armed => {
                law.start(&self.y);
                self.set_state(shared, tel, State::Running, 0, "start command");
            }
            Some(CommandKind::Start) => reject(tel, self.state, self.seq, "start: not armed"),
            Some(CommandKind::Stop) => shared.request_stop(StopReason::Command),
            Some(kind) => match law.command(c) {
                Ok(()) => {
                    tel.push_event(applied(kind, c, self.state, self.seq));
                }
                Err(why) => reject(tel, self.state, self.seq, why),
            },
            None => reject(tel, self.state, self.seq, "unknown command kind"),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn publish<T, L>(
        &mut self,
        tel: &mut T,
        t_ns: u64,
        latency: u64,
        compute: u64,
        word: u32,
        overruns: u64,
        law: &L,
    ) where
        T: TelemetryPort + ?Sized,
        L: Law + ?Sized,
    {
        let s = &mut self.sample;
        s.seq = self.seq;
        s.t_ns = t_ns;
        s.wakeup_latency_ns = latency as i64;
        s.compute_ns = compute.min(u32::MAX as u64) as u32;
        s.overruns = overruns;
        s.fault = word;
        s.state = self.state as u8;
        let ny = self.y.len().min(MAX_Y);
        let nu = self.u.len().min(MAX_U);
        s.n_y = ny as u8;
        s.n_u = nu as u8;
        s.y[..ny].copy_from_slice(&self.y[..ny]);
        s.u[..nu].copy_from_slice(&self.u[..nu]);
        law.fill(s);
        tel.push_sample(s);
    }
}

/// The record of a command the law took, with its arguments exactly (shortest round-trip text,
/// ended by `;` so that a cut reason is told from a whole one).
fn applied(kind: CommandKind, c: &Command, state: State, seq: u64) -> Event {
    let mut e = Event::new(EventKind::CommandApplied, state, 0, seq, "");
    e.command_id = c.id;
    let [a, b, ..] = c.args;
    match kind {
        CommandKind::Reference => e.set_reason_fmt(format_args!("reference {a:?} {b:?};")),
        CommandKind::PayloadOverride => e.set_reason_fmt(format_args!("payload_override {a:?};")),
        k => e.set_reason_fmt(format_args!("{};", k.name())),
    }
    e
}

fn io_event(f: IoFault, seq: u64, what: &str) -> Event {
    let mut e = Event::new(EventKind::Fault, State::Fault, fault::io(f), seq, "");
    e.set_reason_fmt(format_args!("{what}: {f}"));
    e
}
