//! The Comedi backend (feature `comedi`): the rig's potentiometers, tachometers and strain
//! gauges read, and its motor amplifiers driven, through Comedi data-acquisition cards.
//!
//! Layers, lowest first: `comedi-sys` (bindgen) → [`device`] and [`insn`] (the safe wrapper; the
//! only code that touches a raw pointer) → [`check`] and [`convert`] (start-up checks, code ↔ SI)
//! → [`ComediBackend`] (the [`Backend`](crate::io::Backend) the loop drives). docs/comedi.md
//! tells how to bring up a card.
//!
//! ```no_run
//! use std::path::Path;
//! use rtd::io::Backend;
//! use rtd::io::comedi::{IoConfig, open};
//! let text = std::fs::read_to_string("configs/rig1.toml").unwrap();
//! let io = IoConfig::from_rig_toml(&text, Path::new("configs/rig1.toml")).unwrap();
//! let mut rig = open(Path::new("/dev/comedi0"), &io).unwrap();
//! let mut y = vec![0.0; rig.n_measurements()];
//! rig.read(&mut y).unwrap();
//! rig.write_safe().unwrap();
//! ```

mod backend;
pub mod check;
pub mod config;
pub mod convert;
pub mod device;
mod error;
pub mod insn;
mod probe;
pub mod safety;

pub use backend::{ComediBackend, open};
pub use config::{Aref, IoConfig, Line, Signal};
pub use error::ComediError;
pub use probe::{
    BoardInfo, RangeInfo, SubdeviceInfo, probe, probe_board, render, starting_io_section,
};
