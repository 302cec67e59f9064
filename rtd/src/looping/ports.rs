//! What the loop talks to, as traits, so it runs the same against the real controller, backend
//! and telemetry and against test doubles.

use crate::io::IoFault;
use crate::telemetry::{Command, Event, RtTelemetry, Sample};

/// The control law. [`super::CtlLaw`] wraps `ctl::Controller` (the step `design simulate`
/// uses). Every method is called from the real-time thread: no allocation, no lock.
pub trait Law: Send {
    /// One sample at controller time `t` (s since start): measurements `y` → voltages `u`.
    /// `Err(fault word)` faults the loop (the loop then writes the safe output).
    fn step(&mut self, t: f64, y: &[f64], u: &mut [f64]) -> Result<(), u32>;

    /// Called on armed → running with the current measurements (bumpless start).
    fn start(&mut self, _y: &[f64]) {}

    /// A validated reference or payload command; `Err(reason)` rejects it.
    fn command(&mut self, _cmd: &Command) -> Result<(), &'static str> {
        Err("this controller takes no commands")
    }

    /// Fills the law's part of the sample: reference, x̂, y_c, scheduling point, payload, and
    /// their counts (`n_x`, `n_j`, `n_s`).
    fn fill(&self, _s: &mut Sample) {}

    /// Writes the reason of the last fault into `e` (without allocating).
    fn fault_reason(&self, e: &mut Event) {
        e.set_reason("controller fault");
    }
}

/// The loop's telemetry: non-blocking, bounded, allocation-free.
pub trait TelemetryPort: Send {
    fn push_sample(&mut self, s: &Sample) -> bool;
    fn push_event(&mut self, e: Event) -> bool;
    fn poll_command(&mut self) -> Option<Command>;
}

impl TelemetryPort for RtTelemetry {
    #[inline]
    fn push_sample(&mut self, s: &Sample) -> bool {
        RtTelemetry::push_sample(self, s)
    }
    #[inline]
    fn push_event(&mut self, e: Event) -> bool {
        RtTelemetry::push_event(self, e)
    }
    #[inline]
    fn poll_command(&mut self) -> Option<Command> {
        RtTelemetry::poll_command(self)
    }
}

/// Telemetry that drops everything (`--no-telemetry`, tests).
#[derive(Debug, Default, Clone, Copy)]
pub struct NullTelemetry;

impl TelemetryPort for NullTelemetry {
    fn push_sample(&mut self, _: &Sample) -> bool {
        true
    }
    fn push_event(&mut self, _: Event) -> bool {
        true
    }
    fn poll_command(&mut self) -> Option<Command> {
        None
    }
}

impl<T: TelemetryPort + ?Sized> TelemetryPort for Box<T> {
    fn push_sample(&mut self, s: &Sample) -> bool {
        (**self).push_sample(s)
    }
    fn push_event(&mut self, e: Event) -> bool {
        (**self).push_event(e)
    }
    fn poll_command(&mut self) -> Option<Command> {
        (**self).poll_command()
    }
}

/// A path to the safe output that works from another thread while the loop thread is stuck
/// (the supervisor's last resort). Backends provide one where the hardware allows it.
pub trait SafeOutput: Send + Sync {
    fn force_safe(&self) -> Result<(), IoFault>;
}

/// Hooks at the loop's milestones (tests count allocations from `armed` on).
pub trait Observer {
    /// Set-up is done; the next instruction is the first deadline.
    fn armed(&mut self) {}
    /// The loop has left its last cycle (before the safe output is written).
    fn finished(&mut self) {}
}

impl Observer for () {}
