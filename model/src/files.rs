//! Reading files that come from outside the process, with a bound on what they may cost.
//!
//! Every file a user names (rig and design TOML, the parameter database, `ctl.bin`, reference
//! tables, run CSVs, `--model` JSON) is read through [`BoundedFile`] (or [`read_bounded`],
//! [`read_bounded_string`]), which
//!
//! 1. opens with `O_NONBLOCK`, so that a FIFO or a device cannot hang the open (a FIFO given as
//!    `ctl.bin` would hang `rtd` forever);
//! 2. `fstat`s the open file (not the path: no race with a rename) and refuses anything but a
//!    regular file (`/dev/zero` was read until memory ran out);
//! 3. refuses a file larger than the maximum for its kind before reading a byte (a 100 MB rig
//!    TOML took 5 GB and printed a 105 MB error);
//! 4. reads at most `max + 1` bytes, so a file that grows while it is read is refused too;
//! 5. lets the caller look at the first bytes before reading the rest ([`BoundedFile::read_head`]:
//!    `ctl.bin` checks its magic before the body is read).
//!
//! Errors ([`FileError`]) name the file, what it was expected to be and what was found; they
//! never quote the file's content. [`toml_error`] formats a TOML parser error without the source
//! line it would quote, and [`cut`] shortens long values quoted in messages.

use std::borrow::Cow;
use std::fs::File;
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

const KIB: u64 = 1 << 10;
const MIB: u64 = 1 << 20;

/// Largest rig file, parameter database, design file or goals file: the shipped ones are
/// 1–10 KiB; a TOML config 100 times the largest is still a config.
pub const MAX_CONFIG_BYTES: u64 = MIB;
/// Largest `--model` state-space JSON: one grid point of at most a few hundred states (a
/// 300-state model in full is ≈ 2 MB of numbers).
pub const MAX_MODEL_BYTES: u64 = 4 * MIB;
/// Largest reference table CSV: 10⁶ rows of time and two joints (≈ 30 B a row) fit.
pub const MAX_TABLE_BYTES: u64 = 64 * MIB;
/// Largest run CSV that `design evaluate`/`plot` read into memory (the text, then its columns:
/// ≈ 2× the file in all). A bound on what is read, not on what `rtd-log` may write.
pub const MAX_RUN_BYTES: u64 = 1024 * MIB;

/// Why a file from outside could not be read. Every variant names the file and what it was
/// expected to be (`what`: "rig file", "ctl.bin", …); none quotes the file's content.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FileError {
    /// `open` failed (missing, permission denied, …).
    #[error("{}: cannot open the {what}: {message}", file.display())]
    Open {
        file: PathBuf,
        what: &'static str,
        message: String,
    },
    /// The path is not a regular file (a FIFO, a device, a directory, a socket).
    #[error("{}: expected the {what} as a regular file, found {found}", file.display())]
    NotRegular {
        file: PathBuf,
        what: &'static str,
        found: &'static str,
    },
    /// The file is larger than its kind may be (checked before reading, and again while reading
    /// in case it grows).
    #[error(
        "{}: the {what} is {found} bytes, expected at most {max} bytes ({})",
        file.display(),
        human(*max)
    )]
    TooLarge {
        file: PathBuf,
        what: &'static str,
        /// The size found (while reading: at least this many).
        found: u64,
        max: u64,
    },
    /// `read` or `fstat` failed.
    #[error("{}: cannot read the {what}: {message}", file.display())]
    Read {
        file: PathBuf,
        what: &'static str,
        message: String,
    },
    /// A text file holds bytes that are not UTF-8 (a binary file where text was expected).
    #[error(
        "{}: expected the {what} as UTF-8 text, found a byte that is not (at offset {at}): \
         not a text file?",
        file.display()
    )]
    NotText {
        file: PathBuf,
        what: &'static str,
        at: usize,
    },
}

impl FileError {
    /// The file the error is about.
    pub fn file(&self) -> &Path {
        match self {
            FileError::Open { file, .. }
            | FileError::NotRegular { file, .. }
            | FileError::TooLarge { file, .. }
            | FileError::Read { file, .. }
            | FileError::NotText { file, .. } => file,
        }
    }

    /// The message without the leading `file: `, for errors that name the file themselves.
    pub fn detail(&self) -> String {
        let full = self.to_string();
        let prefix = format!("{}: ", self.file().display());
        full.strip_prefix(&prefix)
            .map_or(full.clone(), str::to_string)
    }
}

fn human(bytes: u64) -> String {
    if bytes >= MIB && bytes.is_multiple_of(MIB) {
        format!("{} MiB", bytes / MIB)
    } else if bytes >= KIB && bytes.is_multiple_of(KIB) {
        format!("{} KiB", bytes / KIB)
    } else {
        format!("{bytes} B")
    }
}

fn kind_of(t: std::fs::FileType) -> &'static str {
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// An open regular file of at most `max` bytes (see the module doc).
#[derive(Debug)]
pub struct BoundedFile {
    file: File,
    path: PathBuf,
    what: &'static str,
    max: u64,
    size: u64,
    /// Bytes read so far.
    read: u64,
}

impl BoundedFile {
    /// Open `path` (`what` names its kind in errors) and check that it is a regular file of at
    /// most `max` bytes. Nothing is read yet.
    pub fn open(path: &Path, max: u64, what: &'static str) -> Result<BoundedFile, FileError> {
        let file = std::fs::OpenOptions::new()
            .read(true)
            // A FIFO opened for reading blocks until a writer comes; a tty may become the
            // controlling terminal. Neither is wanted of a config.
            .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
            .open(path)
            .map_err(|e| FileError::Open {
                file: path.to_path_buf(),
                what,
                message: e.to_string(),
            })?;
        let meta = file.metadata().map_err(|e| FileError::Read {
            file: path.to_path_buf(),
            what,
            message: e.to_string(),
        })?;
        if !meta.file_type().is_file() {
            return Err(FileError::NotRegular {
                file: path.to_path_buf(),
                what,
                found: kind_of(meta.file_type()),
            });
        }
        if meta.len() > max {
            return Err(FileError::TooLarge {
                file: path.to_path_buf(),
                what,
                found: meta.len(),
                max,
            });
        }
        Ok(BoundedFile {
            file,
            path: path.to_path_buf(),
            what,
            max,
            size: meta.len(),
            read: 0,
        })
    }

    /// The size `fstat` gave at open, bytes.
    pub fn size(&self) -> u64 {
        self.size
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Read up to `n` bytes from where the reading stands (fewer only at the end of the file).
    pub fn read_head(&mut self, n: usize) -> Result<Vec<u8>, FileError> {
        let mut buf = Vec::with_capacity(n.min(self.size as usize));
        (&mut self.file)
            .take(n as u64)
            .read_to_end(&mut buf)
            .map_err(|e| self.read_error(e))?;
        self.read += buf.len() as u64;
        Ok(buf)
    }

    /// Read the rest of the file, appended to `head` (what [`BoundedFile::read_head`] gave, or
    /// empty), refusing it when the whole exceeds the maximum.
    pub fn read_rest(mut self, mut head: Vec<u8>) -> Result<Vec<u8>, FileError> {
        // max + 1: a file that grew past the maximum after the fstat is seen to have.
        let left = (self.max + 1).saturating_sub(self.read);
        let expect = self.size.saturating_sub(self.read).min(left);
        head.reserve(expect as usize);
        (&mut self.file)
            .take(left)
            .read_to_end(&mut head)
            .map_err(|e| self.read_error(e))?;
        if head.len() as u64 > self.max {
            return Err(FileError::TooLarge {
                file: self.path,
                what: self.what,
                found: head.len() as u64,
                max: self.max,
            });
        }
        Ok(head)
    }

    fn read_error(&self, e: std::io::Error) -> FileError {
        FileError::Read {
            file: self.path.clone(),
            what: self.what,
            message: e.to_string(),
        }
    }
}

/// The bytes of the regular file `path`, at most `max` of them (see the module doc).
pub fn read_bounded(path: &Path, max: u64, what: &'static str) -> Result<Vec<u8>, FileError> {
    BoundedFile::open(path, max, what)?.read_rest(Vec::new())
}

/// The text of the regular file `path`, at most `max` bytes of UTF-8.
pub fn read_bounded_string(path: &Path, max: u64, what: &'static str) -> Result<String, FileError> {
    let bytes = read_bounded(path, max, what)?;
    String::from_utf8(bytes).map_err(|e| FileError::NotText {
        file: path.to_path_buf(),
        what,
        at: e.utf8_error().valid_up_to(),
    })
}

/// Most characters of a value or spec quoted in an error message.
pub const QUOTE_CHARS: usize = 80;

/// `s` if it is at most `max` characters, else its first `max` characters and
/// `"… (N bytes)"`: long values (a reference spec, a 10⁵-entry grid) are quoted cut short.
pub fn cut(s: &str, max: usize) -> Cow<'_, str> {
    match s.char_indices().nth(max) {
        None => Cow::Borrowed(s),
        Some((end, _)) => Cow::Owned(format!("{}… ({} bytes)", &s[..end], s.len())),
    }
}

/// Most characters of a TOML parser's message kept by [`toml_error`] (its longest usual
/// message, "unknown field … expected one of …" over a dozen keys, fits).
pub const TOML_MESSAGE_CHARS: usize = 400;

/// A TOML parse error as `line L, column C: message`, without the source line the parser's own
/// `Display` quotes: a file that is not TOML at all (`params = "/etc/shadow"`) must not have its
/// first line printed, nor a 100 MB one-line file printed whole. The position is enough to find
/// the place in the file; the message (cut to [`TOML_MESSAGE_CHARS`]) says what is wrong.
pub fn toml_error(e: &toml::de::Error, text: &str) -> String {
    let message = cut(e.message().trim(), TOML_MESSAGE_CHARS);
    match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            // The key of that line names the field; only a plain TOML key is quoted, never a
            // value or anything of a line that is not `key = …`.
            let key = text
                .lines()
                .nth(line - 1)
                .and_then(|l| l.split_once('='))
                .map(|(k, _)| k.trim())
                .filter(|k| {
                    (1..=64).contains(&k.len())
                        && k.bytes()
                            .all(|b| b.is_ascii_alphanumeric() || b"_-.".contains(&b))
                });
            match key {
                Some(k) => format!(
                    "TOML parse error at line {line}, column {column} (key `{k}`): {message}"
                ),
                None => format!("TOML parse error at line {line}, column {column}: {message}"),
            }
        }
        None => format!("TOML parse error: {message}"),
    }
}

/// 1-based line and column (in characters) of byte `at` of `text`.
pub fn line_column(text: &str, at: usize) -> (usize, usize) {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |k| k + 1);
    (line, before[start..].chars().count() + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("model-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn a_small_regular_file_is_read_whole() {
        let p = temp("small.toml");
        std::fs::write(&p, "a = 1\n").unwrap();
        assert_eq!(read_bounded_string(&p, 100, "rig file").unwrap(), "a = 1\n");
        assert_eq!(read_bounded(&p, 6, "rig file").unwrap().len(), 6);
    }

    #[test]
    fn a_file_one_byte_over_the_maximum_is_refused_naming_file_size_and_maximum() {
        let p = temp("big.toml");
        std::fs::write(&p, [b'x'; 11]).unwrap();
        let e = read_bounded(&p, 10, "rig file").unwrap_err();
        assert!(
            matches!(
                e,
                FileError::TooLarge {
                    found: 11,
                    max: 10,
                    ..
                }
            ),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(msg.starts_with(&p.display().to_string()), "{msg}");
        assert!(
            msg.contains("rig file is 11 bytes, expected at most 10 bytes"),
            "{msg}"
        );
        assert!(!msg.contains("xxx"), "quotes the content: {msg}");
    }

    #[test]
    fn a_character_device_a_directory_and_a_fifo_are_refused_for_what_they_are() {
        let e = read_bounded(Path::new("/dev/zero"), 10, "ctl.bin").unwrap_err();
        assert_eq!(
            e.to_string(),
            "/dev/zero: expected the ctl.bin as a regular file, found a character device"
        );
        let e = read_bounded(&std::env::temp_dir(), 10, "rig file").unwrap_err();
        assert!(
            matches!(
                e,
                FileError::NotRegular {
                    found: "a directory",
                    ..
                }
            ),
            "{e:?}"
        );
        let fifo = temp("fifo");
        let _ = std::fs::remove_file(&fifo);
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        // No writer: a blocking open would wait forever.
        let e = read_bounded(&fifo, 10, "reference table").unwrap_err();
        assert!(
            matches!(
                e,
                FileError::NotRegular {
                    found: "a FIFO",
                    ..
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn a_missing_file_and_a_binary_file_name_the_file_and_the_kind() {
        let e = read_bounded(Path::new("/nonexistent/x.toml"), 10, "design file").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("/nonexistent/x.toml: cannot open the design file: "),
            "{e}"
        );
        let p = temp("bin.toml");
        std::fs::write(&p, b"ok\xff\xfesecret").unwrap();
        let e = read_bounded_string(&p, 100, "rig file").unwrap_err();
        assert!(matches!(e, FileError::NotText { at: 2, .. }), "{e:?}");
        assert!(!e.to_string().contains("secret"), "{e}");
        assert_eq!(e.file(), p.as_path());
        assert!(
            e.detail().starts_with("expected the rig file as UTF-8"),
            "{e}"
        );
    }

    #[test]
    fn the_head_is_read_before_the_rest_and_the_rest_stays_bounded() {
        let p = temp("head.bin");
        let mut f = File::create(&p).unwrap();
        f.write_all(b"HEADERbody-bytes").unwrap();
        drop(f);
        let mut b = BoundedFile::open(&p, 16, "ctl.bin").unwrap();
        assert_eq!(b.size(), 16);
        let head = b.read_head(6).unwrap();
        assert_eq!(head, b"HEADER");
        assert_eq!(b.read_rest(head).unwrap(), b"HEADERbody-bytes");
        // A short file gives a short head.
        let mut b = BoundedFile::open(&p, 100, "ctl.bin").unwrap();
        assert_eq!(b.read_head(1000).unwrap().len(), 16);
    }

    #[test]
    fn cut_keeps_short_values_and_cuts_long_ones_at_a_character_boundary() {
        assert_eq!(cut("step:0.5", 80), "step:0.5");
        let long = "é".repeat(100);
        let c = cut(&long, 80);
        assert!(c.starts_with(&"é".repeat(80)), "{c}");
        assert!(c.ends_with("… (200 bytes)"), "{c}");
        assert_eq!(c.chars().filter(|&ch| ch == 'é').count(), 80);
    }

    #[test]
    fn a_toml_error_gives_line_and_column_without_the_source_line() {
        let text = "a = 1\nroot:$6$secret-hash:19000:0:99999:7:::\n";
        let e = toml::from_str::<toml::Table>(text).unwrap_err();
        // The parser's own message quotes the line.
        assert!(e.to_string().contains("secret-hash"), "{e}");
        let msg = toml_error(&e, text);
        assert!(
            msg.starts_with("TOML parse error at line 2, column "),
            "{msg}"
        );
        assert!(!msg.contains("secret"), "{msg}");
        assert!(!msg.contains("root"), "{msg}");
    }

    #[test]
    fn line_column_counts_characters_from_one() {
        assert_eq!(line_column("ab\ncdé", 0), (1, 1));
        assert_eq!(line_column("ab\ncdé", 3), (2, 1));
        assert_eq!(line_column("ab\ncdé\n", 7), (2, 4));
        assert_eq!(line_column("ab", 99), (1, 3));
    }
}
