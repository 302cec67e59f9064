//! The iceoryx2 services of one rig, their QoS, and the clean-up of a crashed run's state.
//!
//! Names: `flexarm/<rig>/telemetry` ([`Sample`]), `flexarm/<rig>/events` ([`Event`]),
//! `flexarm/<rig>/command` ([`Command`]) and `flexarm/<rig>/schema` ([`SchemaText`]: the CSV
//! header of the running controller, kept as history so a logger that connects late still
//! names its columns).
//!
//! Two paths of their own, so that a process taking every slot of the services above (any
//! process of the daemon's uid can) locks out neither the logger nor the stop: the logger's
//! copies [`LOG_TELEMETRY`], [`LOG_EVENTS`], [`LOG_SCHEMA`] (the same data, their own
//! subscriber budget, used by `rtd-log` only) and [`STOP`] (stop commands only, its own
//! publisher budget, read before `command`). SIGTERM remains the stop that always works.
//!
//! The daemon opens-or-creates every service with the QoS of [`Qos`] (iceoryx2 verifies that an
//! existing service offers at least that); subscribers (`rtd-log`, the Python and C examples)
//! only `open`, so the daemon's QoS is the one in force. Every service has safe overflow on: a
//! full subscriber queue drops its oldest sample instead of blocking the publisher.

use super::TelemetryError;
use super::sample::{Command, Event, Sample};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

/// Bytes of CSV header text a [`SchemaText`] carries.
pub const SCHEMA_TEXT_LEN: usize = 8184;

/// The CSV header row of the running controller (see [`ctl::run`]), NUL-padded UTF-8.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("FlexarmCsvHeaderV1")]
#[repr(C)]
pub struct SchemaText {
    pub len: u32,
    pub _pad: u32,
    pub text: [u8; SCHEMA_TEXT_LEN],
}

impl SchemaText {
    /// `None` when `header` is longer than [`SCHEMA_TEXT_LEN`].
    pub fn new(header: &str) -> Option<Self> {
        let b = header.as_bytes();
        if b.len() > SCHEMA_TEXT_LEN {
            return None;
        }
        let mut text = [0u8; SCHEMA_TEXT_LEN];
        text[..b.len()].copy_from_slice(b);
        Some(SchemaText {
            len: b.len() as u32,
            _pad: 0,
            text,
        })
    }

    /// The header text (lossy on invalid UTF-8 from a foreign writer).
    pub fn as_str(&self) -> std::borrow::Cow<'_, str> {
        let n = (self.len as usize).min(SCHEMA_TEXT_LEN);
        String::from_utf8_lossy(&self.text[..n])
    }
}

/// The QoS the daemon fixes when it creates the services.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Samples a telemetry subscriber may queue. 10 kHz × a reader that drains every 1 ms needs
    /// 10; 1024 covers a non-RT reader delayed by ~100 ms at 10 kHz.
    pub telemetry_buffer: usize,
    /// Telemetry subscribers supported at once (each costs `telemetry_buffer` samples of shared
    /// memory).
    pub telemetry_subscribers: usize,
    pub event_buffer: usize,
    /// Events a late subscriber receives on connecting.
    pub event_history: usize,
    pub command_buffer: usize,
    /// Clients that may publish commands at once.
    pub command_publishers: usize,
    /// Subscribers of the logger's own services (`rtd-log`, and one spare for a second one).
    pub log_subscribers: usize,
    /// Clients that may publish on the stop service at once.
    pub stop_publishers: usize,
}

/// The logger's copy of `telemetry`.
pub const LOG_TELEMETRY: &str = "log/telemetry";
/// The logger's copy of `events`.
pub const LOG_EVENTS: &str = "log/events";
/// The logger's copy of `schema`.
pub const LOG_SCHEMA: &str = "log/schema";
/// Stop commands only (anything else is answered `CommandRejected`).
pub const STOP: &str = "stop";
/// Every service of a rig.
pub const LEAVES: [&str; 8] = [
    "telemetry",
    "events",
    "command",
    "schema",
    LOG_TELEMETRY,
    LOG_EVENTS,
    LOG_SCHEMA,
    STOP,
];

impl Default for Qos {
    fn default() -> Self {
        Qos {
            telemetry_buffer: 1024,
            telemetry_subscribers: 8,
            event_buffer: 256,
            event_history: 16,
            command_buffer: 64,
            command_publishers: 8,
            log_subscribers: 2,
            stop_publishers: 2,
        }
    }
}

/// Rig names become part of file names under the iceoryx2 root ([`super::root`]): `[A-Za-z0-9_.-]`, 1 to 64 chars.
pub fn check_rig_name(rig: &str) -> Result<(), TelemetryError> {
    let ok = !rig.is_empty()
        && rig.len() <= 64
        && rig
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"_.-".contains(&b));
    if ok {
        Ok(())
    } else {
        Err(TelemetryError::RigName(rig.to_string()))
    }
}

/// `flexarm/<rig>/<leaf>`.
pub fn service_name(rig: &str, leaf: &str) -> Result<ServiceName, TelemetryError> {
    check_rig_name(rig)?;
    let name = format!("flexarm/{rig}/{leaf}");
    ServiceName::new(&name).map_err(|e| TelemetryError::Service {
        service: name,
        what: format!("{e:?}"),
    })
}

fn service_err(rig: &str, leaf: &str, e: impl std::fmt::Debug) -> TelemetryError {
    TelemetryError::Service {
        service: format!("flexarm/{rig}/{leaf}"),
        what: format!("{e:?}"),
    }
}

/// The port factories of one rig's services.
pub struct RigServices {
    pub telemetry: PubSubFactory<ipc::Service, Sample, ()>,
    pub events: PubSubFactory<ipc::Service, Event, ()>,
    pub command: PubSubFactory<ipc::Service, Command, ()>,
    pub schema: PubSubFactory<ipc::Service, SchemaText, ()>,
    pub log_telemetry: PubSubFactory<ipc::Service, Sample, ()>,
    pub log_events: PubSubFactory<ipc::Service, Event, ()>,
    pub log_schema: PubSubFactory<ipc::Service, SchemaText, ()>,
    pub stop: PubSubFactory<ipc::Service, Command, ()>,
}

/// Opens or creates the services of `rig` with the daemon's QoS.
pub fn create(
    node: &Node<ipc::Service>,
    rig: &str,
    q: &Qos,
) -> Result<RigServices, TelemetryError> {
    let telemetry = |leaf: &str, subscribers: usize| {
        node.service_builder(&service_name(rig, leaf)?)
            .publish_subscribe::<Sample>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(q.telemetry_buffer)
            .subscriber_max_borrowed_samples(4)
            .history_size(0)
            .max_publishers(1)
            .max_subscribers(subscribers)
            .open_or_create()
            .map_err(|e| service_err(rig, leaf, e))
    };
    let events = |leaf: &str, subscribers: usize| {
        node.service_builder(&service_name(rig, leaf)?)
            .publish_subscribe::<Event>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(q.event_buffer)
            .history_size(q.event_history)
            .max_publishers(1)
            .max_subscribers(subscribers)
            .open_or_create()
            .map_err(|e| service_err(rig, leaf, e))
    };
    let schema = |leaf: &str, subscribers: usize| {
        node.service_builder(&service_name(rig, leaf)?)
            .publish_subscribe::<SchemaText>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(2)
            .history_size(1)
            .max_publishers(1)
            .max_subscribers(subscribers)
            .open_or_create()
            .map_err(|e| service_err(rig, leaf, e))
    };
    let commands = |leaf: &str, publishers: usize| {
        node.service_builder(&service_name(rig, leaf)?)
            .publish_subscribe::<Command>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(q.command_buffer)
            .history_size(0)
            .max_publishers(publishers)
            .max_subscribers(1)
            .open_or_create()
            .map_err(|e| service_err(rig, leaf, e))
    };
    Ok(RigServices {
        telemetry: telemetry("telemetry", q.telemetry_subscribers)?,
        events: events("events", q.telemetry_subscribers)?,
        command: commands("command", q.command_publishers)?,
        schema: schema("schema", q.telemetry_subscribers)?,
        log_telemetry: telemetry(LOG_TELEMETRY, q.log_subscribers)?,
        log_events: events(LOG_EVENTS, q.log_subscribers)?,
        log_schema: schema(LOG_SCHEMA, q.log_subscribers)?,
        stop: commands(STOP, q.stop_publishers)?,
    })
}

/// Opens an existing publish-subscribe service of `rig` (a subscriber's view: no QoS demanded).
/// `Ok(None)` while the daemon has not created it yet.
pub fn open<T: std::fmt::Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    rig: &str,
    leaf: &str,
) -> Result<Option<PubSubFactory<ipc::Service, T, ()>>, TelemetryError> {
    use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError as E;
    match node
        .service_builder(&service_name(rig, leaf)?)
        .publish_subscribe::<T>()
        .open()
    {
        Ok(f) => Ok(Some(f)),
        Err(E::DoesNotExist) => Ok(None),
        Err(e) => Err(service_err(rig, leaf, e)),
    }
}

/// A subscriber to `rig`'s telemetry with the service's full buffer.
pub fn telemetry_subscriber(
    f: &PubSubFactory<ipc::Service, Sample, ()>,
    rig: &str,
) -> Result<Subscriber<ipc::Service, Sample, ()>, TelemetryError> {
    let buffer = f.static_config().subscriber_max_buffer_size();
    f.subscriber_builder()
        .buffer_size(buffer)
        .create()
        .map_err(|e| service_err(rig, "telemetry", e))
}

/// What [`cleanup_dead_nodes`] found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CleanupReport {
    /// Nodes whose process is gone (SIGKILL, crash) and that left their resources behind.
    pub dead: usize,
    /// Of those, the ones whose resources were removed.
    pub removed: usize,
    /// Nodes this process may not inspect (another user's).
    pub inaccessible: usize,
}

/// Removes the shared memory, service entries and port connections that dead nodes left
/// behind, so a crashed daemon restarts without manual clean-up. Run before creating services.
///
/// iceoryx2 makes the same scan whenever any process creates or drops a node (its default
/// `cleanup-dead-nodes-on-creation`), so another process may have removed them first: the
/// report then counts nothing, and that is not an error.
pub fn cleanup_dead_nodes() -> Result<CleanupReport, TelemetryError> {
    let mut report = CleanupReport::default();
    Node::<ipc::Service>::list(super::root::config()?, |state| {
        match state {
            NodeState::Dead(view) => {
                report.dead += 1;
                if view.try_remove_stale_resources().is_ok() {
                    report.removed += 1;
                }
            }
            NodeState::Inaccessible(_) => report.inaccessible += 1,
            NodeState::Alive(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    })
    .map_err(|e| TelemetryError::Cleanup(format!("{e:?}")))?;
    Ok(report)
}

/// The name of the daemon's iceoryx2 node for `rig`.
pub fn daemon_node_name(rig: &str) -> String {
    format!("rtd-{rig}")
}

/// Removes every service of `rig` by force (tests' clean-up guards).
///
/// # Safety
/// No live node of any process may use a service of `rig` any more.
pub unsafe fn force_remove_rig(rig: &str) -> Result<(), TelemetryError> {
    let node = super::root::node_builder()?
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| TelemetryError::Node(format!("{e:?}")))?;
    for leaf in LEAVES {
        let name = service_name(rig, leaf)?;
        // SAFETY: forwarded to the caller.
        unsafe { node.force_remove_service(&name, MessagingPattern::PublishSubscribe) }
            .map_err(|e| service_err(rig, leaf, e))?;
    }
    Ok(())
}
