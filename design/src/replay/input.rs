//! What replay reads: the run file with its `#` notes (`ctl::run::notes`) and the commands the
//! loop applied, from the events file beside it.

use ctl::run::{Notes, ReplaySetup, Run};
use std::path::{Path, PathBuf};

/// Why a run cannot be replayed (exit 2): the message names the file and what it lacks.
#[derive(Debug, thiserror::Error)]
pub enum ReplayInputError {
    #[error(transparent)]
    Run(#[from] ctl::run::RunError),
    #[error("{path}: {what}")]
    File { path: String, what: String },
    #[error(
        "{path} lacks `{missing}`: it does not say how its controller was set up (reference, \
         feedforward, guards, artifact digest). Run files of rtd-log carry these `#replay.` lines \
         when the daemon that published the run is as new as this replay; an older file cannot \
         be replayed"
    )]
    NoSetup { path: String, missing: String },
}

/// A command the loop applied before the step of sample `seq`.
#[derive(Debug, Clone, PartialEq)]
pub enum Applied {
    Reference([f64; 2]),
    PayloadOverride(f64),
    PayloadRelease,
}

/// A logged run, ready to replay.
#[derive(Debug, Clone)]
pub struct ReplayInput {
    pub run: Run,
    pub notes: Notes,
    pub setup: ReplaySetup,
    /// (sample, command), in the order the loop applied them.
    pub commands: Vec<(u64, Applied)>,
    /// The events file read, or `None` when there is none (no commands are then known).
    pub events: Option<PathBuf>,
}

/// `<stem>.events.jsonl` beside `csv`, the name `rtd-log` gives it.
pub fn events_path(csv: &Path) -> PathBuf {
    let stem = csv
        .file_stem()
        .map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned());
    csv.with_file_name(format!("{stem}.events.jsonl"))
}

impl ReplayInput {
    /// Reads `csv` and its events (`events`, or the file beside it when it exists).
    pub fn read(csv: &Path, events: Option<&Path>) -> Result<ReplayInput, ReplayInputError> {
        let p = csv.display().to_string();
        let text = model::files::read_bounded_string(csv, model::files::MAX_RUN_BYTES, "run file")
            .map_err(|e| ReplayInputError::File {
                path: p.clone(),
                what: e.detail(),
            })?;
        let run = Run::parse_whole_rows(&text, &p)?;
        let notes = ctl::run::notes::scan(&text).map_err(|what| ReplayInputError::File {
            path: p.clone(),
            what,
        })?;
        let setup =
            ReplaySetup::parse(&notes.replay).map_err(|missing| ReplayInputError::NoSetup {
                path: p.clone(),
                missing,
            })?;
        let beside = events_path(csv);
        let events = match events {
            Some(e) => Some(e.to_path_buf()),
            None => beside.exists().then_some(beside),
        };
        let commands = match &events {
            Some(e) => read_commands(e)?,
            None => Vec::new(),
        };
        Ok(ReplayInput {
            run,
            notes,
            setup,
            commands,
            events,
        })
    }
}

/// The `command_applied` lines of an events file.
fn read_commands(path: &Path) -> Result<Vec<(u64, Applied)>, ReplayInputError> {
    let p = path.display().to_string();
    let err = |line: usize, what: String| ReplayInputError::File {
        path: p.clone(),
        what: format!("line {line}: {what}"),
    };
    let text = model::files::read_bounded_string(path, model::files::MAX_RUN_BYTES, "events")
        .map_err(|e| ReplayInputError::File {
            path: p.clone(),
            what: e.detail(),
        })?;
    let mut out = Vec::new();
    for (i, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let v: serde_json::Value =
            serde_json::from_str(line).map_err(|e| err(i + 1, format!("not JSON: {e}")))?;
        if v["kind"] != "command_applied" {
            continue;
        }
        let seq = v["seq"]
            .as_u64()
            .ok_or_else(|| err(i + 1, "no seq".into()))?;
        let reason = v["reason"].as_str().unwrap_or("");
        let cmd = parse_applied(reason).ok_or_else(|| {
            err(
                i + 1,
                format!("command_applied reason {reason:?} is not `<kind> <args>;`"),
            )
        })?;
        out.push((seq, cmd));
    }
    Ok(out)
}

/// `reference 0.5 -0.25;`, `payload_override 0.3;`, `payload_release;` (the `;` tells a whole
/// reason from one cut at the event's length).
pub fn parse_applied(reason: &str) -> Option<Applied> {
    let body = reason.strip_suffix(';')?;
    let mut words = body.split(' ');
    let kind = words.next()?;
    let args: Vec<f64> = words.map(str::parse).collect::<Result<_, _>>().ok()?;
    match (kind, args.as_slice()) {
        ("reference", &[a, b]) => Some(Applied::Reference([a, b])),
        ("payload_override", &[kg]) => Some(Applied::PayloadOverride(kg)),
        ("payload_release", &[]) => Some(Applied::PayloadRelease),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn applied_commands_read_back_and_cut_ones_are_refused() {
        assert_eq!(
            parse_applied("reference 0.30000000000000004 -0.5;"),
            Some(Applied::Reference([0.1 + 0.2, -0.5]))
        );
        assert_eq!(
            parse_applied("payload_override 1e-7;"),
            Some(Applied::PayloadOverride(1e-7))
        );
        assert_eq!(
            parse_applied("payload_release;"),
            Some(Applied::PayloadRelease)
        );
        assert_eq!(parse_applied("reference 0.30000000000000004 -0."), None);
        assert_eq!(parse_applied("start;"), None);
    }

    #[test]
    fn the_events_file_is_the_loggers_name_for_it() {
        assert_eq!(
            events_path(Path::new("/d/run.2.csv")),
            Path::new("/d/run.2.events.jsonl")
        );
    }
}
