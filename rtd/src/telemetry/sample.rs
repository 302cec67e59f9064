//! The wire types of the three telemetry services: [`Sample`] (`telemetry`), [`Event`]
//! (`events`) and [`Command`] (`command`).
//!
//! All three are `#[repr(C)]`, `Copy`, of fixed size and without implicit padding (every pad
//! byte is a named `_pad` field, so a C or Python reader sees the same bytes), and carry a
//! stable iceoryx2 type name: a subscriber in any language connects only if its type name,
//! size and alignment match. Changing a field means a new type name (`…V2`) and a new
//! [`SAMPLE_VERSION`]. The layout is generated into `include/flexarm_telemetry.h` and the table
//! of `docs/telemetry.md` from [`crate::telemetry::layout`].

use iceoryx2::prelude::ZeroCopySend;

/// Most measurements a sample carries (pots, tachos, strain gauges of a 2DOF arm fit easily):
/// the artifact's own bound, so that `design` never writes what telemetry cannot carry.
pub const MAX_Y: usize = ctl::validate::MAX_MEASUREMENTS;
/// Most actuator inputs.
pub const MAX_U: usize = ctl::validate::MAX_INPUTS;
/// Most estimated states.
pub const MAX_X: usize = ctl::validate::MAX_STATES;
/// Most joints (and so reference channels; controlled outputs are `2 * MAX_J`).
pub const MAX_J: usize = ctl::validate::MAX_JOINTS;
/// Most scheduling axes (θ_b1, θ_b2, payload).
pub const MAX_S: usize = 3;
/// Length of an event's reason text, bytes (UTF-8, NUL-padded).
pub const REASON_LEN: usize = 64;
/// Number of `f64` arguments of a command.
pub const N_ARGS: usize = 4;

/// The value of [`Sample::version`] for this layout.
pub const SAMPLE_VERSION: u32 = 1;

/// iceoryx2 type names, part of the wire contract.
pub const SAMPLE_TYPE_NAME: &str = "FlexarmTelemetryV1";
pub const EVENT_TYPE_NAME: &str = "FlexarmEventV1";
pub const COMMAND_TYPE_NAME: &str = "FlexarmCommandV1";

/// The controller state machine's states, as carried in [`Sample::state`] and
/// [`Event::state`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum LoopState {
    Idle = 0,
    Armed = 1,
    Running = 2,
    Stopping = 3,
    Safe = 4,
    Fault = 5,
}

impl LoopState {
    /// Decodes the wire code; `None` for an unknown one.
    pub fn from_code(code: u8) -> Option<Self> {
        Some(match code {
            0 => Self::Idle,
            1 => Self::Armed,
            2 => Self::Running,
            3 => Self::Stopping,
            4 => Self::Safe,
            5 => Self::Fault,
            _ => return None,
        })
    }

    /// The name of an [`Event::state`] code, `unknown` for a foreign one.
    pub fn name_of(code: u32) -> &'static str {
        u8::try_from(code)
            .ok()
            .and_then(Self::from_code)
            .map_or("unknown", Self::name)
    }

    /// The lower-case name used in JSON and logs (`"safe"`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Armed => "armed",
            Self::Running => "running",
            Self::Stopping => "stopping",
            Self::Safe => "safe",
            Self::Fault => "fault",
        }
    }
}

/// One control cycle, published on `flexarm/<rig>/telemetry`.
///
/// Only the first `n_y`, `n_u`, `n_x`, `n_j`, `2 * n_j` and `n_s` entries of `y`, `u`, `x_hat`,
/// `reference`, `y_c` and `sched` are meaningful; the rest are zero. `seq` increases by one per
/// cycle, so a gap `seq - last_seq - 1` is the number of samples a subscriber lost.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("FlexarmTelemetryV1")]
#[repr(C)]
pub struct Sample {
    /// [`SAMPLE_VERSION`].
    pub version: u32,
    /// Compute time of the cycle (read → write), ns.
    pub compute_ns: u32,
    /// Cycle number since arming, from 0.
    pub seq: u64,
    /// Time of the cycle's deadline since the first deadline, ns.
    pub t_ns: u64,
    /// Wake-up time minus deadline, ns (negative only through clock granularity).
    pub wakeup_latency_ns: i64,
    /// Overruns counted since arming.
    pub overruns: u64,
    /// Fault word (bit set, 0 = none).
    pub fault: u32,
    /// [`LoopState`] code.
    pub state: u8,
    pub n_y: u8,
    pub n_u: u8,
    pub n_x: u8,
    pub n_j: u8,
    /// Number of scheduling axes in `sched`.
    pub n_s: u8,
    pub _pad: [u8; 6],
    /// Reference per joint, rad.
    pub reference: [f64; MAX_J],
    /// Measurements, SI units, in the artifact's measurement order.
    pub y: [f64; MAX_Y],
    /// Inputs written this cycle, V.
    pub u: [f64; MAX_U],
    /// Estimated state x̂(t|t).
    pub x_hat: [f64; MAX_X],
    /// Controlled outputs c_c·x̂: joint tip angles then their velocities.
    pub y_c: [f64; 2 * MAX_J],
    /// Scheduling point, in the artifact's axis order.
    pub sched: [f64; MAX_S],
    /// Estimated payload, kg.
    pub payload_est: f64,
    /// Confidence of the payload estimate, 0..1.
    pub payload_conf: f64,
}

impl Sample {
    /// An all-zero sample of the current version.
    pub const fn zeroed() -> Self {
        Sample {
            version: SAMPLE_VERSION,
            compute_ns: 0,
            seq: 0,
            t_ns: 0,
            wakeup_latency_ns: 0,
            overruns: 0,
            fault: 0,
            state: LoopState::Idle as u8,
            n_y: 0,
            n_u: 0,
            n_x: 0,
            n_j: 0,
            n_s: 0,
            _pad: [0; 6],
            reference: [0.0; MAX_J],
            y: [0.0; MAX_Y],
            u: [0.0; MAX_U],
            x_hat: [0.0; MAX_X],
            y_c: [0.0; 2 * MAX_J],
            sched: [0.0; MAX_S],
            payload_est: 0.0,
            payload_conf: 0.0,
        }
    }

    /// The meaningful entries as a run CSV row ([`ctl::run`]), with the counts clamped to the
    /// array sizes so a corrupt sample cannot index out of bounds.
    pub fn row(&self) -> ctl::run::RunRow<'_> {
        let n_j = (self.n_j as usize).min(MAX_J);
        ctl::run::RunRow {
            t: self.t_ns as f64 / 1e9,
            refs: &self.reference[..n_j],
            unshaped: &[],
            y: &self.y[..(self.n_y as usize).min(MAX_Y)],
            u: &self.u[..(self.n_u as usize).min(MAX_U)],
            xhat: &self.x_hat[..(self.n_x as usize).min(MAX_X)],
            yc: &self.y_c[..2 * n_j],
            truth: &[],
            sched: &self.sched[..(self.n_s as usize).min(MAX_S)],
            fault: self.fault,
            payload_est: self.payload_est,
            payload_conf: self.payload_conf,
        }
    }
}

impl Default for Sample {
    fn default() -> Self {
        Self::zeroed()
    }
}

/// What an [`Event`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum EventKind {
    /// The state machine moved to [`Event::state`].
    StateChanged = 1,
    /// A fault was detected; [`Event::fault`] holds the word.
    Fault = 2,
    /// Overruns happened (throttled: at most one event per second from the loop).
    Overrun = 3,
    /// A command was rejected by validation and not forwarded; the reason says why.
    CommandRejected = 4,
    /// A command passed validation and was forwarded to the loop.
    CommandAccepted = 5,
    /// A command was valid but the loop's command queue was full: dropped.
    CommandDropped = 6,
    /// Informational (start-up, statistics).
    Info = 7,
}

impl EventKind {
    pub fn from_code(code: u32) -> Option<Self> {
        Some(match code {
            1 => Self::StateChanged,
            2 => Self::Fault,
            3 => Self::Overrun,
            4 => Self::CommandRejected,
            5 => Self::CommandAccepted,
            6 => Self::CommandDropped,
            7 => Self::Info,
            _ => return None,
        })
    }

    /// The snake-case name used in JSON (`command_rejected`).
    pub fn name(self) -> &'static str {
        match self {
            Self::StateChanged => "state_changed",
            Self::Fault => "fault",
            Self::Overrun => "overrun",
            Self::CommandRejected => "command_rejected",
            Self::CommandAccepted => "command_accepted",
            Self::CommandDropped => "command_dropped",
            Self::Info => "info",
        }
    }

    /// The name of a wire code, `unknown` for a foreign one.
    pub fn name_of(code: u32) -> &'static str {
        Self::from_code(code).map_or("unknown", Self::name)
    }
}

/// A state change, fault or command answer, published on `flexarm/<rig>/events`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("FlexarmEventV1")]
#[repr(C)]
pub struct Event {
    /// [`EventKind`] code.
    pub kind: u32,
    /// Fault word at the time of the event.
    pub fault: u32,
    /// Telemetry sequence number at (or last published before) the event.
    pub seq: u64,
    /// [`LoopState`] code after the event.
    pub state: u32,
    /// The [`Command::id`] this event answers; 0 if none.
    pub command_id: u32,
    /// UTF-8 text, NUL-padded; cut at a character boundary when too long.
    pub reason: [u8; REASON_LEN],
}

impl Event {
    /// Builds an event; copies at most [`REASON_LEN`] bytes of `reason` (no allocation, usable
    /// on the real-time thread).
    pub fn new(kind: EventKind, state: LoopState, fault: u32, seq: u64, reason: &str) -> Self {
        let mut e = Event {
            kind: kind as u32,
            fault,
            seq,
            state: state as u32,
            command_id: 0,
            reason: [0; REASON_LEN],
        };
        e.set_reason(reason);
        e
    }

    /// Replaces the reason text, truncating at a UTF-8 character boundary.
    pub fn set_reason(&mut self, reason: &str) {
        let mut n = reason.len().min(REASON_LEN);
        while !reason.is_char_boundary(n) {
            n -= 1;
        }
        self.reason = [0; REASON_LEN];
        self.reason[..n].copy_from_slice(&reason.as_bytes()[..n]);
    }

    /// Replaces the reason text with formatted text, truncated to [`REASON_LEN`] bytes at a
    /// character boundary, without allocating.
    pub fn set_reason_fmt(&mut self, args: std::fmt::Arguments<'_>) {
        struct Fixed<'a> {
            buf: &'a mut [u8; REASON_LEN],
            len: usize,
        }
        impl std::fmt::Write for Fixed<'_> {
            fn write_str(&mut self, s: &str) -> std::fmt::Result {
                let room = REASON_LEN - self.len;
                let mut n = s.len().min(room);
                while !s.is_char_boundary(n) {
                    n -= 1;
                }
                self.buf[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
                self.len += n;
                if n < s.len() {
                    Err(std::fmt::Error)
                } else {
                    Ok(())
                }
            }
        }
        self.reason = [0; REASON_LEN];
        let _ = std::fmt::Write::write_fmt(
            &mut Fixed {
                buf: &mut self.reason,
                len: 0,
            },
            args,
        );
    }

    /// The reason text up to the first NUL (lossy on invalid UTF-8 from a foreign writer).
    pub fn reason_str(&self) -> std::borrow::Cow<'_, str> {
        let end = self
            .reason
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(REASON_LEN);
        String::from_utf8_lossy(&self.reason[..end])
    }
}

/// What a [`Command`] asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum CommandKind {
    /// Armed → running.
    Start = 1,
    /// Running → stopping → safe.
    Stop = 2,
    /// New reference: `args[j]` is joint j's angle, rad (`j < n_j`).
    Reference = 3,
    /// Force the scheduled payload to `args[0]` kg.
    PayloadOverride = 4,
    /// Return the payload to the estimate.
    PayloadRelease = 5,
}

impl CommandKind {
    pub fn from_code(code: u32) -> Option<Self> {
        Some(match code {
            1 => Self::Start,
            2 => Self::Stop,
            3 => Self::Reference,
            4 => Self::PayloadOverride,
            5 => Self::PayloadRelease,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Start => "start",
            Self::Stop => "stop",
            Self::Reference => "reference",
            Self::PayloadOverride => "payload_override",
            Self::PayloadRelease => "payload_release",
        }
    }
}

/// A request to the daemon, published by any client on `flexarm/<rig>/command`.
///
/// The daemon's publisher thread validates every command (see
/// [`crate::telemetry::validate`]); only valid ones reach the loop, so a [`Command`] returned by
/// [`crate::telemetry::RtTelemetry::poll_command`] always has a known kind and in-range args.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("FlexarmCommandV1")]
#[repr(C)]
pub struct Command {
    /// [`CommandKind`] code.
    pub kind: u32,
    /// Chosen by the client, echoed in the answering [`Event::command_id`].
    pub id: u32,
    /// Arguments; unused ones must be finite (0 by convention).
    pub args: [f64; N_ARGS],
}

impl Command {
    pub fn new(kind: CommandKind, id: u32, args: [f64; N_ARGS]) -> Self {
        Command {
            kind: kind as u32,
            id,
            args,
        }
    }

    /// The decoded kind (always `Some` for a command from `poll_command`).
    pub fn kind(&self) -> Option<CommandKind> {
        CommandKind::from_code(self.kind)
    }
}
