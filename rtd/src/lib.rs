//! The real-time daemon of flexarm.
//!
//! - [`daemon`]: start-up in the documented order, the run, the exit report ([`cli`] parses
//!   `rtd`'s command line and calls it);
//! - [`looping`]: the periodic loop (absolute deadlines, skipped periods, overrun policy),
//!   its configuration, statistics and ports; [`state`]: the state machine and fault word;
//! - [`rt`]: the real-time set-up helpers and `rtd check`; [`supervisor`]: sd_notify,
//!   watchdog, stall detection; [`signals`]: SIGINT/SIGTERM;
//! - [`io`]: the backends (simulated rig, Comedi); [`telemetry`]: iceoryx2 and `rtd-log`, which
//!   writes the run CSV of [`ctl::run`]; [`logging`]: the non-blocking, rate-limited log of
//!   both binaries;
//! - [`client`]: the daemon's commands and events as a client sees them (`rtd ctl`);
//!   [`scope`]: a decimating live view of the telemetry for a panel.

pub mod cli;
pub mod client;
pub mod daemon;
pub mod io;
pub mod logging;
pub mod looping;
pub mod rt;
pub mod scope;
pub mod signals;
pub mod state;
pub mod supervisor;
pub mod telemetry;
