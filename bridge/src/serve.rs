//! The republisher: the rig's iceoryx2 telemetry, events and schema onto zenoh.
//!
//! One ordinary thread polls the iceoryx2 subscribers (as `rtd-log` does) and puts what arrives;
//! telemetry goes out with congestion control `Drop`, so a slow network loses samples (a remote
//! subscriber sees the gap from `seq`) and never holds the bridge back. A daemon that exits and
//! starts again is picked up again: the services are re-opened once their publisher is gone.

use crate::commands::{RateLimit, Verdict, judge, record};
use crate::keys::{self, key};
use crate::wire::from_bytes;
use crate::wire::{bytes_of, node_bytes};
use crate::{BridgeError, zerr};
use iceoryx2::prelude::*;
use iceoryx2::service::header::payload_header::PayloadHeader;
use rtd::telemetry::services::{self, SchemaText};
use rtd::telemetry::{Command, CommandKind, Event, Sample};
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// What `rtd-bridge serve` does.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    pub rig: String,
    pub poll_period: Duration,
    /// Stop after this long (tests, benches); `None`: until signalled.
    pub duration: Option<Duration>,
    /// Where every command received is recorded (JSON lines, appended); `None`: the log only.
    pub audit: Option<std::path::PathBuf>,
    /// Commands other than stop: this many a second, at most `burst` at once.
    pub rate: f64,
    pub burst: u32,
}

/// What the bridge forwarded.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct ServeStats {
    pub samples: u64,
    pub events: u64,
    pub schemas: u64,
    pub schema_queries: u64,
    /// Puts zenoh refused (a link going down mid-put): counted, the bridge carries on.
    pub put_errors: u64,
    pub commands_forwarded: u64,
    pub commands_refused: u64,
    /// Times the daemon's services were (re-)opened.
    pub opened: u64,
}

type Sub<T> = iceoryx2::port::subscriber::Subscriber<ipc::Service, T, ()>;
type IoxPub<T> = iceoryx2::port::publisher::Publisher<ipc::Service, T, ()>;

/// The iceoryx2 side of one daemon run.
struct Rig {
    factory:
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, Sample, ()>,
    samples: Sub<Sample>,
    events: Option<Sub<Event>>,
    schema: Option<Sub<SchemaText>>,
    command: Option<IoxPub<Command>>,
    stop: Option<IoxPub<Command>>,
}

fn open_rig(node: &Node<ipc::Service>, rig: &str) -> Result<Option<Rig>, BridgeError> {
    let Some(factory) = services::open::<Sample>(node, rig, "telemetry")? else {
        return Ok(None);
    };
    let samples = services::telemetry_subscriber(&factory, rig)?;
    Ok(Some(Rig {
        factory,
        samples,
        events: None,
        schema: None,
        command: None,
        stop: None,
    }))
}

fn port(e: impl std::fmt::Debug) -> BridgeError {
    BridgeError::Other(format!("iceoryx2: {e:?}"))
}

/// Runs the bridge until `stop`, the duration or an error.
pub fn serve(
    opts: &ServeOptions,
    session: &zenoh::Session,
    stop: &AtomicBool,
) -> Result<ServeStats, BridgeError> {
    let start = Instant::now();
    let rig = opts.rig.as_str();
    let node = rtd::telemetry::root::node_builder()?
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(port)?;
    let telemetry = session
        .declare_publisher(key(rig, keys::TELEMETRY)?)
        .congestion_control(zenoh::qos::CongestionControl::Drop)
        .priority(zenoh::qos::Priority::DataHigh)
        .express(true)
        .wait()
        .map_err(zerr)?;
    let events = session
        .declare_publisher(key(rig, keys::EVENTS)?)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .wait()
        .map_err(zerr)?;
    let schema_key = key(rig, keys::SCHEMA)?;
    let schema_pub = session
        .declare_publisher(schema_key.clone())
        .wait()
        .map_err(zerr)?;
    let schema_queries = session
        .declare_queryable(schema_key.clone())
        .wait()
        .map_err(zerr)?;
    let command_key = key(rig, keys::COMMAND)?;
    let command_queries = session
        .declare_queryable(command_key.clone())
        .wait()
        .map_err(zerr)?;
    // Stops only: a key of its own, so that access control can open it wider than `command`.
    let stop_key = key(rig, keys::STOP)?;
    let stop_queries = session
        .declare_queryable(stop_key.clone())
        .wait()
        .map_err(zerr)?;
    let mut audit = match &opts.audit {
        Some(p) => Some(
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(p)
                .map_err(|e| BridgeError::Other(format!("{}: {e}", p.display())))?,
        ),
        None => None,
    };
    let mut limit = RateLimit::new(opts.rate, opts.burst);
    let mut stats = ServeStats::default();
    let mut current: Option<Rig> = None;
    let mut schema_text: Option<(u128, String)> = None;
    let mut last_look = None::<Instant>;
    while !stop.load(Ordering::Relaxed) && opts.duration.is_none_or(|d| start.elapsed() < d) {
        let now = Instant::now();
        if last_look.is_none_or(|t| now - t >= Duration::from_millis(10)) {
            last_look = Some(now);
            if current
                .as_ref()
                .is_some_and(|r| r.factory.dynamic_config().number_of_publishers() == 0)
            {
                // The daemon left: what it sent is drained below first, then looked for anew.
                drain(&mut current, &telemetry, &events, &mut stats)?;
                current = None;
            }
            if current.is_none() {
                current = open_rig(&node, rig)?;
                stats.opened += u64::from(current.is_some());
            }
            if let Some(r) = &mut current {
                if r.events.is_none()
                    && let Some(f) = services::open::<Event>(&node, rig, "events")?
                {
                    let history = f.static_config().history_size();
                    r.events = Some(
                        f.subscriber_builder()
                            .history_request(history)
                            .create()
                            .map_err(port)?,
                    );
                }
                for (slot, leaf) in [(&mut r.command, "command"), (&mut r.stop, services::STOP)] {
                    if slot.is_none()
                        && let Some(f) = services::open::<Command>(&node, rig, leaf)?
                    {
                        *slot = f.publisher_builder().create().ok();
                    }
                }
                if r.schema.is_none()
                    && let Some(f) = services::open::<SchemaText>(&node, rig, "schema")?
                {
                    r.schema = Some(
                        f.subscriber_builder()
                            .history_request(1)
                            .create()
                            .map_err(port)?,
                    );
                }
            }
        }
        if let Some(r) = &current
            && let Some(sub) = &r.schema
        {
            while let Some(s) = sub.receive().map_err(port)? {
                let node_id = s.header().node_id().value();
                let text = s.payload().as_str().into_owned();
                let put = schema_pub
                    .put(text.clone())
                    .attachment(node_bytes(node_id).to_vec())
                    .wait();
                stats.put_errors += u64::from(put.is_err());
                schema_text = Some((node_id, text));
                stats.schemas += 1;
            }
        }
        while let Ok(Some(q)) = schema_queries.try_recv() {
            stats.schema_queries += 1;
            if let Some((node_id, text)) = &schema_text {
                let _ = q
                    .reply(schema_key.clone(), text.clone())
                    .attachment(node_bytes(*node_id).to_vec())
                    .wait();
            }
        }
        for (queries, stop_only) in [(&command_queries, false), (&stop_queries, true)] {
            while let Ok(Some(q)) = queries.try_recv() {
                let from = q
                    .attachment()
                    .and_then(|a| a.try_to_string().ok().map(|s| s.into_owned()))
                    .unwrap_or_else(|| "unnamed".into());
                let Some(c) = q
                    .payload()
                    .and_then(|p| from_bytes::<Command>(&p.to_bytes()))
                else {
                    let _ = q.reply_err("not a 40-byte flexarm command").wait();
                    stats.commands_refused += 1;
                    continue;
                };
                // A command the daemon cannot take yet costs no token of the rate.
                let open = current.as_ref().is_some_and(|r| r.command.is_some());
                let is_stop = c.kind() == Some(CommandKind::Stop);
                let mut verdict = if stop_only && !is_stop {
                    Verdict::Refuse("only stop commands on this key")
                } else if !open && !is_stop {
                    Verdict::Refuse("the daemon's command service is not open")
                } else {
                    judge(&c, &mut limit, Instant::now())
                };
                let target = match (verdict, &current) {
                    (Verdict::Stop, Some(r)) => r.stop.as_ref(),
                    (Verdict::Forward, Some(r)) => r.command.as_ref(),
                    _ => None,
                };
                if matches!(verdict, Verdict::Stop | Verdict::Forward) {
                    match target.map(|p| p.send_copy(c)) {
                        Some(Ok(_)) => {}
                        _ => verdict = Verdict::Refuse("the daemon's command service is not open"),
                    }
                }
                let unix = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0.0, |d| d.as_secs_f64());
                let line = record(&c, &from, verdict, unix);
                tracing::info!(target: "rtd_bridge::command", "{line}");
                if let Some(f) = &mut audit {
                    let _ = writeln!(f, "{line}");
                }
                match verdict {
                    Verdict::Refuse(why) => {
                        stats.commands_refused += 1;
                        let _ = q.reply_err(format!("refused: {why}")).wait();
                    }
                    _ => {
                        stats.commands_forwarded += 1;
                        let reply_key = if stop_only { &stop_key } else { &command_key };
                        let _ = q.reply(reply_key.clone(), "forwarded").wait();
                    }
                }
            }
        }
        drain(&mut current, &telemetry, &events, &mut stats)?;
        std::thread::sleep(opts.poll_period);
    }
    Ok(stats)
}

/// Puts every sample and event waiting on the iceoryx2 side.
fn drain(
    current: &mut Option<Rig>,
    telemetry: &zenoh::pubsub::Publisher<'_>,
    events: &zenoh::pubsub::Publisher<'_>,
    stats: &mut ServeStats,
) -> Result<(), BridgeError> {
    let Some(r) = current else { return Ok(()) };
    while let Some(s) = r.samples.receive().map_err(port)? {
        let node = node_bytes(s.header().node_id().value());
        let put = telemetry
            .put(bytes_of(s.payload()).to_vec())
            .attachment(node.to_vec())
            .wait();
        stats.samples += u64::from(put.is_ok());
        stats.put_errors += u64::from(put.is_err());
    }
    if let Some(sub) = &r.events {
        while let Some(e) = sub.receive().map_err(port)? {
            let node = node_bytes(e.header().node_id().value());
            let put = events
                .put(bytes_of(e.payload()).to_vec())
                .attachment(node.to_vec())
                .wait();
            stats.events += u64::from(put.is_ok());
            stats.put_errors += u64::from(put.is_err());
        }
    }
    Ok(())
}
