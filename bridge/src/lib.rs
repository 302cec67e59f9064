//! `rtd-bridge`: a rig's telemetry on zenoh, for machines the shared memory does not reach.
//!
//! An ordinary process beside the daemon (never the real-time loop): it subscribes to the rig's
//! iceoryx2 services as any client does and republishes under zenoh keys ([`keys`]):
//!
//! | key | what | how |
//! |---|---|---|
//! | `flexarm/<rig>/telemetry` | every [`rtd::telemetry::Sample`], its bytes as in shared memory | publication; attachment: the daemon's iceoryx2 node id (16 bytes LE) |
//! | `flexarm/<rig>/events` | every [`rtd::telemetry::Event`] | publication, same attachment |
//! | `flexarm/<rig>/schema` | the CSV header and `#` lines the daemon publishes | queryable (a late subscriber asks) and a publication on change |
//! | `flexarm/<rig>/command` | a [`rtd::telemetry::Command`]'s 40 bytes as a query's payload | queryable: answered `forwarded` or an error saying why not ([`commands`]) |
//! | `flexarm/<rig>/stop` | the same, stop commands only | queryable (its own key, for access control) |
//!
//! The wire layout is the daemon's (`include/flexarm_telemetry.h`, docs/telemetry.md), so a C or
//! Python reader of the shared memory reads these bytes the same way. [`remote`] is the other
//! end: a logger that writes the same run files as `rtd-log`, with `rtd-log`'s own recorder.
//!
//! zenoh lives in this crate only: `rtd` never links it.

pub mod commands;
pub mod keys;
pub mod remote;
pub mod serve;
pub mod wire;

/// Failures of the bridge and of its remote logger.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    #[error("zenoh: {0}")]
    Zenoh(String),
    #[error("zenoh config {path}: {what}")]
    Config { path: String, what: String },
    #[error(transparent)]
    Telemetry(#[from] rtd::telemetry::TelemetryError),
    #[error("{0}")]
    Other(String),
}

pub(crate) fn zerr(e: impl std::fmt::Display) -> BridgeError {
    BridgeError::Zenoh(e.to_string())
}

/// A zenoh config: the file's (zenoh's own JSON5 format, `zenoh::Config::from_file`), or the
/// default peer config; `endpoint` (`tcp/10.0.0.1:7447`) is added to `connect` or `listen`.
pub fn zenoh_config(
    file: Option<&std::path::Path>,
    connect: &[String],
    listen: &[String],
    mode: Option<&str>,
) -> Result<zenoh::Config, BridgeError> {
    let mut c = match file {
        Some(p) => zenoh::Config::from_file(p).map_err(|e| BridgeError::Config {
            path: p.display().to_string(),
            what: e.to_string(),
        })?,
        None => zenoh::Config::default(),
    };
    let set = |c: &mut zenoh::Config, key: &str, v: String| {
        c.insert_json5(key, &v).map_err(|e| BridgeError::Config {
            path: key.into(),
            what: e.to_string(),
        })
    };
    if let Some(m) = mode {
        set(&mut c, "mode", format!("{m:?}"))?;
    }
    let list = |v: &[String]| serde_json::to_string(v).expect("strings serialise");
    if !connect.is_empty() {
        set(&mut c, "connect/endpoints", list(connect))?;
        // A named endpoint: no multicast scouting of other peers on the lab network.
        set(&mut c, "scouting/multicast/enabled", "false".into())?;
    }
    if !listen.is_empty() {
        set(&mut c, "listen/endpoints", list(listen))?;
    }
    Ok(c)
}
