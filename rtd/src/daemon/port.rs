//! The telemetry port the daemon hands to the loop: none, the iceoryx2 rings, or a caller's.

use crate::looping::{NullTelemetry, TelemetryPort};
use crate::telemetry::{Command, Event, RtTelemetry, Sample};

/// Which telemetry the loop publishes to (static dispatch for the two real cases).
pub enum Port {
    Null(NullTelemetry),
    Ice(RtTelemetry),
    Custom(Box<dyn TelemetryPort>),
}

impl TelemetryPort for Port {
    #[inline]
    fn push_sample(&mut self, s: &Sample) -> bool {
        match self {
            Port::Null(p) => p.push_sample(s),
            Port::Ice(p) => p.push_sample(s),
            Port::Custom(p) => p.push_sample(s),
        }
    }
    #[inline]
    fn push_event(&mut self, e: Event) -> bool {
        match self {
            Port::Null(p) => p.push_event(e),
            Port::Ice(p) => p.push_event(e),
            Port::Custom(p) => p.push_event(e),
        }
    }
    #[inline]
    fn poll_command(&mut self) -> Option<Command> {
        match self {
            Port::Null(p) => p.poll_command(),
            Port::Ice(p) => p.poll_command(),
            Port::Custom(p) => p.poll_command(),
        }
    }
}
