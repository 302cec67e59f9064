//! The controller's state machine and the fault word.
//!
//! ```text
//! idle ──arm──► armed ──start──► running ──stop──► stopping ──safe output──► safe
//!                 │                 │                  ▲
//!                 └──stop───────────┼──────────────────┘
//!   any of armed, running, stopping ──fault──► fault (the safe output is written on the way)
//! ```
//!
//! In `armed` the loop runs and publishes but writes the safe output; in `running` it writes
//! the controller's output. Every path out of the loop writes the safe output last.

use std::sync::atomic::{AtomicU8, Ordering};

pub use crate::telemetry::LoopState as State;

/// Whether `from → to` is a transition of the machine above.
pub fn allowed(from: State, to: State) -> bool {
    use State::*;
    matches!(
        (from, to),
        (Idle, Armed)
            | (Armed, Running)
            | (Armed, Stopping)
            | (Running, Stopping)
            | (Stopping, Safe)
            | (Armed | Running | Stopping, Fault)
    )
}

/// A state readable from any thread, written by the loop thread only.
#[derive(Debug)]
pub struct AtomicState(AtomicU8);

impl Default for AtomicState {
    fn default() -> Self {
        AtomicState(AtomicU8::new(State::Idle as u8))
    }
}

impl AtomicState {
    pub fn get(&self) -> State {
        State::from_code(self.0.load(Ordering::Acquire)).unwrap_or(State::Fault)
    }

    /// Moves to `to` if the machine allows it from the current state; returns whether it moved.
    pub fn transition(&self, to: State) -> bool {
        let from = self.get();
        if allowed(from, to) {
            self.0.store(to as u8, Ordering::Release);
            true
        } else {
            false
        }
    }
}

/// Bits of the fault word. Bits 0..16 are the controller's ([`ctl::fault_bits`]); the loop's
/// own causes sit above them.
pub mod fault {
    pub use ctl::fault_bits::*;
    /// The overrun policy tripped (N consecutive or M per second).
    pub const OVERRUN: u32 = 1 << 16;
    /// The backend's read failed.
    pub const IO_READ: u32 = 1 << 17;
    /// The backend's write failed.
    pub const IO_WRITE: u32 = 1 << 18;
    /// The device vanished.
    pub const IO_VANISHED: u32 = 1 << 19;
    /// An input sat at its converter's range limit.
    pub const IO_SATURATED: u32 = 1 << 20;
    /// The supervisor saw no progress and forced the safe output.
    pub const STALL: u32 = 1 << 21;
    /// Writing the safe output failed at exit (the actuators may still be powered).
    pub const SAFE_OUTPUT: u32 = 1 << 22;
    /// `clock_nanosleep` failed with an error other than EINTR.
    pub const CLOCK: u32 = 1 << 23;
    /// A measurement read bit-identical for `--stuck-samples` cycles (a frozen sensor).
    pub const STUCK: u32 = 1 << 24;

    /// The bit of an I/O fault.
    pub fn io(f: crate::io::IoFault) -> u32 {
        match f {
            crate::io::IoFault::Read => IO_READ,
            crate::io::IoFault::Write => IO_WRITE,
            crate::io::IoFault::Vanished => IO_VANISHED,
            crate::io::IoFault::Saturated { .. } => IO_SATURATED,
        }
    }

    /// Names of the set bits, for messages (off the real-time path).
    pub fn describe(word: u32) -> String {
        const NAMES: [(u32, &str); 18] = [
            (WRONG_LENGTH, "wrong slice length"),
            (NON_FINITE_MEASUREMENT, "non-finite measurement"),
            (MEASUREMENT_OUT_OF_RANGE, "measurement out of range"),
            (JOINT_OUT_OF_RANGE, "joint limit"),
            (NON_FINITE_REFERENCE, "non-finite reference"),
            (NON_FINITE_PAYLOAD, "non-finite payload"),
            (NON_FINITE_STATE, "controller state non-finite"),
            (FOLLOWING_ERROR, "following error"),
            (DIVERGENCE, "divergence"),
            (OVERRUN, "overrun policy"),
            (IO_READ, "I/O read"),
            (IO_WRITE, "I/O write"),
            (IO_VANISHED, "device vanished"),
            (IO_SATURATED, "input saturated"),
            (STALL, "loop stalled"),
            (SAFE_OUTPUT, "safe output failed"),
            (CLOCK, "clock failure"),
            (STUCK, "sensor stuck"),
        ];
        let names: Vec<&str> = NAMES
            .iter()
            .filter(|(b, _)| word & b != 0)
            .map(|(_, n)| *n)
            .collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(", ")
        }
    }
}

/// Why the loop was asked to stop (a plain code, set from any thread).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum StopReason {
    None = 0,
    /// `--duration` elapsed.
    Duration = 1,
    /// SIGINT or SIGTERM.
    Signal = 2,
    /// A stop command.
    Command = 3,
    /// The supervisor detected a stall.
    Stall = 4,
    /// The daemon is shutting down for another reason.
    Shutdown = 5,
}

impl StopReason {
    pub fn from_code(c: u8) -> StopReason {
        match c {
            1 => StopReason::Duration,
            2 => StopReason::Signal,
            3 => StopReason::Command,
            4 => StopReason::Stall,
            5 => StopReason::Shutdown,
            _ => StopReason::None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            StopReason::None => "none",
            StopReason::Duration => "duration elapsed",
            StopReason::Signal => "signal",
            StopReason::Command => "stop command",
            StopReason::Stall => "stall",
            StopReason::Shutdown => "shutdown",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_drawn_transitions_are_allowed() {
        use State::*;
        let all = [Idle, Armed, Running, Stopping, Safe, Fault];
        let mut n = 0;
        for a in all {
            for b in all {
                n += allowed(a, b) as usize;
            }
        }
        assert_eq!(n, 8);
        assert!(!allowed(Safe, Running) && !allowed(Fault, Running) && !allowed(Idle, Running));
        let s = AtomicState::default();
        assert!(!s.transition(Running));
        assert!(s.transition(Armed) && s.transition(Running) && s.transition(Fault));
        assert!(!s.transition(Safe));
        assert_eq!(s.get(), Fault);
    }

    #[test]
    fn fault_bits_do_not_collide_with_the_controllers() {
        let loop_bits = fault::OVERRUN | fault::IO_READ | fault::STALL | fault::SAFE_OUTPUT;
        let ctl_bits = (1u32 << 16) - 1;
        assert_eq!(loop_bits & ctl_bits, 0);
        assert_eq!(
            fault::describe(fault::STALL | fault::JOINT_OUT_OF_RANGE),
            "joint limit, loop stalled"
        );
    }
}
