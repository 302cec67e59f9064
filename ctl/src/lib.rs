//! The controller artifact (`ctl.bin`) and the allocation-free runtime step shared by
//! `design simulate` and `rtd`.

pub mod artifact;

pub use artifact::{Artifact, Axis, AxisVar, GridPoint, Limits, Mat, Provenance, Signal};
