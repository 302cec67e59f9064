//! The workbench's face in a browser: the seed's main panel (§19.6, Fig. 19.19) — model, design,
//! reference, plots, commands — with the arm's animation and the live scope of a running daemon.
//!
//! An ordinary process: a small synchronous HTTP server ([`server`]) bound to 127.0.0.1 unless the
//! operator allows a remote bind with a token ([`trust`]), one static page (every asset embedded in
//! the binary, [`assets`]) and a JSON API ([`api`]) that calls the same library functions as the
//! `design` commands (`design::cmd::*`), so the panel and the CLI cannot disagree. The scope and the
//! command buttons go through `rtd`'s client and scope modules ([`daemon`]); nothing here runs in
//! or waits on the real-time loop.
//!
//! ```text
//! panel --port 8017            # then open http://127.0.0.1:8017/
//! design panel --port 8017     # the same, through the design tool
//! ```

pub mod api;
pub mod assets;
pub mod cli;
pub mod daemon;
pub mod server;
pub mod trust;
pub mod work;
