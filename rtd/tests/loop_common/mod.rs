//! Test doubles shared by the loop_*, daemon_* and rt_* tests: a fake clock, a recording
//! double-integrator backend, a PD law, recording telemetry.
#![allow(dead_code)]

use rtd::io::{Backend, IoFault};
use rtd::looping::{Clock, Law, SafeOutput, TelemetryPort};
use rtd::telemetry::{Command, Event, EventKind, Sample};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// What a backend saw, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Op {
    Read,
    Write(Vec<f64>),
    WriteSafe,
    /// The supervisor's independent safe path.
    ForcedSafe,
    /// `Backend::elapse(periods)`: periods skipped after an overrun.
    Elapse(u64),
}

pub type Log = Arc<Mutex<Vec<Op>>>;

pub fn new_log() -> Log {
    Arc::new(Mutex::new(Vec::with_capacity(1 << 16)))
}

/// Virtual time shared by the fake clock and the backend (which advances it to model compute
/// time).
#[derive(Debug, Default)]
pub struct VTime(pub AtomicU64);

impl VTime {
    pub fn get(&self) -> u64 {
        self.0.load(Ordering::SeqCst)
    }
    pub fn advance(&self, ns: u64) {
        self.0.fetch_add(ns, Ordering::SeqCst);
    }
}

/// A clock over [`VTime`]: sleeping jumps to the deadline; optionally answers EINTR.
pub struct FakeClock {
    pub time: Arc<VTime>,
    /// Every deadline passed to `sleep_until`, one entry per call (retries included).
    pub sleeps: Vec<u64>,
    /// Answer EINTR this many times at the sleep of cycle `eintr_at`.
    pub eintr_at: Option<(usize, u32)>,
    cycle: usize,
    last_deadline: u64,
}

impl FakeClock {
    pub fn new(time: Arc<VTime>) -> Self {
        FakeClock {
            time,
            sleeps: Vec::new(),
            eintr_at: None,
            cycle: 0,
            last_deadline: u64::MAX,
        }
    }

    /// The distinct deadlines slept for, in order.
    pub fn deadlines(&self) -> Vec<u64> {
        let mut d = self.sleeps.clone();
        d.dedup();
        d
    }
}

impl Clock for FakeClock {
    fn now(&mut self) -> u64 {
        self.time.get()
    }

    fn sleep_until(&mut self, deadline: u64) -> Result<(), i32> {
        if deadline != self.last_deadline {
            self.last_deadline = deadline;
            self.cycle += 1;
        }
        // The loop must retry EINTR itself: this clock hands it straight back, like the
        // syscall would, and counts the retries through `sleeps`.
        rtd::looping::retry_eintr(|| {
            self.sleeps.push(deadline);
            if let Some((at, n)) = &mut self.eintr_at
                && self.cycle == *at
                && *n > 0
            {
                *n -= 1;
                return libc::EINTR;
            }
            let t = self.time.get();
            if t < deadline {
                self.time.0.store(deadline, Ordering::SeqCst);
            }
            0
        })
    }
}

/// A double integrator (position, velocity) behind a recording backend, with fault and stall
/// injection and virtual compute time.
pub struct Plant {
    pub pos: f64,
    pub vel: f64,
    pub dt: f64,
    pub log: Log,
    pub cycle: u64,
    pub read_fault_at: Option<u64>,
    pub write_fault_at: Option<u64>,
    /// Sleep (real time) inside read at this cycle.
    pub stall_at: Option<(u64, Duration)>,
    /// Virtual compute time per cycle (advanced in write).
    pub vtime: Option<(Arc<VTime>, ComputeTime)>,
}

/// Virtual compute time of a cycle, ns, from the cycle number.
pub type ComputeTime = Box<dyn FnMut(u64) -> u64 + Send>;

impl Plant {
    pub fn new(dt: f64, log: Log) -> Self {
        Plant {
            pos: 1.0,
            vel: 0.0,
            dt,
            log,
            cycle: 0,
            read_fault_at: None,
            write_fault_at: None,
            stall_at: None,
            vtime: None,
        }
    }
}

impl Backend for Plant {
    fn n_measurements(&self) -> usize {
        2
    }
    fn n_outputs(&self) -> usize {
        1
    }
    fn read(&mut self, y: &mut [f64]) -> Result<(), IoFault> {
        self.log.lock().unwrap().push(Op::Read);
        if let Some((at, d)) = self.stall_at
            && self.cycle == at
        {
            std::thread::sleep(d);
        }
        if self.read_fault_at == Some(self.cycle) {
            return Err(IoFault::Read);
        }
        y[0] = self.pos;
        y[1] = self.vel;
        Ok(())
    }
    fn write(&mut self, u: &[f64]) -> Result<(), IoFault> {
        if self.write_fault_at == Some(self.cycle) {
            return Err(IoFault::Write);
        }
        self.log.lock().unwrap().push(Op::Write(u.to_vec()));
        self.vel += u[0] * self.dt;
        self.pos += self.vel * self.dt;
        if let Some((t, f)) = &mut self.vtime {
            t.advance(f(self.cycle));
        }
        self.cycle += 1;
        Ok(())
    }
    fn write_safe(&mut self) -> Result<(), IoFault> {
        self.log.lock().unwrap().push(Op::WriteSafe);
        Ok(())
    }
    fn elapse(&mut self, periods: u64) {
        self.log.lock().unwrap().push(Op::Elapse(periods));
    }
}

/// The supervisor's safe path of a [`Plant`]: logs [`Op::ForcedSafe`].
pub struct PlantSafe(pub Log);

impl SafeOutput for PlantSafe {
    fn force_safe(&self) -> Result<(), IoFault> {
        self.0.lock().unwrap().push(Op::ForcedSafe);
        Ok(())
    }
}

/// u = −kp·(pos − r) − kd·vel with r = 0, optionally failing at a step.
pub struct Pd {
    pub steps: u64,
    pub fail_at: Option<u64>,
    pub target: f64,
}

impl Pd {
    pub fn new() -> Self {
        Pd {
            steps: 0,
            fail_at: None,
            target: 0.0,
        }
    }
}

impl Law for Pd {
    fn step(&mut self, _t: f64, y: &[f64], u: &mut [f64]) -> Result<(), u32> {
        self.steps += 1;
        if self.fail_at == Some(self.steps) {
            u[0] = 0.0;
            return Err(rtd::state::fault::JOINT_OUT_OF_RANGE);
        }
        u[0] = -40.0 * (y[0] - self.target) - 8.0 * y[1];
        Ok(())
    }

    fn command(&mut self, c: &Command) -> Result<(), &'static str> {
        match c.kind() {
            Some(rtd::telemetry::CommandKind::Reference) => {
                self.target = c.args[0];
                Ok(())
            }
            _ => Err("pd: unsupported"),
        }
    }
}

/// Telemetry that records everything and serves queued commands.
#[derive(Clone, Default)]
pub struct RecTel {
    pub samples: Arc<Mutex<Vec<Sample>>>,
    pub events: Arc<Mutex<Vec<Event>>>,
    pub commands: Arc<Mutex<VecDeque<(u64, Command)>>>,
    pub seen: Arc<AtomicU64>,
}

impl RecTel {
    pub fn events_of(&self, kind: EventKind) -> Vec<Event> {
        self.events
            .lock()
            .unwrap()
            .iter()
            .filter(|e| e.kind == kind as u32)
            .copied()
            .collect()
    }
}

impl TelemetryPort for RecTel {
    fn push_sample(&mut self, s: &Sample) -> bool {
        self.samples.lock().unwrap().push(*s);
        self.seen.store(s.seq + 1, Ordering::SeqCst);
        true
    }
    fn push_event(&mut self, e: Event) -> bool {
        self.events.lock().unwrap().push(e);
        true
    }
    /// Serves a queued command once `seq` samples have been published.
    fn poll_command(&mut self) -> Option<Command> {
        let mut q = self.commands.lock().unwrap();
        let seen = self.seen.load(Ordering::SeqCst);
        if q.front().is_some_and(|(at, _)| *at <= seen) {
            q.pop_front().map(|(_, c)| c)
        } else {
            None
        }
    }
}

/// The last output operation (writes and safe writes, not reads).
pub fn last_output(log: &Log) -> Option<Op> {
    log.lock()
        .unwrap()
        .iter()
        .rev()
        .find(|o| !matches!(o, Op::Read))
        .cloned()
}
