//! The error of opening, checking and probing a Comedi card. Failures inside the loop are
//! [`IoFault`](crate::io::IoFault) values instead.

use std::path::PathBuf;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ComediError {
    /// The `[io]` section of a rig file is missing, malformed or inconsistent.
    #[error("{origin}: {field}: {message}")]
    Config {
        origin: PathBuf,
        field: String,
        message: String,
    },
    /// `comedi_open` failed.
    #[error(
        "cannot open {device}: {message} (is the comedi module loaded and the device configured? see docs/comedi.md)"
    )]
    Open { device: PathBuf, message: String },
    /// The card does not match the configuration of one signal; nothing was written to the card.
    #[error("signal {signal:?} ({field}) on {device}: {message}; no output was written")]
    Mismatch {
        signal: String,
        field: String,
        device: PathBuf,
        message: String,
    },
    /// A query of the card failed.
    #[error("{device}: {what} failed: {message}")]
    Query {
        device: PathBuf,
        what: String,
        message: String,
    },
    /// Writing the safe output at start-up failed.
    #[error("{device}: writing the safe output (0 V on every DAC) failed: {message}")]
    Safe { device: PathBuf, message: String },
}
