//! The offline design tool of flexarm.

pub mod analysis;
pub mod animate;
pub mod cli;
pub mod cmd;
pub mod eval;
pub mod export;
pub mod identify;
pub mod lti;
pub mod plot;
pub mod synth;
/// The run CSV lives in `ctl` so that `rtd-log` writes exactly what `design simulate` writes.
pub use ctl::run;
pub mod replay;
pub mod report;
pub mod robust;
pub mod simulate;
pub mod tune;
