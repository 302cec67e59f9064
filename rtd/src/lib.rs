//! The real-time daemon of flexarm.

pub mod io;
