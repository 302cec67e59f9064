//! The non-RT publisher thread: drains the rings the loop fills, publishes on iceoryx2, and
//! validates incoming commands before forwarding them to the loop.
//!
//! Every `poll_period` it: publishes every queued sample (`telemetry` and the logger's
//! `log/telemetry`) and event (`events`, `log/events`; also logged with `tracing`, which never
//! blocks: [`crate::logging`]), receives every command (`stop` first, then `command`),
//! validates it ([`super::validate`]) and either pushes it into the loop's command ring
//! (answering `CommandAccepted`) or answers `CommandRejected` with the reason, and lets the
//! `schema` publishers deliver their history to new subscribers. On shutdown it drains once
//! more, then drops its ports, which removes the services when no other node holds them.

use super::ring::{Consumer, Producer};
use super::sample::{Command, CommandKind, Event, EventKind, LoopState, Sample};
use super::services::{self, SchemaText};
use super::validate::validate;
use super::{TelemetryConfig, TelemetryError};
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Command ring slots that commands from `command` leave free, for those from the stop
/// service (a flood of valid commands must not fill the ring a stop needs).
const STOP_RESERVE: usize = 1;

/// Counts of one publisher thread's life, returned by [`TelemetryThread::shutdown`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PublisherStats {
    /// Samples sent on `telemetry`.
    pub samples_published: u64,
    /// Samples the loop could not queue (ring full).
    pub samples_dropped_in_ring: u64,
    /// Loans or sends iceoryx2 refused (the sample is lost; its seq leaves a gap).
    pub send_failures: u64,
    pub events_published: u64,
    pub events_dropped_in_ring: u64,
    pub commands_accepted: u64,
    pub commands_rejected: u64,
    /// Valid commands dropped because the loop's command ring was full.
    pub commands_dropped: u64,
    /// What the dead-node clean-up at start found.
    pub cleanup: services::CleanupReport,
}

/// A handle for non-RT threads (statistics, supervisor) to publish events through the
/// publisher thread. Cloneable; sending never blocks.
#[derive(Clone)]
pub struct EventSender(mpsc::Sender<Event>);

impl EventSender {
    /// Queues `e`; `false` once the publisher thread has ended.
    pub fn send(&self, e: Event) -> bool {
        self.0.send(e).is_ok()
    }
}

/// The running publisher thread.
pub struct TelemetryThread {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<Result<PublisherStats, TelemetryError>>,
    side: mpsc::Sender<Event>,
    cleanup: services::CleanupReport,
    subscribers: Arc<AtomicUsize>,
}

impl TelemetryThread {
    /// Publishes what is still queued, stops the thread and returns its counts.
    pub fn shutdown(self) -> Result<PublisherStats, TelemetryError> {
        self.stop.store(true, Ordering::Release);
        self.handle.thread().unpark();
        self.handle.join().map_err(|_| TelemetryError::Panicked)?
    }

    /// A sender for events from non-RT threads.
    pub fn event_sender(&self) -> EventSender {
        EventSender(self.side.clone())
    }

    /// What the dead-node clean-up at start found.
    pub fn cleanup_report(&self) -> services::CleanupReport {
        self.cleanup
    }

    /// Waits until `n` subscribers are connected to `telemetry`, `timeout` has passed or
    /// `give_up` says so; returns the number connected. A subscriber counted here receives
    /// every sample sent afterwards: iceoryx2's `send` connects new subscribers first.
    pub fn wait_for_subscribers(
        &self,
        n: usize,
        timeout: Duration,
        give_up: impl Fn() -> bool,
    ) -> usize {
        let until = Instant::now() + timeout;
        loop {
            let seen = self.subscribers.load(Ordering::Acquire);
            if seen >= n || Instant::now() >= until || give_up() {
                return seen;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

pub(super) fn spawn(
    cfg: TelemetryConfig,
    sample_rx: Consumer<Sample>,
    event_rx: Consumer<Event>,
    command_tx: Producer<Command>,
) -> Result<TelemetryThread, TelemetryError> {
    let cleanup = if cfg.cleanup_dead_nodes {
        services::cleanup_dead_nodes()?
    } else {
        services::CleanupReport::default()
    };
    let stop = Arc::new(AtomicBool::new(false));
    let (ready_tx, ready_rx) = mpsc::channel();
    let (side_tx, side_rx) = mpsc::channel();
    let thread_stop = stop.clone();
    let subscribers = Arc::new(AtomicUsize::new(0));
    let thread_subscribers = subscribers.clone();
    let handle = std::thread::Builder::new()
        .name(format!("telemetry-{}", cfg.rig))
        .spawn(move || {
            let mut ports = match Ports::create(&cfg) {
                Ok(p) => {
                    let _ = ready_tx.send(Ok(()));
                    p
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e.clone()));
                    return Err(e);
                }
            };
            let mut w = Worker {
                cfg,
                sample_rx,
                event_rx,
                command_tx,
                side_rx,
                stats: PublisherStats {
                    cleanup,
                    ..Default::default()
                },
                last_seq: 0,
                last_state: LoopState::Idle,
                last_fault: 0,
                subscribers: thread_subscribers,
            };
            w.run(&mut ports, &thread_stop);
            Ok(w.stats)
        })
        .map_err(|e| TelemetryError::Spawn(e.to_string()))?;
    match ready_rx.recv() {
        Ok(Ok(())) => Ok(TelemetryThread {
            stop,
            handle,
            side: side_tx,
            cleanup,
            subscribers,
        }),
        Ok(Err(e)) => {
            let _ = handle.join();
            Err(e)
        }
        Err(_) => Err(TelemetryError::Panicked),
    }
}

type Pub<T> = iceoryx2::port::publisher::Publisher<ipc::Service, T, ()>;
type Sub<T> = iceoryx2::port::subscriber::Subscriber<ipc::Service, T, ()>;
type Factory<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;

struct Ports {
    _node: Node<ipc::Service>,
    services: services::RigServices,
    telemetry: Pub<Sample>,
    events: Pub<Event>,
    commands: Sub<Command>,
    schema: Option<Pub<SchemaText>>,
    /// The logger's own copies (services::LOG_*).
    log_telemetry: Pub<Sample>,
    log_events: Pub<Event>,
    log_schema: Option<Pub<SchemaText>>,
    /// Stop commands only, read before `commands`.
    stop: Sub<Command>,
}

impl Ports {
    fn create(cfg: &TelemetryConfig) -> Result<Ports, TelemetryError> {
        let name = services::daemon_node_name(&cfg.rig);
        let node_err = |e: &dyn std::fmt::Debug| TelemetryError::NodeCreate {
            name: name.clone(),
            what: format!("{e:?}"),
        };
        let node_name = NodeName::new(&name).map_err(|e| node_err(&e))?;
        // The daemon handles SIGINT/SIGTERM itself; iceoryx2 must not install handlers.
        let node = super::root::node_builder()?
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| node_err(&e))?;
        let svc = services::create(&node, &cfg.rig, &cfg.qos)?;
        let port_err = |leaf: &str, e: &dyn std::fmt::Debug| TelemetryError::Service {
            service: format!("flexarm/{}/{leaf}", cfg.rig),
            what: format!("{e:?}"),
        };
        let telemetry = |f: &services::RigServices, log: bool| {
            let (f, leaf) = if log {
                (&f.log_telemetry, services::LOG_TELEMETRY)
            } else {
                (&f.telemetry, "telemetry")
            };
            f.publisher_builder()
                .max_loaned_samples(2)
                .backpressure_strategy(BackpressureStrategy::DiscardData)
                .create()
                .map_err(|e| port_err(leaf, &e))
        };
        let events = |f: &services::RigServices, log: bool| {
            let (f, leaf) = if log {
                (&f.log_events, services::LOG_EVENTS)
            } else {
                (&f.events, "events")
            };
            f.publisher_builder()
                .max_loaned_samples(2)
                .backpressure_strategy(BackpressureStrategy::DiscardData)
                .create()
                .map_err(|e| port_err(leaf, &e))
        };
        let commands = |f: &Factory<Command>, leaf: &str| {
            f.subscriber_builder()
                .buffer_size(cfg.qos.command_buffer)
                .create()
                .map_err(|e| port_err(leaf, &e))
        };
        let schema = |f: &services::RigServices, log: bool| -> Result<_, TelemetryError> {
            let Some(h) = &cfg.csv_header else {
                return Ok(None);
            };
            let (f, leaf) = if log {
                (&f.log_schema, services::LOG_SCHEMA)
            } else {
                (&f.schema, "schema")
            };
            let p = f
                .publisher_builder()
                .create()
                .map_err(|e| port_err(leaf, &e))?;
            // Checked in TelemetryConfig::check.
            let text = SchemaText::new(h).ok_or_else(|| port_err(leaf, &"header too long"))?;
            p.send_copy(text).map_err(|e| port_err(leaf, &e))?;
            Ok(Some(p))
        };
        Ok(Ports {
            telemetry: telemetry(&svc, false)?,
            events: events(&svc, false)?,
            commands: commands(&svc.command, "command")?,
            schema: schema(&svc, false)?,
            log_telemetry: telemetry(&svc, true)?,
            log_events: events(&svc, true)?,
            log_schema: schema(&svc, true)?,
            stop: commands(&svc.stop, services::STOP)?,
            _node: node,
            services: svc,
        })
    }
}

struct Worker {
    cfg: TelemetryConfig,
    sample_rx: Consumer<Sample>,
    event_rx: Consumer<Event>,
    command_tx: Producer<Command>,
    side_rx: mpsc::Receiver<Event>,
    stats: PublisherStats,
    last_seq: u64,
    last_state: LoopState,
    last_fault: u32,
    /// Subscribers connected to `telemetry`, as last seen.
    subscribers: Arc<AtomicUsize>,
}

impl Worker {
    fn run(&mut self, p: &mut Ports, stop: &AtomicBool) {
        loop {
            let stopping = stop.load(Ordering::Acquire);
            self.drain(p);
            if stopping {
                break;
            }
            std::thread::park_timeout(self.cfg.poll_period);
        }
        self.stats.samples_dropped_in_ring = self.sample_rx.dropped();
        self.stats.events_dropped_in_ring = self.event_rx.dropped();
    }

    fn drain(&mut self, p: &mut Ports) {
        let connected = p
            .services
            .telemetry
            .dynamic_config()
            .number_of_subscribers()
            + p.services
                .log_telemetry
                .dynamic_config()
                .number_of_subscribers();
        self.subscribers.store(connected, Ordering::Release);
        while let Some(s) = self.sample_rx.pop() {
            self.last_seq = s.seq;
            self.last_state = LoopState::from_code(s.state).unwrap_or(LoopState::Fault);
            self.last_fault = s.fault;
            match (p.telemetry.send_copy(s), p.log_telemetry.send_copy(s)) {
                (Ok(_), Ok(_)) => self.stats.samples_published += 1,
                _ => self.stats.send_failures += 1,
            }
        }
        while let Some(e) = self.event_rx.pop() {
            self.publish_event(p, e);
        }
        while let Ok(e) = self.side_rx.try_recv() {
            self.publish_event(p, e);
        }
        // The stop service first, so a flood on `command` cannot keep a stop out of the ring.
        loop {
            let c = match p.stop.receive() {
                Ok(Some(sample)) => *sample.payload(),
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!(rig = %self.cfg.rig, "receiving stop commands failed: {e:?}");
                    break;
                }
            };
            if c.kind == CommandKind::Stop as u32 {
                self.handle_command(p, c, 0);
            } else {
                self.reject(
                    p,
                    c,
                    format_args!("{} takes only stop commands", services::STOP),
                );
            }
        }
        loop {
            let c = match p.commands.receive() {
                Ok(Some(sample)) => *sample.payload(),
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!(rig = %self.cfg.rig, "receiving commands failed: {e:?}");
                    break;
                }
            };
            self.handle_command(p, c, STOP_RESERVE);
        }
        for schema in [&p.schema, &p.log_schema].into_iter().flatten() {
            // Delivers the history (the header) to subscribers that connected since.
            let _ = schema.update_connections();
        }
    }

    /// Answers `c` with `CommandRejected` and `why`.
    fn reject(&mut self, p: &Ports, c: Command, why: std::fmt::Arguments) {
        let mut answer = Event::new(
            EventKind::CommandRejected,
            self.last_state,
            self.last_fault,
            self.last_seq,
            "",
        );
        answer.command_id = c.id;
        answer.set_reason_fmt(why);
        self.stats.commands_rejected += 1;
        self.publish_event(p, answer);
    }

    /// Validates `c` and forwards it to the loop, leaving `reserve` slots of its ring free.
    fn handle_command(&mut self, p: &Ports, c: Command, reserve: usize) {
        let mut answer = Event::new(
            EventKind::CommandAccepted,
            self.last_state,
            self.last_fault,
            self.last_seq,
            "",
        );
        answer.command_id = c.id;
        match validate(&c, &self.cfg.limits) {
            Ok(kind) => {
                if self.command_tx.push_leaving(&c, reserve) {
                    self.stats.commands_accepted += 1;
                    answer.set_reason_fmt(format_args!("{} accepted", kind.name()));
                } else {
                    self.stats.commands_dropped += 1;
                    answer.kind = EventKind::CommandDropped as u32;
                    answer.set_reason_fmt(format_args!(
                        "{} dropped: loop's command queue full",
                        kind.name()
                    ));
                }
            }
            Err(r) => {
                self.stats.commands_rejected += 1;
                answer.kind = EventKind::CommandRejected as u32;
                answer.set_reason_fmt(format_args!("{r}"));
            }
        }
        self.publish_event(p, answer);
    }

    fn publish_event(&mut self, p: &Ports, e: Event) {
        let kind = EventKind::from_code(e.kind);
        let reason = e.reason_str();
        let rig = &self.cfg.rig;
        // One call site per kind: each has its own rate limit (crate::logging::limit), so a
        // flood of command answers never hides a fault or an overrun.
        match kind {
            Some(EventKind::Fault) => {
                tracing::warn!(%rig, ?kind, seq = e.seq, fault = e.fault, "{reason}")
            }
            Some(EventKind::Overrun) => {
                tracing::warn!(%rig, ?kind, seq = e.seq, fault = e.fault, "{reason}")
            }
            Some(EventKind::CommandRejected) => {
                tracing::warn!(%rig, ?kind, seq = e.seq, command = e.command_id, "{reason}")
            }
            Some(EventKind::CommandDropped) => {
                tracing::warn!(%rig, ?kind, seq = e.seq, command = e.command_id, "{reason}")
            }
            Some(EventKind::CommandAccepted) => {
                tracing::info!(%rig, ?kind, seq = e.seq, command = e.command_id, "{reason}")
            }
            _ => tracing::info!(%rig, ?kind, seq = e.seq, state = e.state, "{reason}"),
        }
        if p.events.send_copy(e).is_ok() & p.log_events.send_copy(e).is_ok() {
            self.stats.events_published += 1;
        }
    }
}
