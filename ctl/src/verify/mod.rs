//! Verification of an artifact before it may move an arm: what `rtd` and `design inspect` do
//! at load and `design synth` before it writes, one implementation for all three.
//!
//! - [`recertify`]: the closed-loop spectral radius of every grid point and midpoint,
//!   recomputed from the artifact's own matrices ([`certificate`]);
//! - [`feedforward::check`]: the model feedforward recomputed from each point's own plant;
//! - [`bind`]: the artifact against the rig file it runs on — rig name, physics digest, signals,
//!   and the envelope, which the artifact may only narrow ([`binding`]).
//!
//! A checksum only says the file is the one written; these say it is a controller that may
//! run on this rig.

pub mod binding;
pub mod certificate;
pub mod closed_loop;
pub mod feedforward;

pub use binding::{Outside, Override, bind, limits_outside};
pub use certificate::{RHO_TOLERANCE, Recertified, recertify};
pub use closed_loop::ControllerMatrices;

use crate::artifact::Artifact;
use crate::error::CtlError;

/// What a full verification found.
#[derive(Debug, Clone, PartialEq)]
pub struct Verified {
    pub certificate: Recertified,
    /// Operator overrides that were used (to be logged).
    pub notes: Vec<String>,
}

/// Validates, re-certifies and (with a rig) binds `a`: the checks a controller passes before it
/// runs.
pub fn verify(
    a: &Artifact,
    rig: Option<&model::config::Rig>,
    ovr: Override,
) -> Result<Verified, CtlError> {
    crate::validate(a)?;
    let certificate = recertify(a)?;
    feedforward::check(a)?;
    let notes = match rig {
        Some(rig) => bind(a, rig, ovr)?,
        None => Vec::new(),
    };
    Ok(Verified { certificate, notes })
}
