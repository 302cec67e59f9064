//! The files of one daemon run: its CSV and its events beside it, under names that never
//! replace an existing file.
//!
//! `-o run.csv` gives the first run `run.csv` and `run.events.jsonl`; when either exists (an
//! earlier logger, an earlier daemon run) the next free pair of `run.1.csv` +
//! `run.1.events.jsonl`, `run.2.csv` … is taken. Both are created with `O_EXCL`, so not even
//! a race with another logger overwrites a file.

use super::linefile::{FlushPolicy, LineFile};
use crate::telemetry::sample::{Event, EventKind, LoopState, Sample};
use ctl::run::{RunSchema, RunWriter};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How many numbered names are tried before giving up.
pub const MAX_INDEX: u32 = 100_000;

/// The CSV and events names of run `k` of `base` (`k = 0`: `base` itself).
pub fn names(base: &Path, k: u32) -> (PathBuf, PathBuf) {
    let stem = base
        .file_stem()
        .map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned());
    let stem = if k == 0 { stem } else { format!("{stem}.{k}") };
    let csv = match base.extension() {
        Some(ext) => format!("{stem}.{}", ext.to_string_lossy()),
        None => stem.clone(),
    };
    (
        base.with_file_name(csv),
        base.with_file_name(format!("{stem}.events.jsonl")),
    )
}

/// What one run file got, in the summary.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RunFileSummary {
    pub csv: PathBuf,
    pub events_file: PathBuf,
    /// The iceoryx2 node of the daemon run (hex), if a sample or event named one.
    pub daemon_node: Option<String>,
    pub first_seq: Option<u64>,
    pub last_seq: Option<u64>,
    /// Samples lost: the sum of the sequence gaps within this run.
    pub lost: u64,
    /// Rows on the file.
    pub rows: u64,
    /// Rows given to the file that are not on it (a write failed).
    pub rows_unwritten: u64,
    /// Samples whose shape does not match this file's header.
    pub malformed: u64,
    pub events: u64,
    pub events_unwritten: u64,
    pub named_columns: bool,
}

/// One run's open files.
pub struct RunLog {
    pub node: Option<u128>,
    csv: RunWriter<LineFile>,
    events: LineFile,
    pub summary: RunFileSummary,
}

/// Whether an I/O error is a lost name race (try the next index) rather than a failure.
fn taken(e: &io::Error) -> bool {
    e.kind() == io::ErrorKind::AlreadyExists
}

impl RunLog {
    /// Creates the first free pair of names from index `*next` on (and advances it), and
    /// writes the CSV header.
    pub fn create(
        base: &Path,
        next: &mut u32,
        schema: RunSchema,
        named: bool,
        node: Option<u128>,
        policy: FlushPolicy,
    ) -> Result<RunLog, (PathBuf, io::Error)> {
        while *next < MAX_INDEX {
            let (csv_path, events_path) = names(base, *next);
            *next += 1;
            let csv = match LineFile::create_new(&csv_path, policy) {
                Ok(f) => f,
                Err(e) if taken(&e) => continue,
                Err(e) => return Err((csv_path, e)),
            };
            let events = match LineFile::create_new(&events_path, policy) {
                Ok(f) => f,
                Err(e) => {
                    // Ours and empty: give the name back.
                    drop(csv);
                    let _ = std::fs::remove_file(&csv_path);
                    if taken(&e) {
                        continue;
                    }
                    return Err((events_path, e));
                }
            };
            let csv = RunWriter::new(csv, schema).map_err(|e| (csv_path.clone(), run_io(e)))?;
            return Ok(RunLog {
                node,
                csv,
                events,
                summary: RunFileSummary {
                    csv: csv_path,
                    events_file: events_path,
                    daemon_node: node.map(|n| format!("{n:x}")),
                    named_columns: named,
                    ..Default::default()
                },
            });
        }
        let (csv, _) = names(base, MAX_INDEX);
        Err((
            csv,
            io::Error::other(format!("{MAX_INDEX} numbered run files exist; clean up")),
        ))
    }

    /// The last seq written here, if any.
    pub fn last_seq(&self) -> Option<u64> {
        self.summary.last_seq
    }

    /// Writes `s` as a row, or counts it malformed when its shape is not the header's.
    pub fn record(&mut self, s: &Sample) -> Result<(), (PathBuf, io::Error)> {
        let sum = &mut self.summary;
        match sum.last_seq {
            None => sum.first_seq = Some(s.seq),
            Some(last) => sum.lost += s.seq.saturating_sub(last + 1),
        }
        sum.last_seq = Some(s.seq);
        if super::counts_of(s) != Some(self.csv.schema().counts()) {
            self.summary.malformed += 1;
            return Ok(());
        }
        let r = self.csv.write_row(&s.row());
        self.update_counts();
        r.map_err(|e| (self.summary.csv.clone(), run_io(e)))
    }

    /// Bytes of the two files' buffers.
    pub fn buffer_capacity(&self) -> usize {
        self.csv.get_ref().buffer_capacity() + self.events.buffer_capacity()
    }

    pub fn write_event(&mut self, e: &Event) -> Result<(), (PathBuf, io::Error)> {
        let mut line = event_json(e);
        line.push('\n');
        let r = self.events.write_all(line.as_bytes());
        self.update_counts();
        r.map_err(|err| (self.summary.events_file.clone(), err))
    }

    fn update_counts(&mut self) {
        let csv = self.csv.get_ref();
        // The header is the file's first line.
        self.summary.rows = csv.lines_on_file().saturating_sub(1);
        self.summary.rows_unwritten =
            csv.lost_lines() - u64::from(csv.lines_on_file() == 0 && csv.lost_lines() > 0);
        self.summary.events = self.events.lines_on_file();
        self.summary.events_unwritten = self.events.lost_lines();
    }

    /// Writes out what is older than the flush policy allows.
    pub fn tick(&mut self, now: Instant) -> Result<(), (PathBuf, io::Error)> {
        let r = self
            .csv
            .get_mut()
            .tick(now)
            .map_err(|e| (self.summary.csv.clone(), e))
            .and_then(|()| {
                self.events
                    .tick(now)
                    .map_err(|e| (self.summary.events_file.clone(), e))
            });
        self.update_counts();
        r
    }

    /// Writes out and fsyncs both files (they close when dropped); the summary of the run,
    /// with the first error (an earlier failed write, or the fsync's).
    pub fn close(mut self) -> (RunFileSummary, Option<(PathBuf, io::Error)>) {
        let csv = self.csv.get_mut().finish();
        let events = self.events.finish();
        self.update_counts();
        let err = match (csv, events) {
            (Err(e), _) => Some((self.summary.csv.clone(), e)),
            (Ok(()), Err(e)) => Some((self.summary.events_file.clone(), e)),
            (Ok(()), Ok(())) => None,
        };
        (self.summary, err)
    }
}

fn run_io(e: ctl::run::RunError) -> io::Error {
    match e {
        ctl::run::RunError::Io { source, .. } => source,
        other => io::Error::other(other.to_string()),
    }
}

/// One line of the events file: JSON with the event's fields, kinds and states by name.
pub fn event_json(e: &Event) -> String {
    let kind = EventKind::name_of(e.kind);
    let state = LoopState::name_of(e.state);
    serde_json::json!({
        "seq": e.seq,
        "kind": kind,
        "kind_code": e.kind,
        "state": state,
        "fault": e.fault,
        "command_id": e.command_id,
        "reason": e.reason_str(),
    })
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_number_the_stem_and_keep_the_extension() {
        let n = |p: &str, k| {
            let (c, e) = names(Path::new(p), k);
            (c.display().to_string(), e.display().to_string())
        };
        assert_eq!(
            n("/d/run.csv", 0),
            ("/d/run.csv".into(), "/d/run.events.jsonl".into())
        );
        assert_eq!(
            n("/d/run.csv", 2),
            ("/d/run.2.csv".into(), "/d/run.2.events.jsonl".into())
        );
        assert_eq!(n("log", 1), ("log.1".into(), "log.1.events.jsonl".into()));
        assert_eq!(
            n("a.b.csv", 1),
            ("a.b.1.csv".into(), "a.b.1.events.jsonl".into())
        );
    }

    #[test]
    fn an_event_line_names_its_kind_and_state() {
        let mut e = Event::new(
            EventKind::Fault,
            LoopState::Fault,
            4,
            17,
            "JOINT_OUT_OF_RANGE",
        );
        e.command_id = 3;
        let v: serde_json::Value = serde_json::from_str(&event_json(&e)).unwrap();
        assert_eq!(
            v,
            serde_json::json!({"seq": 17, "kind": "fault", "kind_code": 2, "state": "fault",
                "fault": 4, "command_id": 3, "reason": "JOINT_OUT_OF_RANGE"})
        );
    }
}
