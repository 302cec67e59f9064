//! The one error type of the `model` crate.

use std::path::PathBuf;

/// Everything that can go wrong while reading a rig or building its model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io { file: PathBuf, message: String },
    /// The TOML text does not parse or does not match the expected layout (unknown key, missing key,
    /// wrong type). The message gives the line, the column and the TOML parser's message, never
    /// the source line ([`crate::files::toml_error`]).
    #[error("{file}: {message}")]
    Syntax { file: PathBuf, message: String },
    /// A file is not a regular file, too large, or not text ([`crate::files`]).
    #[error(transparent)]
    File(#[from] crate::files::FileError),
    /// A field has a value outside what the model accepts.
    #[error("{file}: field `{field}` = {value}: expected {expected}")]
    Field {
        file: PathBuf,
        field: String,
        value: String,
        expected: String,
    },
    /// A rig names a component that the parameter database does not hold.
    #[error("{file}: field `{field}` = \"{name}\": {detail}")]
    UnknownComponent {
        file: PathBuf,
        field: String,
        name: String,
        detail: String,
    },

    /// An operating point outside the rig's ranges, or of the wrong dimension.
    #[error("operating point: {what} = {value}: {expected}")]
    OperatingPoint {
        what: String,
        value: String,
        expected: String,
    },
    /// A numerical procedure failed (singular mass matrix, no convergence).
    #[error("numerics: {0}")]
    Numeric(String),
}

impl ModelError {
    pub(crate) fn field(
        file: &std::path::Path,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        ModelError::Field {
            file: file.to_path_buf(),
            field: field.into(),
            // A long value (a list of 10⁵ numbers) is quoted cut short.
            value: crate::files::cut(&value.to_string(), crate::files::QUOTE_CHARS).into_owned(),
            expected: expected.into(),
        }
    }
}
