//! Telemetry over iceoryx2: the loop's samples and events out, validated commands in.
//!
//! The real-time thread never touches iceoryx2. It copies each [`Sample`] and [`Event`] into a
//! preallocated lock-free SPSC [`ring`] and polls validated [`Command`]s from another; a non-RT
//! publisher thread ([`publisher`]) drains the rings every `poll_period`, publishes on
//! `flexarm/<rig>/{telemetry,events}`, and validates what arrives on `flexarm/<rig>/command`.
//! Why: iceoryx2's `send()` maps a newly connected subscriber's shared memory in the calling
//! thread (mmap, page faults), which must not happen between two deadlines (docs/telemetry.md).
//!
//! ```no_run
//! use rtd::telemetry::{self, Sample, TelemetryConfig, CommandLimits};
//! # fn main() -> Result<(), rtd::telemetry::TelemetryError> {
//! let limits = CommandLimits { n_j: 1, joint_min: [-1.0, 0.0], joint_max: [1.0, 0.0],
//!                              payload_min: 0.0, payload_max: 0.5 };
//! let (thread, mut rt) = telemetry::start(&TelemetryConfig::new("lab1", limits))?;
//! // on the real-time thread, every cycle:
//! let mut s = Sample::zeroed();
//! s.seq = 0;
//! rt.push_sample(&s);
//! while let Some(cmd) = rt.poll_command() { /* act on a validated command */ }
//! // at exit, from a non-RT thread:
//! let stats = thread.shutdown()?;
//! # Ok(()) }
//! ```

pub mod bins;
pub mod layout;
pub mod logger;
pub mod publisher;
pub mod python_types;
pub mod ring;
pub mod root;
pub mod sample;
pub mod services;
pub mod validate;

pub use publisher::{EventSender, PublisherStats, TelemetryThread};
pub use sample::{
    COMMAND_TYPE_NAME, Command, CommandKind, EVENT_TYPE_NAME, Event, EventKind, LoopState, MAX_J,
    MAX_S, MAX_U, MAX_X, MAX_Y, SAMPLE_TYPE_NAME, SAMPLE_VERSION, Sample,
};
pub use services::{CleanupReport, Qos, cleanup_dead_nodes};
pub use validate::{CommandLimits, Rejection, validate};

use std::time::Duration;

/// A failure setting up or running the telemetry services.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TelemetryError {
    /// The rig name cannot be part of a service name.
    #[error("rig name {0:?}: expected 1 to 64 characters of [A-Za-z0-9_.-]")]
    RigName(String),
    #[error("creating the iceoryx2 node {name:?} failed: {what}")]
    NodeCreate { name: String, what: String },
    #[error("iceoryx2 node: {0}")]
    Node(String),
    /// Creating, opening or using a service or a port failed.
    #[error("iceoryx2 service {service}: {what}")]
    Service { service: String, what: String },
    /// Listing or removing the resources of dead nodes failed.
    #[error(
        "cleaning up the iceoryx2 resources of dead nodes failed: {0} (remove the iceoryx2 root, FLEXARM_IOX2_ROOT or /tmp/iceoryx2, by hand if no flexarm process runs)"
    )]
    Cleanup(String),
    /// The iceoryx2 root directory is unusable or others may write it ([`root`]).
    #[error("iceoryx2 root directory {path}: {what}")]
    Root { path: String, what: String },
    /// A field of [`TelemetryConfig`] is out of range.
    #[error("telemetry config, field {field}: {what}")]
    Config { field: &'static str, what: String },
    #[error("the telemetry publisher thread panicked")]
    Panicked,
    #[error("could not spawn the telemetry publisher thread: {0}")]
    Spawn(String),
}

/// How the telemetry of one daemon is set up.
#[derive(Debug, Clone, PartialEq)]
pub struct TelemetryConfig {
    /// Rig name: services live under `flexarm/<rig>/`.
    pub rig: String,
    /// Samples the RT → publisher ring holds (rounded up to a power of two). At 10 kHz and a
    /// 1 ms drain period, 10 are in flight; the default 1024 absorbs a publisher thread delayed
    /// by ~100 ms.
    pub ring_capacity: usize,
    /// Events the RT → publisher ring holds.
    pub event_capacity: usize,
    /// Validated commands the publisher → RT ring holds.
    pub command_capacity: usize,
    /// How often the publisher thread drains the rings.
    pub poll_period: Duration,
    /// Ranges for command validation.
    pub limits: CommandLimits,
    /// The CSV header of the running controller, published on `flexarm/<rig>/schema` so a
    /// logger names its columns ([`ctl::run::RunSchema::header`] of
    /// [`ctl::run::RunSchema::from_artifact`]); `None` publishes none.
    pub csv_header: Option<String>,
    /// QoS the daemon fixes on the services.
    pub qos: Qos,
    /// Remove dead nodes' resources before creating the services (what a restart after a crash
    /// needs; on by default).
    pub cleanup_dead_nodes: bool,
}

impl TelemetryConfig {
    pub fn new(rig: impl Into<String>, limits: CommandLimits) -> Self {
        TelemetryConfig {
            rig: rig.into(),
            ring_capacity: 1024,
            event_capacity: 64,
            command_capacity: 16,
            poll_period: Duration::from_millis(1),
            limits,
            csv_header: None,
            qos: Qos::default(),
            cleanup_dead_nodes: true,
        }
    }

    fn check(&self) -> Result<(), TelemetryError> {
        services::check_rig_name(&self.rig)?;
        let cap = |field, v: usize| {
            if (1..=1 << 20).contains(&v) {
                Ok(())
            } else {
                Err(TelemetryError::Config {
                    field,
                    what: format!("{v} not in 1..=1048576"),
                })
            }
        };
        cap("ring_capacity", self.ring_capacity)?;
        cap("event_capacity", self.event_capacity)?;
        cap("command_capacity", self.command_capacity)?;
        if self.poll_period.is_zero() || self.poll_period > Duration::from_millis(100) {
            return Err(TelemetryError::Config {
                field: "poll_period",
                what: format!("{:?} not in (0, 100 ms]", self.poll_period),
            });
        }
        if self.limits.n_j > MAX_J {
            return Err(TelemetryError::Config {
                field: "limits.n_j",
                what: format!("{} joints, at most {MAX_J}", self.limits.n_j),
            });
        }
        if let Some(h) = &self.csv_header
            && h.len() > services::SCHEMA_TEXT_LEN
        {
            return Err(TelemetryError::Config {
                field: "csv_header",
                what: format!("{} bytes, at most {}", h.len(), services::SCHEMA_TEXT_LEN),
            });
        }
        Ok(())
    }
}

/// The real-time thread's end of telemetry. Every method is a bounded copy into or out of a
/// preallocated ring: no allocation, no lock, no syscall.
pub struct RtTelemetry {
    samples: ring::Producer<Sample>,
    events: ring::Producer<Event>,
    commands: ring::Consumer<Command>,
}

/// Ring slots kept free for the loop's final sample: a publisher thread that fell behind
/// loses samples of the run, never the one that shows the end state (a subscriber counting
/// gaps would not see a lost last sample).
const FINAL_SAMPLE_RESERVE: usize = 1;
/// Event ring slots kept for the end of a run: its fault event and its last state changes.
const FINAL_EVENT_RESERVE: usize = 4;

/// Whether a loop state ends the run (only the final sample carries one).
#[inline]
fn terminal(state: u32) -> bool {
    state == LoopState::Safe as u32 || state == LoopState::Fault as u32
}

impl RtTelemetry {
    /// Queues a copy of `s` for publication; `false` (counted as dropped) when the ring is full
    /// because the publisher thread fell behind. Subscribers see the gap from `s.seq`. The
    /// final sample (state safe or fault) has a slot of its own and is never dropped.
    #[inline]
    pub fn push_sample(&mut self, s: &Sample) -> bool {
        let reserve = if terminal(s.state as u32) {
            0
        } else {
            FINAL_SAMPLE_RESERVE
        };
        self.samples.push_leaving(s, reserve)
    }

    /// Queues an event; `false` (counted) when its ring is full. Faults and the changes to
    /// stopping, safe or fault have slots of their own.
    #[inline]
    pub fn push_event(&mut self, e: Event) -> bool {
        let ending = e.kind == EventKind::Fault as u32
            || (e.kind == EventKind::StateChanged as u32
                && (terminal(e.state) || e.state == LoopState::Stopping as u32));
        let reserve = if ending { 0 } else { FINAL_EVENT_RESERVE };
        self.events.push_leaving(&e, reserve)
    }

    /// The next validated command, if any.
    #[inline]
    pub fn poll_command(&mut self) -> Option<Command> {
        self.commands.pop()
    }

    /// Samples refused so far because the ring was full.
    pub fn dropped_samples(&self) -> u64 {
        self.samples.dropped()
    }

    /// Events refused so far because the ring was full.
    pub fn dropped_events(&self) -> u64 {
        self.events.dropped()
    }
}

/// Cleans up dead nodes (if configured), creates the services of `cfg.rig`, starts the
/// publisher thread and returns it with the real-time end. Fails before returning if any
/// service cannot be created, so the daemon can refuse to arm.
pub fn start(cfg: &TelemetryConfig) -> Result<(TelemetryThread, RtTelemetry), TelemetryError> {
    cfg.check()?;
    // Before any iceoryx2 file is made: a root another user may write is refused.
    root::ensure_private()?;
    let (sample_tx, sample_rx) = ring::channel::<Sample>(cfg.ring_capacity);
    let (event_tx, event_rx) = ring::channel::<Event>(cfg.event_capacity);
    let (command_tx, command_rx) = ring::channel::<Command>(cfg.command_capacity);
    let thread = publisher::spawn(cfg.clone(), sample_rx, event_rx, command_tx)?;
    Ok((
        thread,
        RtTelemetry {
            samples: sample_tx,
            events: event_tx,
            commands: command_rx,
        },
    ))
}
