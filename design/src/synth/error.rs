//! The one error type of synthesis: every variant names the file or the grid point at fault.

use crate::lti::LtiError;

/// Why a design could not be synthesised.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// A file is not valid TOML/JSON or does not have the expected shape.
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    /// A field holds a value outside what it may be.
    #[error("{path}: {field} = {value}: expected {expected}")]
    Field {
        path: String,
        field: String,
        value: String,
        expected: String,
    },
    /// The rig model could not be built or linearised.
    #[error("{0}")]
    Model(String),
    /// The numerics failed at a grid point.
    #[error("{stage} at point {at}: {source}")]
    Numerics {
        at: String,
        stage: &'static str,
        source: LtiError,
    },
    /// The stability certificate failed.
    #[error(
        "schedule certificate failed at {kind} {at}: closed-loop spectral radius {rho:.6} >= 1 \
         ({failed} of {checked} points unstable); refine the grid there"
    )]
    Certificate {
        kind: &'static str,
        at: String,
        rho: f64,
        failed: usize,
        checked: usize,
    },
    /// The controller designed on a reduced model destabilises the full plant (spillover).
    #[error(
        "--reduce {reduction}: the reduced controller destabilises the full {n}-state plant at {at} \
         (ρ = {rho:.6}); keep more states"
    )]
    FullPlant {
        reduction: String,
        n: usize,
        at: String,
        rho: f64,
    },
    /// The artifact could not be validated or written.
    #[error("{0}")]
    Ctl(String),
}

impl SynthError {
    pub(crate) fn field(
        path: &str,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        SynthError::Field {
            path: path.to_string(),
            field: field.into(),
            // A long value (a grid of 10⁵ numbers) is quoted cut short.
            value: model::files::cut(&value.to_string(), model::files::QUOTE_CHARS).into_owned(),
            expected: expected.into(),
        }
    }
}
