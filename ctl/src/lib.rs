//! The controller artifact (`ctl.bin`) and the allocation-free runtime step shared by
//! `design simulate` and `rtd`.
//!
//! - [`artifact`]: the body types (what the controller was designed for, the schedule, limits);
//! - [`format`]: the file container (magic, version, length, CRC-32C, postcard body):
//!   [`save`], [`load`], [`to_bytes`], [`from_bytes`];
//! - [`validate()`]: dimensions, finiteness, grids, stability certificate, limits;
//! - [`runtime`]: [`Controller`], the step (Kalman data update, feed-forward, state feedback,
//!   integral action with anti-windup, time update, schedule interpolation);
//! - [`payload`]: the online payload estimator that drives the schedule's payload axis;
//! - [`reference`]: reference signals, their spec grammar and the [`ReferenceShaper`];
//! - [`feedforward`]: static map, model feedforward or input shaping of the reference, and the
//!   planner's check that a move fits the inputs;
//! - [`guard`]: the guards that do not trust the controller (reference margin, following error,
//!   divergence) and their parameters [`GuardLimits`], run by [`Runner`];
//! - [`run`]: the run CSV that `design simulate` and `rtd-log` write and `design evaluate`/`plot`
//!   read ([`run::RunSchema`], [`run::RunWriter`], [`run::Run`]);
//! - [`verify`]: before an artifact may run: the certificate recomputed from its own matrices and
//!   the binding to the rig file (identity, signals, an envelope it may only narrow);
//! - [`testing`]: an [`testing::ArtifactBuilder`] for hand-built artifacts in tests.
//!
//! ```
//! use ctl::{Controller, testing::ArtifactBuilder};
//! let a = ArtifactBuilder::new(2, 1, 2, 1).build();
//! let bytes = ctl::to_bytes(&a).unwrap();
//! let back = ctl::from_bytes(&bytes).unwrap();
//! let mut c = Controller::new(&back).unwrap();
//! let mut u = [0.0];
//! c.step(&[0.0, 0.0], &[0.0], &mut u).unwrap();
//! assert!(u[0].is_finite());
//! ```

pub mod artifact;
pub mod error;
pub mod feedforward;
pub mod format;
pub mod guard;
pub mod payload;
pub mod reference;
pub mod run;
pub mod runner;
pub mod runtime;
pub mod testing;
pub mod validate;
pub mod verify;

pub use artifact::{
    Artifact, Axis, AxisVar, GridPoint, Limits, Mat, PayloadEstimation, Provenance, Signal,
};
pub use error::CtlError;
pub use feedforward::Feedforward;
pub use format::{FORMAT_VERSION, HEADER_LEN, MAGIC, from_bytes, load, save, to_bytes};
pub use guard::GuardLimits;
pub use reference::{Reference, ReferenceContext, ReferenceShaper};
pub use runner::Runner;
pub use runtime::{Controller, Fault, fault_bits};
pub use validate::{Dims, validate};
