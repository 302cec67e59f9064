//! The scope's thread: an iceoryx2 subscriber of `telemetry`, `events` and `schema` that
//! drains its queues every few milliseconds into the envelope and the store. Safe overflow
//! on every service: a reader that falls behind loses its oldest samples (counted from the
//! seq gaps), and the daemon's publisher never waits for it.

use super::envelope::Envelope;
use super::store::{ScopeEvent, Store};
use super::traces::Traces;
use crate::telemetry::services::{self, SchemaText};
use crate::telemetry::{Event, EventKind, LoopState, Sample, TelemetryError};
use ctl::run::RunSchema;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often the queues are drained: 1024 queued samples last 1 s at 1 kHz, 0.1 s at 10 kHz.
pub const POLL: Duration = Duration::from_millis(2);
/// How often the services are looked for while the daemon is absent.
const LOOK: Duration = Duration::from_millis(50);

struct Ports {
    _factories: (Factory<Sample>, Factory<Event>, Factory<SchemaText>),
    samples: Subscriber<ipc::Service, Sample, ()>,
    events: Subscriber<ipc::Service, Event, ()>,
    schema: Subscriber<ipc::Service, SchemaText, ()>,
}

type Factory<T> = PubSubFactory<ipc::Service, T, ()>;

/// The reader's own state (the store is shared with readers of frames).
pub struct Reader {
    rig: String,
    node: Node<ipc::Service>,
    ports: Option<Ports>,
    last_look: Option<Instant>,
    envelope: Envelope,
    /// The newest header, if any.
    schema: Option<RunSchema>,
    traces: Option<Traces>,
    /// A header arrived since the traces were made.
    renamed: bool,
    /// The run's node and last seq, to count gaps and see restarts.
    last: Option<(u128, u64, u64)>,
    last_sample_at: Instant,
    values: Vec<f64>,
    store: Arc<Mutex<Store>>,
}

fn port_err(rig: &str, leaf: &str, e: impl std::fmt::Debug) -> TelemetryError {
    TelemetryError::Service {
        service: format!("flexarm/{rig}/{leaf}"),
        what: format!("{e:?}"),
    }
}

impl Reader {
    pub fn new(
        rig: &str,
        bucket_ns: u64,
        store: Arc<Mutex<Store>>,
    ) -> Result<Self, TelemetryError> {
        let node = crate::telemetry::root::client_node("scope")?;
        Ok(Reader {
            rig: rig.to_string(),
            node,
            ports: None,
            last_look: None,
            envelope: Envelope::new(bucket_ns),
            schema: None,
            traces: None,
            renamed: false,
            last: None,
            last_sample_at: Instant::now(),
            values: Vec::new(),
            store,
        })
    }

    /// Runs until `stop`.
    pub fn run(&mut self, stop: &AtomicBool) {
        while !stop.load(Ordering::Acquire) {
            if let Err(e) = self.step() {
                tracing::warn!(rig = %self.rig, "scope: {e}");
                self.ports = None;
            }
            std::thread::sleep(POLL);
        }
    }

    fn open(&mut self) -> Result<(), TelemetryError> {
        let now = Instant::now();
        if self.ports.is_some() || self.last_look.is_some_and(|t| now - t < LOOK) {
            return Ok(());
        }
        self.last_look = Some(now);
        let (node, rig) = (&self.node, self.rig.as_str());
        let Some(telemetry) = services::open::<Sample>(node, rig, "telemetry")? else {
            return Ok(());
        };
        // The daemon creates `events` and `schema` right after `telemetry`: all or none.
        let (Some(events_f), Some(schema_f)) = (
            services::open::<Event>(node, rig, "events")?,
            services::open::<SchemaText>(node, rig, "schema")?,
        ) else {
            return Ok(());
        };
        let samples = services::telemetry_subscriber(&telemetry, rig)?;
        let buffer = events_f.static_config().subscriber_max_buffer_size();
        // The events kept as history too: a panel opened mid-run shows the last changes.
        let events = events_f
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(|e| port_err(rig, "events", e))?;
        let schema = schema_f
            .subscriber_builder()
            .history_request(1)
            .create()
            .map_err(|e| port_err(rig, "schema", e))?;
        self.ports = Some(Ports {
            _factories: (telemetry, events_f, schema_f),
            samples,
            events,
            schema,
        });
        Ok(())
    }

    /// One drain of every queue. The ports are kept when the daemon ends: the next daemon
    /// opens the same services (the scope holds them) and its samples arrive on them.
    pub fn step(&mut self) -> Result<(), TelemetryError> {
        self.open()?;
        let Some(p) = self.ports.take() else {
            return Ok(());
        };
        let result = self.drain(&p);
        self.ports = Some(p);
        result
    }

    fn drain(&mut self, p: &Ports) -> Result<(), TelemetryError> {
        let rig = self.rig.clone();
        while let Some(h) = p
            .schema
            .receive()
            .map_err(|e| port_err(&rig, "schema", e))?
        {
            self.schema = RunSchema::from_header(&h.payload().as_str(), "schema").ok();
            // Named traces from the next sample on.
            self.renamed = true;
        }
        let shared = self.store.clone();
        let mut store = shared.lock().unwrap_or_else(|e| e.into_inner());
        let now = Instant::now();
        while let Some(s) = p
            .samples
            .receive()
            .map_err(|e| port_err(&rig, "telemetry", e))?
        {
            let node = s.header().node_id().value();
            self.sample(&mut store, node, s.payload());
            self.last_sample_at = now;
        }
        while let Some(e) = p
            .events
            .receive()
            .map_err(|e| port_err(&rig, "events", e))?
        {
            let e = *e.payload();
            store.event(self.scope_event(&e));
        }
        // A paused stream (the daemon ended or stalls): show its last bucket.
        let pause =
            Duration::from_nanos(2 * self.envelope.bucket_ns()).max(Duration::from_millis(50));
        if self.envelope.is_open()
            && now - self.last_sample_at >= pause
            && let Some(b) = self.envelope.flush()
        {
            store.bucket(b);
        }
        Ok(())
    }

    fn sample(&mut self, store: &mut Store, node: u128, s: &Sample) {
        store.samples_seen += 1;
        let restart = match self.last {
            Some((n, seq, _)) => n != node || s.seq <= seq,
            None => true,
        };
        if let Some((_, seq, _)) = self.last
            && !restart
        {
            store.samples_lost += s.seq - seq - 1;
        }
        let fits = self.traces.as_ref().is_some_and(|t| t.fits(s));
        if restart || !fits || self.renamed {
            let Some(counts) = crate::telemetry::logger::counts_of(s) else {
                return; // another version: counted as seen, not shown
            };
            let traces = self
                .schema
                .as_ref()
                .and_then(|h| Traces::from_schema(h, counts))
                .unwrap_or_else(|| Traces::generic(counts));
            if restart || !fits {
                // Another run or other signals: a new time axis or other columns.
                if let Some(b) = self.envelope.flush() {
                    store.bucket(b);
                }
                store.new_run(traces.meta.clone());
                if restart && self.last.is_some() {
                    store.event(ScopeEvent {
                        t: s.t_ns as f64 / 1e9,
                        kind: "scope".into(),
                        text: format!("new run from seq {}", s.seq),
                    });
                }
            } else {
                // The header came after the first samples: the same signals, named.
                store.signals = traces.meta.clone();
            }
            self.traces = Some(traces);
            self.renamed = false;
        }
        self.last = Some((node, s.seq, s.t_ns));
        store.state = LoopState::from_code(s.state)
            .map_or("unknown", LoopState::name)
            .into();
        if let Some(t) = &self.traces {
            t.values(s, &mut self.values);
            if let Some(b) = self.envelope.push(s.t_ns, &self.values) {
                store.bucket(b);
            }
        }
        // The final sample carries no latency (the loop has ended).
        let terminal = matches!(
            LoopState::from_code(s.state),
            Some(LoopState::Safe | LoopState::Fault)
        );
        if terminal {
            if let Some(b) = self.envelope.flush() {
                store.bucket(b);
            }
        } else {
            store.latency(s.wakeup_latency_ns);
        }
    }

    /// The event, timed from the newest sample's seq and time.
    fn scope_event(&self, e: &Event) -> ScopeEvent {
        let t = match self.last {
            Some((_, seq, t_ns)) if seq > 0 => {
                let period = t_ns as f64 / seq as f64;
                (t_ns as f64 + (e.seq as f64 - seq as f64) * period) / 1e9
            }
            _ => 0.0,
        };
        let reason = e.reason_str();
        let state = LoopState::name_of(e.state);
        let text = match EventKind::from_code(e.kind) {
            Some(EventKind::StateChanged) => format!("{state}: {reason}"),
            Some(
                EventKind::CommandAccepted | EventKind::CommandRejected | EventKind::CommandDropped,
            ) => format!("command {}: {reason}", e.command_id),
            _ => reason.into_owned(),
        };
        ScopeEvent {
            t: t.max(0.0),
            kind: EventKind::name_of(e.kind).into(),
            text,
        }
    }
}
