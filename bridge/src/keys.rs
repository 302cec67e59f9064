//! The zenoh keys of a rig: `flexarm/<rig>/<leaf>`, the iceoryx2 service names' own layout.

pub const TELEMETRY: &str = "telemetry";
pub const EVENTS: &str = "events";
pub const SCHEMA: &str = "schema";
pub const COMMAND: &str = "command";
/// Stop commands only (access control may let more peers stop than command).
pub const STOP: &str = "stop";

/// `flexarm/<rig>/<leaf>`; the rig name is checked as the daemon checks it
/// (`[A-Za-z0-9_.-]`, so it cannot hold a zenoh wildcard or separator).
pub fn key(rig: &str, leaf: &str) -> Result<String, rtd::telemetry::TelemetryError> {
    rtd::telemetry::services::check_rig_name(rig)?;
    Ok(format!("flexarm/{rig}/{leaf}"))
}

#[cfg(test)]
mod tests {
    #[test]
    fn rig_names_that_would_widen_a_key_are_refused() {
        assert_eq!(
            super::key("lab1", "telemetry").unwrap(),
            "flexarm/lab1/telemetry"
        );
        for bad in ["*", "a/b", "**", "", "a$b"] {
            assert!(super::key(bad, "telemetry").is_err(), "{bad}");
        }
    }
}
