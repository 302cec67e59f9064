//! Run files: the one CSV format that `design simulate` and `rtd-log` write and that `design evaluate` and
//! `design plot` read.
//!
//! One header row of `name [unit]` cells, then one row per sample. Column order (the writer's;
//! the reader accepts any order and classifies columns by name):
//!
//! | columns | meaning |
//! |---|---|
//! | `t [s]` | time since start, first column |
//! | `ref_<joint> [rad]` | reference of each joint |
//! | `unshaped_<joint> [rad]` | simulated runs only: the reference before the range/rate shaper |
//! | `<name> [unit]` | every measurement (potentiometer, tacho, strain gauge) |
//! | `u_<name> [V]` | every actuator input (the voltage sent to the DAC) |
//! | `xhat_<state> [unit]` | the estimated states |
//! | `yc_<name> [unit]` | the controlled outputs (tip angles, then their velocities) |
//! | `true_<name> [unit]` | simulated runs only: the plant's true tip angles `true_tip1 [rad]`…, then its flexible coordinates `true_q1_1 [1]`… |
//! | `sched_<axis> [unit]` | the scheduling point |
//! | `fault [1]`, `payload_est [kg]`, `payload_conf [1]` | fault word, payload estimate, its confidence |
//!
//! `#` lines carry what replay needs beyond the columns ([`notes`]): the controller's set-up
//! after the header, each row's sequence number and loop state where they change.
//!
//! Inputs carry the `u_` prefix so that a measurement in volts cannot be mistaken for an input.
//! Numbers are written with Rust's shortest round-trip formatting, so a written run reads back
//! bit for bit and two identical runs give identical files.
//!
//! This is the only implementation of the format: `design simulate` writes it with
//! [`RunSchema::from_artifact`], and the daemon publishes the same `from_artifact(..).header()`
//! for `rtd-log`, which reads it back with [`RunSchema::from_header`] and writes the same
//! columns; without a published header `rtd-log` falls back to [`RunSchema::generic`].
//!
//! ```
//! use ctl::run::{Run, RunRow, RunSchema, RunWriter};
//! use ctl::Signal;
//! let sig = |n: &str, u: &str| Signal { name: n.into(), unit: u.into() };
//! let schema = RunSchema {
//!     joints: vec!["theta1".into()],
//!     measurements: vec![sig("pot1", "rad"), sig("sg1", "1")],
//!     inputs: vec![sig("motor1", "V")],
//!     states: vec![sig("theta_b1", "rad")],
//!     controlled: vec![sig("tip1", "rad")],
//!     sched: vec![sig("payload", "kg")],
//!     unshaped: vec![],
//!     truth: vec![],
//! };
//! let mut w = RunWriter::new(Vec::new(), schema.clone()).unwrap();
//! w.write_row(&RunRow { t: 0.0, refs: &[0.5], unshaped: &[], y: &[0.0, 0.0], u: &[1.0],
//!     xhat: &[0.0], yc: &[0.0], truth: &[], sched: &[0.1], fault: 0, payload_est: 0.1,
//!     payload_conf: 1.0 }).unwrap();
//! let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
//! let run = Run::parse(&text, "mem.csv").unwrap();
//! assert_eq!(run.schema, schema);
//! assert_eq!(run.column("u_motor1").unwrap(), &[1.0]);
//! ```

mod error;
mod float;
mod generic;
pub mod notes;
mod reader;
mod schema;
mod writer;

pub use error::RunError;
pub use generic::Counts;
pub use notes::{Notes, ReplaySetup, RowNotes, artifact_digest};
pub use reader::{CutRow, Run};
pub use schema::{Column, Role, RunSchema};
pub use writer::{RunRow, RunWriter};
