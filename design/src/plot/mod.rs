//! Figures with `plotters`, as SVG or PNG (chosen by the file extension).
//!
//! - [`time`]: time responses of one or several runs overlaid, one colour per run and one line
//!   pattern per signal, so that a simulation and an experiment compare directly;
//! - [`lqg`]: the LQG loop of a grid point broken at a plant input (full controller);
//! - [`freq`], [`margins`] and [`bode`]: the frequency response of a discrete loop L(e^{jωT}),
//!   its gain, phase and disk margins (Nyquist-based, see [`margins`]), and the Bode plot that
//!   marks them;
//! - [`poles`]: the pole map in the z-plane (open and closed loop, over a schedule).
//!
//! Text needs a font: DejaVu Sans (Debian package `fonts-dejavu-core`) or the TrueType file named
//! by `FLEXARM_FONT`, loaded once at the first figure (see [`font`]).

mod axes;
pub mod bode;
pub mod font;
pub mod freq;
pub mod lqg;
pub mod margins;
pub mod poles;
mod render;
pub mod shapes;
pub mod splane;
pub mod style;
pub mod time;

pub use bode::{BodeCurve, Coherence, draw_bode, draw_bode_overlay, draw_plant_bode};
pub use freq::{BodeData, DiscreteLoop, bode_data, bode_from_response, log_grid, wrap_deg};
pub use lqg::{artifact_loop, disturbance_states, lqg_loop};
pub use margins::{Margins, closed_loop_stable, margins};
pub use poles::{PoleSet, draw_pole_map, poles, schedule_pole_sets};
pub use render::Format;
pub use splane::{draw_s_plane, wn_zeta, z_to_s};
pub use time::{Group, Panel, Select, Trace, draw_time, parse_signals, time_panels};

use thiserror::Error;

/// What a figure produced.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSummary {
    /// Number of data series drawn (one legend entry each).
    pub series: usize,
    pub panels: usize,
}

#[derive(Debug, Error)]
pub enum PlotError {
    #[error("{path}: unknown figure format, expected a file name ending in .svg or .png")]
    Format { path: String },
    #[error("{path}: drawing failed: {message}")]
    Draw { path: String, message: String },
    #[error(
        "no font for figure text: tried {tried}; install the Debian package fonts-dejavu-core or set FLEXARM_FONT to a .ttf file"
    )]
    NoFont { tried: String },
    #[error("font file {path} is not a TrueType/OpenType font")]
    BadFont { path: String },
    #[error(
        "--signals: unknown signal `{0}` (groups: tip, hub, ref, strain, modal, input, or a column name)"
    )]
    UnknownSignal(String),
    #[error("{path}: nothing to plot: no column matches {what}")]
    Nothing { path: String, what: String },
    #[error("loop transfer function: {0}")]
    Loop(String),
}
