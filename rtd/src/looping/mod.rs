//! The periodic real-time loop (cyclictest-style), its configuration, statistics and ports.
//!
//! ```text
//! LoopConfig ──► RtLoop::run(clock, backend, law, telemetry, shared, observer) ──► Outcome
//!                     │ every cycle: sleep (absolute) → read → commands → step → write
//!                     │              → latency/compute into LoopStats → sample
//!                     └ on exit: write_safe, always
//! ```
//!
//! ```no_run
//! use rtd::looping::{LoopConfig, RtLoop, Monotonic, NullTelemetry, Shared};
//! # fn demo(backend: &mut dyn rtd::io::Backend, law: &mut dyn rtd::looping::Law) {
//! let mut cfg = LoopConfig::new(1_000_000); // 1 kHz
//! cfg.max_cycles = Some(cfg.cycles_for(2.0));
//! let shared = Shared::default();
//! let mut lp = RtLoop::new(cfg, backend.n_measurements(), backend.n_outputs());
//! let out = lp.run(&mut Monotonic, backend, law, &mut NullTelemetry, &shared, &mut ());
//! assert_eq!(out.final_state, rtd::state::State::Safe);
//! # }
//! ```

pub mod clock;
pub mod config;
pub mod ctl_law;
pub mod overrun;
pub mod ports;
pub mod run;
pub mod shared;
pub mod stats;
pub mod stuck;

pub use clock::{
    Clock, Monotonic, NS_PER_S, monotonic_ns, next_deadline, retry_eintr, sleep_until_once,
};
pub use config::{LoopConfig, Pacing};
pub use ctl_law::CtlLaw;
pub use overrun::{OverrunPolicy, OverrunTracker, Trip};
pub use ports::{Law, NullTelemetry, Observer, SafeOutput, TelemetryPort};
pub use run::{Outcome, RtLoop};
pub use shared::Shared;
pub use stats::{BIN_NS, BINS, HistSnapshot, Histogram, LoopStats, Percentiles, StatsJson};
pub use stuck::StuckDetector;
