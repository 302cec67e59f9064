//! The client's iceoryx2 ports of one rig, opened when the daemon's services exist.

use super::ClientError;
use super::pending::Pending;
use crate::telemetry::services::{self, SchemaText};
use crate::telemetry::{Command, CommandKind, Event, LoopState, Sample, TelemetryError};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use std::time::{Duration, Instant};

type Factory<T> = PubSubFactory<ipc::Service, T, ()>;

/// The newest sample's facts a status reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newest {
    pub seq: u64,
    pub payload_kg: f64,
}

struct Open {
    telemetry: Factory<Sample>,
    samples: Subscriber<ipc::Service, Sample, ()>,
    events: Subscriber<ipc::Service, Event, ()>,
    command: Factory<Command>,
    stop: Factory<Command>,
    /// Made at the first command (each one takes one of the service's publisher slots).
    command_pub: Option<Publisher<ipc::Service, Command, ()>>,
    stop_pub: Option<Publisher<ipc::Service, Command, ()>>,
    schema: Option<Subscriber<ipc::Service, SchemaText, ()>>,
    /// The index of the schedule's payload axis in `Sample::sched`, from the schema.
    payload_axis: Option<usize>,
    _schema_factory: Option<Factory<SchemaText>>,
}

pub struct Ports {
    rig: String,
    node: Node<ipc::Service>,
    open: Option<Open>,
}

fn err(rig: &str, leaf: &str, e: impl std::fmt::Debug) -> ClientError {
    TelemetryError::Service {
        service: format!("flexarm/{rig}/{leaf}"),
        what: format!("{e:?}"),
    }
    .into()
}

impl Ports {
    pub fn new(rig: &str) -> Result<Self, ClientError> {
        let node = crate::telemetry::root::client_node("rtd ctl")?;
        Ok(Ports {
            rig: rig.to_string(),
            node,
            open: None,
        })
    }

    /// Opens the rig's services, retrying until `end`; `NoDaemon` if they do not exist then.
    pub fn open_until(&mut self, end: Instant) -> Result<(), ClientError> {
        loop {
            if self.open.is_some() {
                return Ok(());
            }
            if let Some(o) = self.try_open()? {
                self.open = Some(o);
                return Ok(());
            }
            if Instant::now() >= end {
                return Err(ClientError::NoDaemon {
                    rig: self.rig.clone(),
                    what: format!(
                        "its services flexarm/{}/* do not exist (is rtd running with this \
                         rig or --telemetry-name, and the same {}?)",
                        self.rig,
                        crate::telemetry::root::ENV
                    ),
                });
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    fn try_open(&self) -> Result<Option<Open>, ClientError> {
        let (node, rig) = (&self.node, self.rig.as_str());
        let Some(telemetry) = services::open::<Sample>(node, rig, "telemetry")? else {
            return Ok(None);
        };
        let (Some(events_f), Some(command), Some(stop)) = (
            services::open::<Event>(node, rig, "events")?,
            services::open::<Command>(node, rig, "command")?,
            services::open::<Command>(node, rig, services::STOP)?,
        ) else {
            return Ok(None);
        };
        let samples = services::telemetry_subscriber(&telemetry, rig)?;
        let buffer = events_f.static_config().subscriber_max_buffer_size();
        let events = events_f
            .subscriber_builder()
            .buffer_size(buffer)
            // What happened before this client connected is not an answer of its commands.
            .history_request(0)
            .create()
            .map_err(|e| err(rig, "events", e))?;
        let schema_f = services::open::<SchemaText>(node, rig, "schema")?;
        let schema = match &schema_f {
            Some(f) => Some(
                f.subscriber_builder()
                    .history_request(1)
                    .create()
                    .map_err(|e| err(rig, "schema", e))?,
            ),
            None => None,
        };
        Ok(Some(Open {
            telemetry,
            samples,
            events,
            command,
            stop,
            command_pub: None,
            stop_pub: None,
            schema,
            payload_axis: None,
            _schema_factory: schema_f,
        }))
    }

    /// Whether the daemon's publisher is there.
    pub fn daemon_alive(&self) -> bool {
        self.open
            .as_ref()
            .is_some_and(|o| o.telemetry.dynamic_config().number_of_publishers() > 0)
    }

    /// Feeds everything received to `p`; returns the newest sample's facts, if any came.
    pub fn drain(&mut self, p: &mut Pending, now: Instant) -> Option<Newest> {
        let o = self.open.as_mut()?;
        if let Some(s) = &o.schema {
            while let Ok(Some(h)) = s.receive() {
                o.payload_axis = payload_axis(&h.payload().as_str());
            }
        }
        let mut newest = None;
        while let Ok(Some(s)) = o.samples.receive() {
            let s = s.payload();
            let state = LoopState::from_code(s.state).unwrap_or(LoopState::Fault);
            p.sample(s.seq, state, now);
            let n_s = (s.n_s as usize).min(s.sched.len());
            let payload_kg = match o.payload_axis {
                Some(k) if k < n_s => s.sched[k],
                _ => s.payload_est,
            };
            newest = Some(Newest {
                seq: s.seq,
                payload_kg,
            });
        }
        while let Ok(Some(e)) = o.events.receive() {
            p.event(e.payload());
        }
        newest
    }

    /// The next event, for a watcher.
    pub fn watch(&mut self) -> Result<Option<Event>, ClientError> {
        let Some(o) = self.open.as_mut() else {
            return Ok(None);
        };
        match o.events.receive() {
            Ok(Some(e)) => Ok(Some(*e.payload())),
            Ok(None) => Ok(None),
            Err(e) => Err(err(&self.rig, "events", e)),
        }
    }

    /// Sends `c`: a stop on the stop service (or, when its two publisher slots are taken, on
    /// `command`), any other on `command`. The publishers are made at their first use and
    /// kept: a sample sent stays valid only while its publisher lives.
    pub fn publish(&mut self, c: &Command) -> Result<(), ClientError> {
        let rig = self.rig.clone();
        let o = self.open.as_mut().ok_or_else(|| ClientError::NoDaemon {
            rig: rig.clone(),
            what: "not connected".into(),
        })?;
        if c.kind() == Some(CommandKind::Stop) {
            if o.stop_pub.is_none() {
                o.stop_pub = o.stop.publisher_builder().create().ok();
            }
            if let Some(p) = &o.stop_pub {
                return p
                    .send_copy(*c)
                    .map(|_| ())
                    .map_err(|e| err(&rig, services::STOP, e));
            }
        }
        if o.command_pub.is_none() {
            o.command_pub = Some(
                o.command
                    .publisher_builder()
                    .create()
                    .map_err(|e| err(&rig, "command", e))?,
            );
        }
        if let Some(p) = &o.command_pub {
            p.send_copy(*c).map_err(|e| err(&rig, "command", e))?;
        }
        Ok(())
    }
}

/// The index of the `payload` axis among a run header's `sched_` columns.
fn payload_axis(header: &str) -> Option<usize> {
    let schema = ctl::run::RunSchema::from_header(header, "schema").ok()?;
    schema.sched.iter().position(|s| s.name == "payload")
}

#[cfg(test)]
mod tests {
    use super::*;
    use ctl::Signal;

    #[test]
    fn the_payload_axis_is_found_by_name_in_the_header() {
        let sig = |n: &str, u: &str| Signal {
            name: n.into(),
            unit: u.into(),
        };
        let mut s = ctl::run::RunSchema::generic(ctl::run::Counts {
            joints: 1,
            measurements: 2,
            inputs: 1,
            states: 2,
            controlled: 2,
            sched: 0,
        });
        assert_eq!(payload_axis(&s.header()), None);
        s.sched = vec![sig("theta_b1", "rad"), sig("payload", "kg")];
        assert_eq!(payload_axis(&s.header()), Some(1));
        assert_eq!(payload_axis("not a header"), None);
    }
}
