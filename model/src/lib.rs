//! Physics of the flexible-arm rig. Pure math, no I/O beyond reading configs from a path the caller names.
//!
//! * [`config`]: the parameter database and rig descriptions (`configs/*.toml`) → a validated [`Rig`].
//! * [`beam`]: clamped-free Euler–Bernoulli modes (roots of cosh γL cos γL = −1, with a tip body) and the
//!   cubic finite-element beam of §19.4.3.
//! * [`actuator`]: the DC motor in its tacho loop with gear, eq. 19.1 (k1, k2, k3) and its first-order form.
//! * [`arm`]: the nonlinear 1DOF/2DOF arm ẋ = f(x, u) from a Lagrangian over assumed modes (or FEM
//!   shape functions), and its total energy.
//! * [`linear`]: the static equilibrium and the linearisation (A, B, C_m, C_c) of eq. 19.8.
//! * [`sensors`]: pots, tachos, strain gauges (C_m) and the controlled tip angles (C_c).
//! * [`holding`]: the holding currents and the gauges' readings at rest of a vertical rig.
//! * [`sim`]: [`sim::SimRig`], the simulated rig used by `design simulate` and `rtd --sim`.
//! * [`files`]: the bounded reader every file from outside goes through (regular files only,
//!   size-checked before reading), and messages that never quote a file's content.
//!
//! Conventions (see also `docs/model.md`): angles from the +x axis, counter-clockwise; in the vertical
//! mounting gravity acts along −y, so θ = 0 is a link held horizontal (the holding input u0 is
//! non-zero there). x = [z; ż], z = [θ_b1, (θ_b2), q_1…, (q_2…)]; θ_b2 is relative to link 1's tip
//! tangent. Strain gauges read µstrain.
//!
//! ```no_run
//! use model::{config::load_rig, linear::{linearize, OperatingPoint}};
//! let rig = load_rig(std::path::Path::new("configs/rig1dof-vertical.toml")).unwrap();
//! let lin = linearize(&rig, &OperatingPoint { theta: vec![0.0], payload: rig.payload }).unwrap();
//! println!("{} states, u0 = {}", lin.states.len(), lin.u0[0]);
//! ```

pub mod actuator;
pub mod arm;
pub mod beam;
pub mod config;
mod error;
pub mod files;
pub mod holding;
pub mod linalg;
pub mod linear;
pub mod modes;
pub mod sensors;
pub mod sim;

pub use config::{Rig, load_rig, parse_rig};
pub use error::ModelError;
pub use linear::{LinearModel, OperatingPoint, linearize};
pub use sim::{DriveStats, Integrator, SimRig};

/// A named signal with its unit.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Signal {
    pub name: String,
    pub unit: String,
}
