//! Errors of reading and writing run files.

use thiserror::Error;

/// Everything that can be wrong with a run file; each message names the file, the line and the
/// column where it applies. Lines count from 1, the header being line 1.
#[derive(Debug, Error)]
pub enum RunError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// The file has no header row.
    #[error("{path}: empty file, expected a header row of `name [unit]` columns")]
    Empty { path: String },
    /// A header cell is not of the form `name [unit]`.
    #[error(
        "{path}: line 1, column {column}: header cell `{cell}` is not of the form `name [unit]`"
    )]
    BadHeader {
        path: String,
        column: usize,
        cell: String,
    },
    /// The first header cell is not `name [unit]`: not a run file (its line is not quoted).
    #[error("{path}: line 1 does not start with a `name [unit]` header cell: not a run file")]
    NotARunFile { path: String },
    /// Two columns have the same name.
    #[error("{path}: line 1, column {column}: duplicate column `{name}`")]
    Duplicate {
        path: String,
        column: usize,
        name: String,
    },
    /// A column the format requires is absent.
    #[error("{path}: missing column `{name}`{hint}")]
    MissingColumn {
        path: String,
        name: String,
        hint: String,
    },
    /// A column has the wrong unit.
    #[error("{path}: column `{name}` has unit `{found}`, expected `{expected}`")]
    WrongUnit {
        path: String,
        name: String,
        found: String,
        expected: String,
    },
    /// A data row has a different number of cells than the header.
    #[error("{path}: line {line}: {found} cells, the header has {expected}")]
    Ragged {
        path: String,
        line: usize,
        found: usize,
        expected: usize,
    },
    /// A cell is not a number.
    #[error("{path}: line {line}, column {column} (`{name}`): `{value}` is not a number")]
    NotANumber {
        path: String,
        line: usize,
        column: usize,
        name: String,
        value: String,
    },
    /// Time does not increase strictly.
    #[error("{path}: line {line}: time {t} s does not increase (previous {prev} s)")]
    TimeNotIncreasing {
        path: String,
        line: usize,
        t: f64,
        prev: f64,
    },
    /// A header that must be the writer's own (the one the daemon publishes) has a column
    /// out of place: another order, or a signal name that reads as another group's.
    #[error(
        "{path}: line 1, column {column}: `{found}` where the run writer puts `{expected}` (a signal name with a reserved prefix, or columns out of order)"
    )]
    NotCanonical {
        path: String,
        column: usize,
        found: String,
        expected: String,
    },
    /// A row handed to the writer does not match the schema.
    #[error("run writer: {group} has {found} values, the schema has {expected}")]
    RowShape {
        group: &'static str,
        found: usize,
        expected: usize,
    },
}
