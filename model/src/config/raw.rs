//! The raw serde mirror of a rig file (stage one of two; `super::validate` builds the `Rig`).

use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRig {
    pub name: String,
    /// Parameter database, relative to the rig file.
    pub params: String,
    /// Calibrated values merged over the picks (`super::overrides`), relative to the rig file.
    pub overrides: Option<String>,
    pub mounting: String,
    pub fidelity: RawFidelity,
    pub payload: RawPayload,
    pub joints: Vec<RawJoint>,
    pub links: Vec<RawLink>,
    /// The lab-owned safety envelope (`super::safety`); defaults apply when absent.
    pub safety: Option<RawSafety>,
    /// The Comedi channel map, read by `rtd`; ignored here.
    #[allow(dead_code)]
    pub io: Option<toml::Value>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFidelity {
    pub modes_per_link: i64,
    pub beam: String,
    pub elements: Option<i64>,
    pub actuator: String,
    pub friction: bool,
    /// Velocity (rad/s at the joint) over which the Coulomb sign is smoothed by tanh(v/v_s).
    pub friction_smoothing: Option<f64>,
    /// "second-order" (default) or "first-order": see `config::Kinematics`.
    pub kinematics: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPayload {
    pub nominal: toml::Value,
    pub max: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoint {
    pub hub: toml::Value,
    pub motor: toml::Value,
    pub pot: toml::Value,
    pub tacho: toml::Value,
    pub dac: toml::Value,
    pub range: [f64; 2],
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLink {
    pub beam: toml::Value,
    #[serde(default)]
    pub strain_gauges: Vec<RawGauge>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGauge {
    pub sensor: toml::Value,
    /// Distance from the clamp, m.
    pub position: f64,
    /// Reading per µstrain at the gauge (a calibration; default 1).
    pub scale: Option<f64>,
    /// Reading at zero strain, µstrain (a calibration; default 0).
    pub offset: Option<f64>,
}

/// One number for every joint, or one per joint.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum PerJoint {
    One(f64),
    Each(Vec<f64>),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSafety {
    pub u_max: Option<PerJoint>,
    pub rate_max: Option<PerJoint>,
    pub accel_max: Option<PerJoint>,
    pub reference_margin: Option<PerJoint>,
    pub following_error: Option<PerJoint>,
    pub following_time: Option<f64>,
    pub divergence_time: Option<f64>,
}
