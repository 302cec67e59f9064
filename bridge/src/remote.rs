//! The remote logger: a rig's zenoh telemetry into the run files `rtd-log` writes, through
//! `rtd-log`'s own recorder (`rtd::telemetry::logger::recorder`), so the files are the same:
//! the named columns, the `#` notes that `design replay` reads, the events beside them.

use crate::keys::{self, key};
use crate::wire::{from_bytes, node_from};
use crate::{BridgeError, zerr};
use rtd::telemetry::logger::recorder::Recorder;
use rtd::telemetry::logger::{LogSummary, linefile::FlushPolicy, parse_schema_text};
use rtd::telemetry::{Event, LoopState, Sample};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// What `rtd-bridge log` does.
#[derive(Debug, Clone)]
pub struct RemoteLogOptions {
    pub rig: String,
    pub output: PathBuf,
    pub duration: Option<Duration>,
    /// End this long after a run's final sample (state safe or fault) arrived.
    pub after_final: Option<Duration>,
    pub schema_wait: Duration,
}

/// What the remote logger saw beyond `rtd-log`'s summary.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RemoteStats {
    /// Payloads that were not a [`Sample`] or an [`Event`] (another size, or no node id).
    pub undecodable: u64,
    /// Delay from the loop to this logger, above the fastest sample's, µs (p50, p99, max): the
    /// arrival time less the sample's `t_ns`, less the smallest such difference of the run. The
    /// smallest is the loop's own compute, the bridge's poll and the network at their best, so
    /// these are what queues and the network add on top.
    pub delay_above_min_us: [f64; 3],
}

/// p50, p99 and max of `d` (ns) above its minimum, µs.
fn above_min(d: &mut [i64]) -> [f64; 3] {
    if d.is_empty() {
        return [0.0; 3];
    }
    d.sort_unstable();
    let min = d[0];
    let at = |q: f64| (d[((d.len() - 1) as f64 * q).round() as usize] - min) as f64 / 1e3;
    [at(0.5), at(0.99), at(1.0)]
}

fn node_of(s: &zenoh::sample::Sample) -> Option<u128> {
    node_from(&s.attachment()?.to_bytes())
}

/// Logs until `stop`, the duration, or `after_final` past a run's final sample.
pub fn log(
    opts: &RemoteLogOptions,
    session: &zenoh::Session,
    stop: &AtomicBool,
) -> Result<(LogSummary, RemoteStats), BridgeError> {
    let start = Instant::now();
    let rig = opts.rig.as_str();
    let big = || zenoh::handlers::FifoChannel::new(1 << 16);
    let samples = session
        .declare_subscriber(key(rig, keys::TELEMETRY)?)
        .with(big())
        .wait()
        .map_err(zerr)?;
    let events = session
        .declare_subscriber(key(rig, keys::EVENTS)?)
        .with(big())
        .wait()
        .map_err(zerr)?;
    let schema_key = key(rig, keys::SCHEMA)?;
    let schemas = session
        .declare_subscriber(schema_key.clone())
        .wait()
        .map_err(zerr)?;
    let mut rec = Recorder::new(&opts.output, FlushPolicy::default(), opts.schema_wait);
    rec.set_rig(rig);
    let mut stats = RemoteStats::default();
    let mut delays: Vec<i64> = Vec::new();
    let mut ended_at = None::<Instant>;
    let mut asked = None::<Instant>;
    let mut have_schema = false;
    let service = schema_key.clone();
    let take_schema = |rec: &mut Recorder, s: &zenoh::sample::Sample| {
        let (Some(node), Ok(text)) = (node_of(s), s.payload().try_to_string()) else {
            return false;
        };
        match parse_schema_text(&text, &service) {
            Ok((schema, notes)) => {
                rec.schema(node, schema, notes);
                true
            }
            Err(e) => {
                tracing::warn!("{service}: {e}");
                false
            }
        }
    };
    loop {
        let now = Instant::now();
        if stop.load(Ordering::Relaxed)
            || opts.duration.is_some_and(|d| start.elapsed() >= d)
            || ended_at
                .zip(opts.after_final)
                .is_some_and(|(t, d)| now - t >= d)
        {
            break;
        }
        // A late subscriber asks for the schema (the bridge's queryable), every 100 ms until
        // it has one; later changes arrive as publications.
        if !have_schema && asked.is_none_or(|t| now - t >= Duration::from_millis(100)) {
            asked = Some(now);
            let replies = session.get(schema_key.clone()).wait().map_err(zerr)?;
            while let Ok(Some(r)) = replies.recv_timeout(Duration::from_millis(50)) {
                if let Ok(s) = r.result() {
                    have_schema |= take_schema(&mut rec, s);
                }
            }
        }
        while let Ok(Some(s)) = schemas.try_recv() {
            have_schema |= take_schema(&mut rec, &s);
        }
        while let Ok(Some(z)) = samples.try_recv() {
            match (node_of(&z), from_bytes::<Sample>(&z.payload().to_bytes())) {
                (Some(node), Some(s)) => {
                    let arrived = start.elapsed().as_nanos() as i64;
                    delays.push(arrived - s.t_ns as i64);
                    rec.sample(node, &s, Instant::now());
                    let state = LoopState::from_code(s.state);
                    if matches!(state, Some(LoopState::Safe | LoopState::Fault)) {
                        ended_at = Some(Instant::now());
                    }
                }
                _ => stats.undecodable += 1,
            }
        }
        while let Ok(Some(z)) = events.try_recv() {
            match (node_of(&z), from_bytes::<Event>(&z.payload().to_bytes())) {
                (Some(node), Some(e)) => rec.event(node, &e),
                _ => stats.undecodable += 1,
            }
        }
        rec.settle(now, !have_schema);
        rec.tick(now);
        if rec.failed() {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    stats.delay_above_min_us = above_min(&mut delays);
    Ok((rec.finish(), stats))
}
