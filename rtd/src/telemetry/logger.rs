//! `rtd-log`: subscribes to a rig's telemetry and writes the run CSV ([`ctl::run`]), with the
//! columns the daemon publishes (`RunSchema::from_artifact(..).header()`, the same as
//! `design simulate` writes) or, when none is published, [`RunSchema::generic`] ones.
//!
//! It counts lost samples from sequence gaps (`seq - last_seq - 1` per sample), keeps every
//! wake-up latency and compute time for exact percentiles, and stops — flushing the CSV — when
//! the stop flag is raised (SIGINT/SIGTERM in the binary), after `duration`, or, with
//! `until_daemon_exits`, once the daemon's publisher is gone and its queue drained.

use super::TelemetryError;
use super::sample::{MAX_J, MAX_S, MAX_U, MAX_X, MAX_Y, SAMPLE_VERSION, Sample};
use super::services::{self, SchemaText};
use ctl::run::{Counts, RunError, RunSchema, RunWriter};
use iceoryx2::prelude::*;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// A failure of `rtd-log`.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
    #[error("{path}: {source}")]
    Csv { path: PathBuf, source: RunError },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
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
    pub output: PathBuf,
    /// Stop after this long from the start.
    pub duration: Option<Duration>,
    /// Stop when the daemon's publisher has gone away (after one was seen).
    pub until_daemon_exits: bool,
    /// How often the subscriber is drained.
    pub poll_period: Duration,
    /// How long to wait for the controller's CSV header after connecting before falling back
    /// to numbered column names.
    pub schema_wait: Duration,
}

impl LogOptions {
    pub fn new(output: impl Into<PathBuf>) -> Self {
        LogOptions {
            rig: None,
            output: output.into(),
            duration: None,
            until_daemon_exits: false,
            poll_period: Duration::from_millis(1),
            schema_wait: Duration::from_millis(1000),
        }
    }
}

/// Percentiles of a distribution, ns.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Percentiles {
    pub p50: i64,
    pub p99: i64,
    pub p999: i64,
    pub max: i64,
}

impl Percentiles {
    /// Nearest-rank percentiles of `v` (sorted in place); all zero when empty.
    pub fn of(v: &mut [i64]) -> Self {
        if v.is_empty() {
            return Percentiles::default();
        }
        v.sort_unstable();
        let rank = |p: f64| v[(((p * v.len() as f64).ceil() as usize).max(1) - 1).min(v.len() - 1)];
        Percentiles {
            p50: rank(0.50),
            p99: rank(0.99),
            p999: rank(0.999),
            max: v[v.len() - 1],
        }
    }
}

/// What `rtd-log` saw; `--summary-json` writes it.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct LogSummary {
    /// Samples received (and written, unless malformed).
    pub samples: u64,
    /// Samples lost: the sum of the sequence gaps.
    pub lost: u64,
    pub first_seq: Option<u64>,
    pub last_seq: Option<u64>,
    /// Rows written to the CSV.
    pub rows: u64,
    /// Samples skipped: other version, counts above the maxima or not matching the header.
    pub malformed: u64,
    /// Times seq went backwards (a new daemon run); each restarts the gap count.
    pub restarts: u64,
    pub rig: String,
    /// Whether the columns carry the controller's names (else numbered).
    pub named_columns: bool,
    pub latency_ns: Percentiles,
    pub compute_ns: Percentiles,
    /// Wake-up latencies in 1-2-5 bins ([`super::bins`]).
    pub latency_histogram: Vec<super::bins::Bin>,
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
        let text = format!(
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
fn counts_of(s: &Sample) -> Option<Counts> {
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

struct Recorder {
    writer: Option<RunWriter<BufWriter<File>>>,
    schema: Option<RunSchema>,
    summary: LogSummary,
    latency: Vec<i64>,
    compute: Vec<i64>,
    path: PathBuf,
}

impl Recorder {
    fn record(&mut self, s: &Sample) -> Result<(), LogError> {
        self.summary.samples += 1;
        match self.summary.last_seq {
            None => self.summary.first_seq = Some(s.seq),
            Some(last) if s.seq > last => self.summary.lost += s.seq - last - 1,
            Some(_) => self.summary.restarts += 1,
        }
        self.summary.last_seq = Some(s.seq);
        let Some(counts) = counts_of(s) else {
            self.summary.malformed += 1;
            return Ok(());
        };
        if self.writer.is_none() {
            let schema = match self.schema.take() {
                Some(sc) if sc.counts() == counts => {
                    self.summary.named_columns = true;
                    sc
                }
                _ => RunSchema::generic(counts),
            };
            let file = File::create(&self.path).map_err(|source| LogError::Io {
                path: self.path.clone(),
                source,
            })?;
            let file = BufWriter::with_capacity(1 << 16, file);
            let w = RunWriter::new(file, schema).map_err(|source| LogError::Csv {
                path: self.path.clone(),
                source,
            })?;
            self.writer = Some(w);
        }
        let w = self.writer.as_mut().expect("created above");
        if w.schema().counts() != counts {
            self.summary.malformed += 1;
            return Ok(());
        }
        w.write_row(&s.row()).map_err(|source| LogError::Csv {
            path: self.path.clone(),
            source,
        })?;
        self.summary.rows += 1;
        self.latency.push(s.wakeup_latency_ns);
        self.compute.push(s.compute_ns as i64);
        Ok(())
    }

    fn finish(mut self) -> Result<LogSummary, LogError> {
        match self.writer.take() {
            Some(w) => {
                let f = w
                    .into_inner()
                    .map_err(|source| LogError::Csv {
                        path: self.path.clone(),
                        source,
                    })?
                    .into_inner()
                    .map_err(|e| LogError::Io {
                        path: self.path.clone(),
                        source: e.into_error(),
                    })?;
                f.sync_all().map_err(|source| LogError::Io {
                    path: self.path.clone(),
                    source,
                })?;
            }
            None => {
                // No sample arrived: still leave a file with the header we know.
                self.summary.named_columns = self.schema.is_some();
                let schema = self
                    .schema
                    .take()
                    .unwrap_or_else(|| RunSchema::generic(Counts::default()));
                let file = File::create(&self.path).map_err(|source| LogError::Io {
                    path: self.path.clone(),
                    source,
                })?;
                RunWriter::new(file, schema)
                    .and_then(|w| w.into_inner())
                    .map_err(|source| LogError::Csv {
                        path: self.path.clone(),
                        source,
                    })?;
            }
        }
        self.summary.latency_ns = Percentiles::of(&mut self.latency);
        self.summary.latency_histogram = super::bins::histogram(&self.latency);
        self.summary.compute_ns = Percentiles::of(&mut self.compute);
        Ok(self.summary)
    }
}

/// Runs the logger until `stop` is raised, the duration ends or (optionally) the daemon exits.
pub fn run(opts: &LogOptions, stop: &AtomicBool) -> Result<LogSummary, LogError> {
    let start = Instant::now();
    let done = |stop: &AtomicBool| {
        stop.load(Ordering::Relaxed) || opts.duration.is_some_and(|d| start.elapsed() >= d)
    };
    // The daemon's iceoryx2 root (FLEXARM_IOX2_ROOT), not necessarily iceoryx2's default.
    let node = super::root::node_builder()?
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| TelemetryError::NodeCreate {
            name: "rtd-log".into(),
            what: format!("{e:?}"),
        })?;
    let mut rec = Recorder {
        writer: None,
        schema: None,
        summary: LogSummary::default(),
        latency: Vec::with_capacity(1 << 16),
        compute: Vec::with_capacity(1 << 16),
        path: opts.output.clone(),
    };

    // Find the rig and wait for its telemetry service.
    let (rig, factory) = loop {
        if done(stop) {
            rec.summary.rig = opts.rig.clone().unwrap_or_default();
            return rec.finish();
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
            // The logger's own service: a process hogging `telemetry` cannot lock it out.
            && let Some(f) = services::open::<Sample>(&node, &rig, services::LOG_TELEMETRY)?
        {
            break (rig, f);
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    rec.summary.rig = rig.clone();
    let subscriber = services::telemetry_subscriber(&factory, &rig)?;

    // Samples that arrive while the header is awaited: kept, and written once it is known, so
    // that the subscriber's queue cannot overflow meanwhile (at 10 kHz it holds 0.1 s).
    let mut pending: Vec<Sample> = Vec::new();
    let keep = |pending: &mut Vec<Sample>| {
        while let Ok(Some(s)) = subscriber.receive() {
            pending.push(*s.payload());
        }
    };

    // The controller's column names, if the daemon publishes them. The daemon creates its
    // services one after the other: wait a little for this one to appear too.
    let until = Instant::now() + opts.schema_wait;
    let mut schema_service = services::open::<SchemaText>(&node, &rig, services::LOG_SCHEMA)?;
    while schema_service.is_none() && Instant::now() < until && !done(stop) {
        keep(&mut pending);
        std::thread::sleep(opts.poll_period);
        schema_service = services::open::<SchemaText>(&node, &rig, services::LOG_SCHEMA)?;
    }
    if let Some(sf) = schema_service {
        let sub = sf
            .subscriber_builder()
            .history_request(1)
            .create()
            .map_err(|e| TelemetryError::Service {
                service: format!("flexarm/{rig}/{}", services::LOG_SCHEMA),
                what: format!("{e:?}"),
            })?;
        while Instant::now() < until && !done(stop) {
            if let Ok(Some(s)) = sub.receive() {
                let header = s.payload().as_str().into_owned();
                let service = format!("flexarm/{rig}/{}", services::LOG_SCHEMA);
                let schema = RunSchema::from_header(&header, &service).map_err(|source| {
                    LogError::Schema {
                        rig: rig.clone(),
                        source,
                    }
                })?;
                rec.schema = Some(schema);
                break;
            }
            keep(&mut pending);
            std::thread::sleep(opts.poll_period);
        }
    }
    for s in &pending {
        rec.record(s)?;
    }
    drop(pending);

    // A sample received is a publisher seen, even one gone before this loop began.
    let mut seen_publisher = rec.summary.samples > 0;
    loop {
        let finished = done(stop);
        loop {
            match subscriber.receive() {
                Ok(Some(s)) => rec.record(s.payload())?,
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!(%rig, "receive failed: {e:?}");
                    break;
                }
            }
        }
        if finished {
            break;
        }
        if opts.until_daemon_exits {
            let publishers = factory.dynamic_config().number_of_publishers();
            if publishers > 0 {
                seen_publisher = true;
            } else if seen_publisher {
                // The publisher left; what it sent is already in our queue and was drained.
                break;
            }
        }
        std::thread::sleep(opts.poll_period);
    }
    rec.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let mut v: Vec<i64> = (1..=1000).rev().collect();
        let p = Percentiles::of(&mut v);
        assert_eq!(
            p,
            Percentiles {
                p50: 500,
                p99: 990,
                p999: 999,
                max: 1000
            }
        );
        assert_eq!(Percentiles::of(&mut []), Percentiles::default());
        assert_eq!(
            Percentiles::of(&mut [7]),
            Percentiles {
                p50: 7,
                p99: 7,
                p999: 7,
                max: 7
            }
        );
    }
}
