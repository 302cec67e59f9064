//! `rtd-log`: subscribes to a rig's telemetry and events and writes them to run files: the run
//! CSV ([`ctl::run`]), with the columns the daemon publishes (`RunSchema::from_artifact(..)
//! .header()`, the same as `design simulate` writes) or, when none is published,
//! [`RunSchema::generic`] ones, and the events beside it as JSON lines.
//!
//! It keeps every row it is given: it never opens an existing file (`run.csv`
//! taken → `run.1.csv`, [`runfiles`]); every daemon run gets its own files ([`recorder`]);
//! rows reach the file within 64 rows or 50 ms, and are fsynced at the end ([`linefile`]);
//! a failed write (full disk, EIO) leaves the file at its last whole row, counts the rows
//! that did not make it, and ends the logger with an error. It counts lost samples from
//! sequence gaps (`seq - last_seq - 1` per sample) and keeps streaming histograms of the
//! wake-up latency and compute time ([`stats`]: constant memory). It stops when the stop flag
//! is raised (SIGINT/SIGTERM in the binary), after `duration`, or, with `until_daemon_exits`,
//! once the daemon's publisher is gone and its queue drained.

pub mod linefile;
pub mod recorder;
pub mod runfiles;
pub mod stats;

use super::TelemetryError;
use super::sample::{Event, MAX_J, MAX_S, MAX_U, MAX_X, MAX_Y, SAMPLE_VERSION, Sample};
use super::services::{self, SchemaText};
use ctl::run::{Counts, RunError, RunSchema};
use iceoryx2::prelude::*;
use iceoryx2::service::header::payload_header::PayloadHeader;
use recorder::Recorder;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// A failure of `rtd-log` before or outside its files (those end up in
/// [`LogSummary::write_error`], with the summary).
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
    #[error("several rigs publish telemetry ({0}); choose one with --rig")]
    AmbiguousRig(String),
    #[error("the schema of rig {rig} is not a run CSV header: {source}")]
    Schema { rig: String, source: RunError },
}

/// What `rtd-log` does.
#[derive(Debug, Clone)]
pub struct LogOptions {
    /// The rig; `None` picks the only rig whose telemetry service exists (waiting for one).
    pub rig: Option<String>,
    /// The first run's CSV; later runs (or when it exists) `<stem>.1.<ext>`, … Events go to
    /// `<stem>.events.jsonl` beside it.
    pub output: PathBuf,
    /// Stop after this long from the start.
    pub duration: Option<Duration>,
    /// Stop when the daemon's publisher has gone away (after one was seen).
    pub until_daemon_exits: bool,
    /// How often the subscribers are drained.
    pub poll_period: Duration,
    /// How long the first samples of a run are held waiting for its CSV header (while a
    /// header publisher exists) before falling back to numbered column names. Part of the
    /// bound on unwritten rows: keep it well under 100 ms.
    pub schema_wait: Duration,
    /// When rows are written to the file.
    pub flush: linefile::FlushPolicy,
}

impl LogOptions {
    pub fn new(output: impl Into<PathBuf>) -> Self {
        LogOptions {
            rig: None,
            output: output.into(),
            duration: None,
            until_daemon_exits: false,
            poll_period: Duration::from_millis(1),
            schema_wait: Duration::from_millis(50),
            flush: linefile::FlushPolicy::default(),
        }
    }
}

/// Percentiles of a distribution, ns (within 0.8 %, see [`stats`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Percentiles {
    pub p50: i64,
    pub p99: i64,
    pub p999: i64,
    pub max: i64,
}

/// What `rtd-log` saw; `--summary-json` writes it.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct LogSummary {
    /// Samples received.
    pub samples: u64,
    /// Samples lost: the sum of the sequence gaps within each run.
    pub lost: u64,
    pub first_seq: Option<u64>,
    pub last_seq: Option<u64>,
    /// Rows on the files.
    pub rows: u64,
    /// Rows received that are not on a file: a write failed (see `write_error`).
    pub rows_unwritten: u64,
    /// Samples skipped: other version, counts above the maxima or not matching the header.
    pub malformed: u64,
    /// New daemon runs after the first (its node changed, or seq went back): each got new
    /// files and restarts the gap count.
    pub restarts: u64,
    /// Events on the files.
    pub events: u64,
    pub events_unwritten: u64,
    /// Events of a daemon run that never sent a sample, beyond what is held for it.
    pub events_dropped: u64,
    pub rig: String,
    /// Whether every file's columns carry the controller's names (else numbered).
    pub named_columns: bool,
    pub latency_ns: Percentiles,
    pub compute_ns: Percentiles,
    /// Wake-up latencies in 1-2-5 bins ([`super::bins`]).
    pub latency_histogram: Vec<super::bins::Bin>,
    /// One entry per run file, in order.
    pub runs: Vec<runfiles::RunFileSummary>,
    /// The first file that could not be created or written, and why: the logger stopped
    /// there (and `rtd-log` exits non-zero).
    pub write_error: Option<String>,
}

impl LogSummary {
    /// A few human-readable lines.
    pub fn text(&self) -> String {
        let seq = |s: Option<u64>| s.map_or("-".to_string(), |v| v.to_string());
        // A logger started (or restarted) while the daemon runs sees the run from its first
        // sample on: say what it missed before it.
        let joined = match self.first_seq {
            Some(f) if f > 0 => {
                format!("\njoined mid-run: seq 0..{} ({f} samples) not seen", f - 1)
            }
            _ => String::new(),
        };
        let mut text = format!(
            "rig {}: {} samples, {} lost (seq {}..{}), {} rows, {} malformed\n\
             wake-up latency ns: p50 {} p99 {} p99.9 {} max {}\n\
             compute time ns:    p50 {} p99 {} p99.9 {} max {}",
            self.rig,
            self.samples,
            self.lost,
            seq(self.first_seq),
            seq(self.last_seq),
            self.rows,
            self.malformed,
            self.latency_ns.p50,
            self.latency_ns.p99,
            self.latency_ns.p999,
            self.latency_ns.max,
            self.compute_ns.p50,
            self.compute_ns.p99,
            self.compute_ns.p999,
            self.compute_ns.max,
        );
        for r in &self.runs {
            text += &format!(
                "\n{}: {} rows (seq {}..{}), {}: {} events",
                r.csv.display(),
                r.rows,
                seq(r.first_seq),
                seq(r.last_seq),
                r.events_file.display(),
                r.events
            );
        }
        if let Some(e) = &self.write_error {
            text += &format!(
                "\nWRITE FAILED: {e}: {} rows and {} events not written (the files end at their last whole line)",
                self.rows_unwritten, self.events_unwritten
            );
        }
        text + &joined
    }
}

/// The names of rigs that currently have a telemetry service.
pub fn rigs_with_telemetry() -> Result<Vec<String>, TelemetryError> {
    let mut rigs = Vec::new();
    ipc::Service::list(super::root::config()?, |details| {
        let name = details.static_details.name().to_string();
        if let Some(rig) = name
            .strip_prefix("flexarm/")
            .and_then(|r| r.strip_suffix(&format!("/{}", services::LOG_TELEMETRY)))
        {
            rigs.push(rig.to_string());
        }
        CallbackProgression::Continue
    })
    .map_err(|e| TelemetryError::Service {
        service: format!("flexarm/*/{}", services::LOG_TELEMETRY),
        what: format!("{e:?}"),
    })?;
    rigs.sort();
    rigs.dedup();
    Ok(rigs)
}

/// The group sizes of a sample, `None` for another version or counts above the maxima.
pub fn counts_of(s: &Sample) -> Option<Counts> {
    let ok = s.version == SAMPLE_VERSION
        && (s.n_j as usize) <= MAX_J
        && (s.n_y as usize) <= MAX_Y
        && (s.n_u as usize) <= MAX_U
        && (s.n_x as usize) <= MAX_X
        && (s.n_s as usize) <= MAX_S;
    ok.then_some(Counts {
        joints: s.n_j as usize,
        measurements: s.n_y as usize,
        inputs: s.n_u as usize,
        states: s.n_x as usize,
        // A sample carries the positions and the velocities of its joints.
        controlled: 2 * s.n_j as usize,
        sched: s.n_s as usize,
    })
}

/// The id of the iceoryx2 node that sent a sample: one per daemon process.
fn node_of<H: PayloadHeader>(h: &H) -> u128 {
    h.node_id().value()
}

/// Runs the logger until `stop` is raised, the duration ends, (optionally) the daemon exits,
/// or a file cannot be written ([`LogSummary::write_error`]).
pub fn run(opts: &LogOptions, stop: &AtomicBool) -> Result<LogSummary, LogError> {
    let start = Instant::now();
    let done = |stop: &AtomicBool| {
        stop.load(Ordering::Relaxed) || opts.duration.is_some_and(|d| start.elapsed() >= d)
    };
    // The daemon's iceoryx2 root (FLEXARM_IOX2_ROOT), not necessarily iceoryx2's default.
    let node = super::root::client_node("rtd-log")?;
    let mut rec = Recorder::new(&opts.output, opts.flush, opts.schema_wait);

    // Find the rig and wait for its telemetry service.
    let (rig, factory) = loop {
        if done(stop) {
            rec.set_rig(opts.rig.as_deref().unwrap_or_default());
            return Ok(rec.finish());
        }
        let rig = match &opts.rig {
            Some(r) => Some(r.clone()),
            None => {
                let rigs = rigs_with_telemetry()?;
                match rigs.len() {
                    0 => None,
                    1 => rigs.into_iter().next(),
                    _ => return Err(LogError::AmbiguousRig(rigs.join(", "))),
                }
            }
        };
        if let Some(rig) = rig
            && let Some(f) = services::open::<Sample>(&node, &rig, services::LOG_TELEMETRY)?
        {
            break (rig, f);
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    rec.set_rig(&rig);
    let subscriber = services::telemetry_subscriber(&factory, &rig)?;
    let port_err = |leaf: &str, e: &dyn std::fmt::Debug| TelemetryError::Service {
        service: format!("flexarm/{rig}/{leaf}"),
        what: format!("{e:?}"),
    };

    // The header and events services: the daemon creates them right after `telemetry`, so
    // they are looked for until they exist (at most every 10 ms).
    let mut schema = None;
    let mut events = None;
    let mut last_look: Option<Instant> = None;
    let mut seen_publisher = false;
    let mut daemon_gone = false;
    loop {
        let finished = daemon_gone || done(stop);
        loop {
            match subscriber.receive() {
                Ok(Some(s)) => rec.sample(node_of(s.header()), s.payload(), Instant::now()),
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!(%rig, "receive failed: {e:?}");
                    break;
                }
            }
        }
        let now = Instant::now();
        if (schema.is_none() || events.is_none())
            && last_look.is_none_or(|t| now - t >= Duration::from_millis(10))
        {
            last_look = Some(now);
            if schema.is_none()
                && let Some(f) = services::open::<SchemaText>(&node, &rig, services::LOG_SCHEMA)?
            {
                let sub = f
                    .subscriber_builder()
                    .history_request(1)
                    .create()
                    .map_err(|e| port_err(services::LOG_SCHEMA, &e))?;
                schema = Some((f, sub));
            }
            if events.is_none()
                && let Some(f) = services::open::<Event>(&node, &rig, services::LOG_EVENTS)?
            {
                let config = f.static_config();
                let buffer = config.subscriber_max_buffer_size();
                // The events sent before the logger connected, as far as the service keeps.
                let history = config.history_size().min(buffer);
                let sub = f
                    .subscriber_builder()
                    .buffer_size(buffer)
                    .history_request(history)
                    .create()
                    .map_err(|e| port_err(services::LOG_EVENTS, &e))?;
                events = Some(sub);
            }
        }
        if let Some((_, sub)) = &schema {
            while let Ok(Some(s)) = sub.receive() {
                let header = s.payload().as_str().into_owned();
                let service = format!("flexarm/{rig}/{}", services::LOG_SCHEMA);
                let parsed = RunSchema::from_header(&header, &service).map_err(|source| {
                    LogError::Schema {
                        rig: rig.clone(),
                        source,
                    }
                })?;
                rec.schema(node_of(s.header()), parsed);
            }
        }
        if let Some(sub) = &events {
            while let Ok(Some(e)) = sub.receive() {
                rec.event(node_of(e.header()), e.payload());
            }
        }
        let header_may_come = !finished
            && schema
                .as_ref()
                .is_some_and(|(f, _)| f.dynamic_config().number_of_publishers() > 0);
        rec.settle(now, header_may_come);
        rec.tick(now);
        if finished || rec.failed() {
            break;
        }
        if opts.until_daemon_exits {
            // A sample received is a publisher seen, even one gone before this loop began.
            seen_publisher |= rec.samples() > 0;
            if factory.dynamic_config().number_of_publishers() > 0 {
                seen_publisher = true;
            } else if seen_publisher {
                // The publisher left: one more pass drains what it sent before.
                daemon_gone = true;
            }
        }
        std::thread::sleep(opts.poll_period);
    }
    Ok(rec.finish())
}
