//! The one error type of the crate: file format, validation and reference specs.
//!
//! Faults inside the real-time step are not errors of this kind: they are the plain `Copy` values
//! of [`crate::runtime::Fault`], cheap to return and to publish.

use std::path::PathBuf;

/// Everything that can go wrong outside the real-time step.
#[derive(Debug, thiserror::Error)]
pub enum CtlError {
    /// Reading or writing the artifact file failed.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is not a regular file, or too large ([`model::files`]); checked before reading.
    #[error(transparent)]
    File(#[from] model::files::FileError),
    /// A problem in a named file (the inner error says which).
    #[error("{}: {source}", path.display())]
    InFile {
        path: PathBuf,
        #[source]
        source: Box<CtlError>,
    },
    /// The data ends before the header or the body it announces is complete.
    #[error("truncated at byte {at}: expected {expected} bytes ({what})")]
    Truncated {
        at: usize,
        expected: u64,
        what: &'static str,
    },
    /// The file does not start with `FLEXCTL\0`.
    #[error("not a ctl.bin file: magic is {found:02x?}, expected {expected:02x?} (\"FLEXCTL\\0\")")]
    BadMagic { found: [u8; 8], expected: [u8; 8] },
    /// The format version is not the one this build reads.
    #[error("format version {found}, this build reads {supported}")]
    Version { found: u32, supported: u32 },
    /// More bytes follow the body than the header announces.
    #[error("{extra} trailing bytes after the {body_len}-byte body announced by the header")]
    TrailingBytes { extra: usize, body_len: u64 },
    /// The CRC-32C of the body does not match the header.
    #[error("checksum mismatch: header says {stored:#010x}, body has {computed:#010x}")]
    Checksum { stored: u32, computed: u32 },
    /// The body is not a valid postcard encoding of an [`crate::Artifact`].
    #[error("body does not decode: {0}")]
    Decode(String),
    /// The body could not be encoded.
    #[error("body does not encode: {0}")]
    Encode(String),
    /// The artifact decodes but is not a usable controller; the message names field, point, value.
    #[error("invalid artifact: {0}")]
    Invalid(String),
    /// The recomputed stability certificate refuses the artifact (`crate::verify`).
    #[error("certificate: {0}")]
    Certificate(String),
    /// The artifact does not fit the rig it is to run on (`crate::verify::bind`).
    #[error("not for rig {rig:?}: {message}")]
    Rig { rig: String, message: String },
    /// A reference spec string does not parse.
    #[error("reference spec {spec:?}: {message}")]
    Spec { spec: String, message: String },
    /// A reference table (CSV) does not parse.
    #[error("reference table, line {line}: {message}")]
    Table { line: usize, message: String },
}
