//! The fault-injection matrix (the table is in RELIABILITY.md): one test per
//! case, each asserting the end state, the event emitted with its reason, and that the last
//! output written is the safe output. Sensor and I/O faults are injected into the simulated
//! rig by a recording wrapper ([`common::Rec`]); timing faults by a law that sleeps; signals
//! in a child process of this test binary (a signal reaches the whole process); process faults
//! (SIGKILL, a replaced ctl.bin) against the `rtd` binary. Short runs, normal priority.

#[cfg(feature = "comedi")]
#[path = "../comedi_common/mod.rs"]
mod comedi_common;
#[path = "../loop_common/mod.rs"]
mod loop_common;
#[path = "../telemetry_common/mod.rs"]
mod telemetry_common;

mod common;
mod guards;
mod io;
mod latch;
mod owner;
mod privilege;
mod process;
mod sensors;
mod subscribers;
mod timing;
