//! A fault latches: after a fault, a stall or a crash the rig stays held
//! (safe output, no loop) until an operator clears the latch; the reason is kept in a state
//! directory and shown at every start until then.
//!
//! Per rig, in the state directory:
//! - `<rig>.running`: written (and synced) before the backend is opened, removed only when the
//!   run ends in a known way. Found at a start, it means the previous run did not end cleanly
//!   (SIGKILL, the watchdog's abort, a panic, power lost) and becomes a `crash` latch.
//! - `<rig>.latch`: the kept reason ([`Record`], JSON). While it exists, `rtd` refuses to run.
//! - `<rig>.cleared`: the last latch an operator cleared, kept for the record.
//!
//! Every function here expects the caller to hold the rig's lock ([`super::owner`]), so that
//! two processes never race on these files; [`reset`] takes it itself. A caller that holds
//! the lock already calls [`Latch::clear`].

use super::owner;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Where the unit keeps state (`StateDirectory=flexarm`).
pub const SERVICE_STATE_DIR: &str = "/var/lib/flexarm";

/// The state directory when `--state-dir` is not given: the service's when it exists (on the
/// lab PC every `rtd` then shares the service's latch), else `$XDG_STATE_HOME/flexarm`, else
/// `~/.local/state/flexarm`.
pub fn default_state_dir() -> PathBuf {
    let service = Path::new(SERVICE_STATE_DIR);
    if service.is_dir() {
        return service.to_path_buf();
    }
    match std::env::var_os("XDG_STATE_HOME").filter(|v| !v.is_empty()) {
        Some(x) => PathBuf::from(x).join("flexarm"),
        None => std::env::var_os("HOME")
            .map_or_else(|| PathBuf::from("."), PathBuf::from)
            .join(".local/state/flexarm"),
    }
}

/// What latched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// The loop ended in a fault (the fault word says which).
    Fault,
    /// The loop stalled or its thread died; the supervisor forced the safe output.
    Stall,
    /// The previous run did not end cleanly (found at the next start).
    Crash,
}

/// The kept reason of a latch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    pub rig: String,
    pub kind: Kind,
    pub reason: String,
    /// The fault word (`rtd::state::fault`), 0 for a stall or a crash.
    pub fault_word: u32,
    /// Cycles run before it latched (0 if unknown).
    pub cycles: u64,
    /// The process that latched (for a crash: the one that did not end cleanly).
    pub pid: u32,
    /// When, seconds since 1970 (UTC).
    pub unix_time: u64,
}

impl Record {
    /// A record of now, by this process.
    pub fn now(
        rig: &str,
        kind: Kind,
        reason: impl Into<String>,
        fault_word: u32,
        cycles: u64,
    ) -> Self {
        Record {
            rig: rig.to_string(),
            kind,
            reason: reason.into(),
            fault_word,
            cycles,
            pid: std::process::id(),
            unix_time: unix_now(),
        }
    }
}

impl std::fmt::Display for Record {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = match self.kind {
            Kind::Fault => "fault",
            Kind::Stall => "stall",
            Kind::Crash => "unclean end",
        };
        write!(f, "{kind} at {} (pid {}", utc(self.unix_time), self.pid)?;
        if self.cycles > 0 {
            write!(f, ", after {} cycles", self.cycles)?;
        }
        write!(f, "): {}", self.reason)
    }
}

/// The marker of a run in progress.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Marker {
    pid: u32,
    unix_time: u64,
}

/// Why the state directory could not be used.
#[derive(Debug, thiserror::Error)]
#[error(
    "state dir: cannot {op} {}: {source} (the latch needs a writable --state-dir DIR)",
    path.display()
)]
pub struct LatchError {
    pub op: &'static str,
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

/// A rig's latch in a state directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Latch {
    dir: PathBuf,
    rig: String,
}

/// A run in progress: its marker is on disk until [`Running::clean`] or [`Running::latch`].
/// Dropped without either (an unwinding panic), the marker stays: the next start is held.
#[derive(Debug)]
#[must_use = "end a run with clean() or latch(): a marker left behind holds the next start"]
pub struct Running {
    latch: Latch,
}

impl Latch {
    pub fn new(dir: &Path, rig: &str) -> Self {
        Latch {
            dir: dir.to_path_buf(),
            rig: rig.to_string(),
        }
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn file(&self, ext: &str) -> PathBuf {
        self.dir
            .join(format!("{}.{ext}", owner::escape(self.rig.as_bytes())))
    }

    /// The latch file (exists while held).
    pub fn latch_path(&self) -> PathBuf {
        self.file("latch")
    }

    /// The latch file's record, read only (a client's status): unlike [`Latch::held`] it
    /// never turns a run's marker into a crash latch, since the run may be alive.
    pub fn peek(&self) -> Result<Option<Record>, LatchError> {
        Ok(read_small(&self.latch_path())?.map(|text| {
            // Unreadable is still held: fail closed, and say so.
            serde_json::from_str(&text).unwrap_or_else(|e| Record {
                reason: format!(
                    "the latch file {} is unreadable ({e}); it is kept as a latch",
                    self.latch_path().display()
                ),
                ..Record::now(&self.rig, Kind::Fault, "", 0, 0)
            })
        }))
    }

    /// Whether the rig is held, and why. A marker left by a run that did not end cleanly is
    /// turned into a `crash` latch here (written before the marker is removed).
    pub fn held(&self) -> Result<Option<Record>, LatchError> {
        if let Some(rec) = self.peek()? {
            return Ok(Some(rec));
        }
        let marker_path = self.file("running");
        let Some(text) = read_small(&marker_path)? else {
            return Ok(None);
        };
        let m: Option<Marker> = serde_json::from_str(&text).ok();
        let (pid, started) = m.map_or((0, 0), |m| (m.pid, m.unix_time));
        let rec = Record {
            rig: self.rig.clone(),
            kind: Kind::Crash,
            reason: format!(
                "the previous run (pid {pid}, started {}) did not end cleanly: killed (SIGKILL, \
                 the watchdog), crashed (panic, abort) or the power went, so its last output may \
                 have stayed on the actuators",
                utc(started)
            ),
            fault_word: 0,
            cycles: 0,
            pid,
            unix_time: unix_now(),
        };
        self.write_record(&rec)?;
        remove(&marker_path)?;
        Ok(Some(rec))
    }

    /// Marks a run as started (synced, so a power cut mid-run is seen at the next boot).
    pub fn begin(&self) -> Result<Running, LatchError> {
        let m = Marker {
            pid: std::process::id(),
            unix_time: unix_now(),
        };
        write_atomic(&self.file("running"), &to_json(&m))?;
        Ok(Running {
            latch: self.clone(),
        })
    }

    /// Clears the latch (the operator's reset); returns what was cleared (None: not held).
    /// Keeps it as `<rig>.cleared`. The caller holds the rig's lock, so a marker found here is
    /// stale (a crash between writing a latch and removing the marker) and goes too.
    pub fn clear(&self) -> Result<Option<Record>, LatchError> {
        let held = self.held()?;
        remove(&self.file("running"))?;
        if held.is_some() {
            let (from, to) = (self.latch_path(), self.file("cleared"));
            std::fs::rename(&from, &to).map_err(|source| LatchError {
                op: "rename",
                path: from,
                source,
            })?;
            sync_dir(&self.dir)?;
        }
        Ok(held)
    }

    fn write_record(&self, rec: &Record) -> Result<(), LatchError> {
        write_atomic(&self.latch_path(), &to_json(rec))
    }
}

impl Running {
    /// The run ended in a known, safe way (or was refused before the loop ran).
    pub fn clean(self) -> Result<(), LatchError> {
        remove(&self.latch.file("running"))
    }

    /// The run ended in a fault: keep the reason, then remove the marker.
    pub fn latch(self, rec: &Record) -> Result<PathBuf, LatchError> {
        self.latch.write_record(rec)?;
        remove(&self.latch.file("running"))?;
        Ok(self.latch.latch_path())
    }
}

/// Why `rtd reset` did not reset.
#[derive(Debug, thiserror::Error)]
pub enum ResetError {
    #[error(transparent)]
    Owner(#[from] owner::OwnerError),
    #[error(transparent)]
    State(#[from] LatchError),
}

/// `rtd reset`: takes the rig's lock (refused while a daemon owns the rig) and clears its latch.
pub fn reset(state_dir: &Path, lock_dir: &Path, rig: &str) -> Result<Option<Record>, ResetError> {
    let _claim = owner::claim(lock_dir, rig, None)?;
    Ok(Latch::new(state_dir, rig).clear()?)
}

/// The command that clears `rig`'s latch, as the operator would type it.
pub fn reset_command(state_dir: &Path, lock_dir: &Path, rig: &str) -> String {
    let mut c = format!(
        "rtd reset --rig {} --state-dir {}",
        quote(rig),
        quote(&state_dir.display().to_string())
    );
    if lock_dir != Path::new(owner::DEFAULT_LOCK_DIR) {
        c.push_str(&format!(
            " --lock-dir {}",
            quote(&lock_dir.display().to_string())
        ));
    }
    c
}

fn quote(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,".contains(&b))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

fn to_json<T: Serialize>(v: &T) -> String {
    // Plain structs of numbers and strings: serialising cannot fail.
    serde_json::to_string_pretty(v).unwrap_or_default() + "\n"
}

/// The most a state file may hold: it is ours and small; anything bigger is not ours.
const MAX_STATE_FILE: u64 = 64 << 10;

/// A state file's text (None: absent). A non-regular or oversized file is an error, never
/// read whole.
fn read_small(path: &Path) -> Result<Option<String>, LatchError> {
    let err = |op, source| LatchError {
        op,
        path: path.to_path_buf(),
        source,
    };
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(err("read", e)),
    };
    if !meta.is_file() || meta.len() > MAX_STATE_FILE {
        return Err(err(
            "use",
            std::io::Error::other(format!(
                "not a regular file of at most {MAX_STATE_FILE} bytes"
            )),
        ));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_STATE_FILE).read_to_string(&mut text))
        .map_err(|e| err("read", e))?;
    Ok(Some(text))
}

/// Writes `path` so that it is either the old or the new content, on disk, after a crash.
fn write_atomic(path: &Path, text: &str) -> Result<(), LatchError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|source| LatchError {
        op: "create",
        path: dir.to_path_buf(),
        source,
    })?;
    let tmp = path.with_extension("tmp");
    let w = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    w().map_err(|source| LatchError {
        op: "write",
        path: path.to_path_buf(),
        source,
    })?;
    sync_dir(dir)
}

fn remove(path: &Path) -> Result<(), LatchError> {
    match std::fs::remove_file(path) {
        Ok(()) => sync_dir(path.parent().unwrap_or(Path::new("."))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(LatchError {
            op: "remove",
            path: path.to_path_buf(),
            source,
        }),
    }
}

fn sync_dir(dir: &Path) -> Result<(), LatchError> {
    std::fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|source| LatchError {
            op: "sync",
            path: dir.to_path_buf(),
            source,
        })
}

fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// `YYYY-MM-DD hh:mm:ss UTC` (civil from days, H. Hinnant's algorithm).
pub fn utc(unix: u64) -> String {
    let (days, secs) = ((unix / 86_400) as i64, unix % 86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rtd-latch-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_fault_latches_until_cleared_and_the_reason_is_kept() {
        let dir = tmp("fault");
        let l = Latch::new(&dir, "rig1");
        assert_eq!(l.held().unwrap(), None);
        let run = l.begin().unwrap();
        let rec = Record::now("rig1", Kind::Fault, "joint limit", 4, 523);
        assert_eq!(run.latch(&rec).unwrap(), dir.join("rig1.latch"));
        assert_eq!(l.held().unwrap(), Some(rec.clone()));
        assert_eq!(l.peek().unwrap(), Some(rec.clone()));
        // Still held at the next look: it is kept, not consumed.
        assert_eq!(l.held().unwrap(), Some(rec.clone()));
        assert_eq!(l.clear().unwrap(), Some(rec.clone()));
        assert_eq!(l.held().unwrap(), None);
        assert!(dir.join("rig1.cleared").is_file());
        assert_eq!(l.clear().unwrap(), None);
        // Another rig in the same directory is not affected by this one's latch.
        let other = Latch::new(&dir, "rig2");
        let r = l.begin().unwrap();
        r.latch(&rec).unwrap();
        assert_eq!(other.held().unwrap(), None);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_run_that_did_not_end_cleanly_holds_the_next_start() {
        let dir = tmp("crash");
        let l = Latch::new(&dir, "rig1");
        let run = l.begin().unwrap();
        std::mem::forget(run); // as SIGKILL would
        // A look by a client leaves the marker of what may be a live run alone.
        assert_eq!(l.peek().unwrap(), None);
        assert!(dir.join("rig1.running").is_file());
        let held = l.held().unwrap().expect("held");
        assert_eq!(held.kind, Kind::Crash);
        assert!(held.reason.contains(&format!("pid {}", std::process::id())));
        assert!(
            held.reason.contains("did not end cleanly"),
            "{}",
            held.reason
        );
        // The crash is now a latch of its own: held until cleared.
        assert_eq!(l.held().unwrap().map(|r| r.kind), Some(Kind::Crash));
        l.clear().unwrap();
        assert_eq!(l.held().unwrap(), None);
        // A clean end leaves nothing.
        l.begin().unwrap().clean().unwrap();
        assert_eq!(l.held().unwrap(), None);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_damaged_latch_file_is_still_a_latch() {
        let dir = tmp("damaged");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("r.latch"), "{not json").unwrap();
        let held = Latch::new(&dir, "r").held().unwrap().expect("held");
        assert!(held.reason.contains("unreadable"), "{}", held.reason);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn reset_is_refused_while_a_daemon_owns_the_rig() {
        let dir = tmp("reset");
        let locks = dir.join("lock");
        let l = Latch::new(&dir, "r");
        l.begin()
            .unwrap()
            .latch(&Record::now("r", Kind::Stall, "loop stalled", 0, 9))
            .unwrap();
        let claim = owner::claim(&locks, "r", None).unwrap();
        assert!(matches!(
            reset(&dir, &locks, "r"),
            Err(ResetError::Owner(owner::OwnerError::Busy { .. }))
        ));
        assert!(l.held().unwrap().is_some());
        drop(claim);
        let cleared = reset(&dir, &locks, "r").unwrap().expect("was held");
        assert_eq!(cleared.reason, "loop stalled");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn times_and_commands_read_as_an_operator_types_them() {
        assert_eq!(utc(0), "1970-01-01 00:00:00 UTC");
        assert_eq!(utc(1_798_000_000), "2026-12-23 04:26:40 UTC");
        assert_eq!(utc(951_782_400), "2000-02-29 00:00:00 UTC");
        assert_eq!(
            reset_command(
                Path::new("/var/lib/flexarm"),
                Path::new(owner::DEFAULT_LOCK_DIR),
                "rig1dof-horizontal"
            ),
            "rtd reset --rig rig1dof-horizontal --state-dir /var/lib/flexarm"
        );
        assert_eq!(
            reset_command(Path::new("/tmp/a b"), Path::new("/tmp/l"), "r"),
            "rtd reset --rig r --state-dir '/tmp/a b' --lock-dir /tmp/l"
        );
    }
}
