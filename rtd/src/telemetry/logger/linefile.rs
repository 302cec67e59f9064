//! An append-only file of whole lines: what `rtd-log` writes its CSV and its events through.
//!
//! Three promises, each a fault of the old `BufWriter`:
//! - it is created, never opened over an existing file ([`LineFile::create_new`]);
//! - what is not yet on the file is bounded: at most [`FlushPolicy::max_lines`] lines, and
//!   none older than [`FlushPolicy::max_age`] once [`LineFile::tick`] is called (the logger
//!   calls it every poll); [`LineFile::finish`] fsyncs;
//! - a failed write (ENOSPC, EIO) never leaves a partial line: the file is truncated back to
//!   its last whole line, the lines that did not make it are counted, and every later write
//!   fails at once with the same error (the logger then ends and reports).

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// When buffered lines are written to the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FlushPolicy {
    /// Write once this many lines are buffered.
    pub max_lines: u64,
    /// Write once the oldest buffered line is this old (checked by [`LineFile::tick`]).
    pub max_age: Duration,
}

impl Default for FlushPolicy {
    /// 64 lines or 50 ms: with the logger's 1 ms poll, under 100 ms of samples at any rate.
    fn default() -> Self {
        FlushPolicy {
            max_lines: 64,
            max_age: Duration::from_millis(50),
        }
    }
}

/// Why a [`LineFile`] stopped writing.
#[derive(Debug, Clone)]
pub struct WriteFailure {
    pub kind: io::ErrorKind,
    /// The OS error text (`No space left on device (os error 28)`).
    pub what: String,
    /// Whether the file was cut back to its last whole line (false: the truncation failed
    /// too, and the file may end mid-line).
    pub truncated: bool,
}

impl std::fmt::Display for WriteFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.what)
    }
}

pub struct LineFile {
    path: PathBuf,
    file: File,
    policy: FlushPolicy,
    /// Bytes not yet on the file; may end with a line still being written.
    buf: Vec<u8>,
    /// Complete lines in `buf`.
    buf_lines: u64,
    /// When the first byte now in `buf` was added.
    oldest: Option<Instant>,
    /// Bytes and lines on the file (always whole lines).
    on_file_bytes: u64,
    on_file_lines: u64,
    /// Lines given to the file that are not on it (after a failure).
    lost_lines: u64,
    failure: Option<WriteFailure>,
}

impl LineFile {
    /// Creates `path`, failing if it exists (`AlreadyExists`).
    pub fn create_new(path: &Path, policy: FlushPolicy) -> io::Result<LineFile> {
        let file = File::options().write(true).create_new(true).open(path)?;
        Ok(LineFile::over(path, file, policy, 0))
    }

    /// Opens an existing file to add lines at its end (events of a run that is no longer the
    /// newest). Its current length is taken as whole lines.
    pub fn append(path: &Path, policy: FlushPolicy) -> io::Result<LineFile> {
        let file = File::options().append(true).open(path)?;
        let len = file.metadata()?.len();
        Ok(LineFile::over(path, file, policy, len))
    }

    fn over(path: &Path, file: File, policy: FlushPolicy, len: u64) -> LineFile {
        LineFile {
            path: path.to_path_buf(),
            file,
            policy,
            buf: Vec::with_capacity(1 << 12),
            buf_lines: 0,
            oldest: None,
            on_file_bytes: len,
            on_file_lines: 0,
            lost_lines: 0,
            failure: None,
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Lines written by this handle that are on the file.
    pub fn lines_on_file(&self) -> u64 {
        self.on_file_lines
    }

    /// Lines given to this handle that are not on the file and never will be.
    pub fn lost_lines(&self) -> u64 {
        self.lost_lines
    }

    pub fn failure(&self) -> Option<&WriteFailure> {
        self.failure.as_ref()
    }

    /// Bytes held in memory (bounded by the flush policy).
    pub fn buffered_bytes(&self) -> usize {
        self.buf.len()
    }

    /// Capacity of the buffer, bytes (what a memory bound is checked against).
    pub fn buffer_capacity(&self) -> usize {
        self.buf.capacity()
    }

    /// Writes the buffered lines if the oldest is older than the policy allows.
    pub fn tick(&mut self, now: Instant) -> io::Result<()> {
        match self.oldest {
            Some(t) if now.saturating_duration_since(t) >= self.policy.max_age => self.write_out(),
            _ => Ok(()),
        }
    }

    /// Writes every buffered whole line to the file. A line still being written (no newline
    /// yet) stays buffered.
    pub fn write_out(&mut self) -> io::Result<()> {
        if let Some(f) = &self.failure {
            return Err(io::Error::new(f.kind, f.what.clone()));
        }
        let whole = match self.buf.iter().rposition(|&b| b == b'\n') {
            Some(i) => i + 1,
            None => return Ok(()),
        };
        let mut off = 0;
        while off < whole {
            match self.file.write(&self.buf[off..whole]) {
                Ok(0) => return Err(self.fail(off, io::ErrorKind::WriteZero.into())),
                Ok(n) => off += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(self.fail(off, e)),
            }
        }
        self.on_file_bytes += whole as u64;
        self.on_file_lines += self.buf_lines;
        self.buf.drain(..whole);
        self.buf_lines = 0;
        self.oldest = (!self.buf.is_empty()).then(Instant::now);
        Ok(())
    }

    /// After a failed write of `buf[..]` of which `off` bytes reached the file: cut the file
    /// back to its last whole line, count what is lost, refuse every later write.
    fn fail(&mut self, off: usize, e: io::Error) -> io::Error {
        let kept = self.buf[..off]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        let kept_lines = self.buf[..kept].iter().filter(|&&b| b == b'\n').count() as u64;
        let cut = if kept == off {
            Ok(())
        } else {
            self.file.set_len(self.on_file_bytes + kept as u64)
        };
        let truncated = cut.is_ok();
        let e = match cut {
            Ok(()) => e,
            Err(te) => io::Error::new(
                e.kind(),
                format!(
                    "{e}; cutting the file back to its last whole line failed too ({te}): it may end mid-row"
                ),
            ),
        };
        self.on_file_bytes += kept as u64;
        self.on_file_lines += kept_lines;
        self.lost_lines += self.buf_lines - kept_lines;
        self.buf = Vec::new();
        self.buf_lines = 0;
        self.oldest = None;
        self.failure = Some(WriteFailure {
            kind: e.kind(),
            what: e.to_string(),
            truncated,
        });
        e
    }

    /// Writes what is buffered and fsyncs. A line left without its newline is dropped (and
    /// counted lost): the file ends at a line boundary. After a failure it fsyncs what is on
    /// the file and returns that failure.
    pub fn finish(&mut self) -> io::Result<()> {
        let out = self.write_out();
        if !self.buf.is_empty() {
            self.lost_lines += 1;
            self.buf.clear();
            self.oldest = None;
        }
        let sync = self.file.sync_all();
        out.and(sync)
    }
}

impl Write for LineFile {
    /// Buffers `data`; writes the buffer out once it holds `max_lines` whole lines. After a
    /// failure, counts the lines of `data` as lost and fails.
    fn write(&mut self, data: &[u8]) -> io::Result<usize> {
        let lines = data.iter().filter(|&&b| b == b'\n').count() as u64;
        if let Some(f) = &self.failure {
            self.lost_lines += lines;
            return Err(io::Error::new(f.kind, f.what.clone()));
        }
        if self.buf.is_empty() {
            self.oldest = Some(Instant::now());
        }
        self.buf.extend_from_slice(data);
        self.buf_lines += lines;
        if self.buf_lines >= self.policy.max_lines {
            self.write_out()?;
        }
        Ok(data.len())
    }

    /// Writes out every whole line (not an fsync: that is [`LineFile::finish`]).
    fn flush(&mut self) -> io::Result<()> {
        self.write_out()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let p = std::env::temp_dir().join(format!("linefile-{}-{name}", std::process::id()));
        let _ = std::fs::remove_file(&p);
        p
    }

    #[test]
    fn refuses_an_existing_file_and_leaves_it_alone() {
        let p = scratch("exists");
        std::fs::write(&p, "old\n").unwrap();
        let e = LineFile::create_new(&p, FlushPolicy::default())
            .err()
            .unwrap();
        assert_eq!(e.kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old\n");
        std::fs::remove_file(&p).unwrap();
    }

    #[test]
    fn writes_by_count_and_by_age_and_holds_a_partial_line() {
        let p = scratch("policy");
        let policy = FlushPolicy {
            max_lines: 3,
            max_age: Duration::from_millis(50),
        };
        let mut f = LineFile::create_new(&p, policy).unwrap();
        f.write_all(b"a\nb\n").unwrap();
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "",
            "2 < 3 lines: held"
        );
        f.write_all(b"c\nd").unwrap();
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "a\nb\nc\n",
            "3 lines: written, the partial `d` held"
        );
        assert_eq!(f.lines_on_file(), 3);
        f.write_all(b"\n").unwrap();
        f.tick(Instant::now()).unwrap();
        assert_eq!(f.lines_on_file(), 3, "younger than max_age: held");
        f.tick(Instant::now() + Duration::from_secs(1)).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "a\nb\nc\nd\n");
        f.write_all(b"e\nhalf").unwrap();
        f.finish().unwrap();
        assert_eq!(f.lost_lines(), 1, "the unfinished line");
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "a\nb\nc\nd\ne\n",
            "finish ends at the last whole line"
        );
        std::fs::remove_file(&p).unwrap();
    }

    /// /dev/full fails every write with ENOSPC: nothing partial stays, every line is counted.
    #[test]
    fn a_full_device_loses_counted_lines_and_fails_every_later_write() {
        let Ok(file) = File::options().write(true).open("/dev/full") else {
            eprintln!("SKIPPED: no /dev/full");
            return;
        };
        let policy = FlushPolicy {
            max_lines: 2,
            max_age: Duration::from_secs(1),
        };
        let mut f = LineFile::over(Path::new("/dev/full"), file, policy, 0);
        f.write_all(b"1\n").unwrap();
        let e = f.write_all(b"2\n").unwrap_err();
        assert_eq!(e.raw_os_error(), Some(libc::ENOSPC), "{e}");
        assert_eq!((f.lines_on_file(), f.lost_lines()), (0, 2));
        assert!(f.write_all(b"3\n4\n").is_err());
        assert_eq!(f.lost_lines(), 4);
        assert!(f.failure().unwrap().what.contains("No space left"));
    }
}
