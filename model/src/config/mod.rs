//! Rig descriptions and the parameter database, read in two stages: a raw serde mirror of the TOML
//! (`raw`), then validation into a [`Rig`] that only holds sensible values (`validate`).
//!
//! A rig file names its parameter database (`params = "params.toml"`, relative to the rig file) and
//! picks components from it by name; any pick may be a table `{ name = "…", field = value }` that
//! overrides fields of the database entry. `overrides = "rig-calibrated.toml"` (relative to the rig
//! file) merges a calibration over the picks (`overrides`: what `design identify` writes). A
//! top-level `[io]` table (the Comedi channel map, read by
//! `rtd`) is accepted and ignored; every other unknown key is an error.

mod components;
mod db;
mod overrides;
mod raw;
mod safety;
mod validate;

pub use components::{Beam, Dac, Hub, Motor, Payload, Sensor};
pub use db::{Kind, ParamDb};
pub use safety::{Envelope, Safety, measurable};

use crate::ModelError;
use std::path::{Path, PathBuf};

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.81;

/// How the rig is mounted: in the horizontal plane (no gravity in the model) or the vertical plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mounting {
    Horizontal,
    Vertical,
}

/// The beam discretisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BeamModel {
    /// Assumed modes: the clamped-free eigenmodes of each link with its tip body (`modes_per_link` of them).
    Modal,
    /// Cubic Hermite finite elements (nodal deflection and slope), `elements` per link.
    Fem { elements: usize },
}

/// Actuator model order (§19.4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActuatorOrder {
    /// Eq. 19.1 with the rotor's reflected inertia N²J_m on the joint.
    Second,
    /// The fast part neglected: k1 u + k2 T_b + k3 θ̇_b = 0 (rotor inertia dropped, same torque law).
    First,
}

/// The kinematics of the bent link (docs/model.md, "Arm dynamics").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kinematics {
    /// The link does not stretch: a point at arc length ξ sits at ξ − ½qᵀG(ξ)q along the link
    /// (axial foreshortening), with the quartic bending energy and the elbow torque's direction
    /// that follow. Gravity and rotation stiffen or soften the links as they should.
    SecondOrder,
    /// The seed's assumed-modes kinematics: a point sits at ξ along the link whatever its
    /// deflection (no foreshortening). Wrong under gravity (it moves the hanging mode the wrong way); kept for the seed's
    /// equations and for a rig whose payload estimator was designed on it.
    FirstOrder,
}

/// The tuneable granularity of the model, as the lab's block library had it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fidelity {
    /// 1..=5 (modal basis size; for FEM the number of link frequencies reported).
    pub modes_per_link: usize,
    pub beam: BeamModel,
    pub actuator: ActuatorOrder,
    /// Coulomb friction and stiction on or off (viscous friction is always part of eq. 19.1).
    pub friction: bool,
    /// Smoothing velocity v_s of the Coulomb sign, rad/s at the joint: sign(v) ≈ tanh(v/v_s).
    pub friction_smoothing: f64,
    pub kinematics: Kinematics,
}

/// One joint: hub, motor with tacho loop and gear, its pot and tacho, the DAC that drives it.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub hub: Hub,
    pub motor: Motor,
    pub pot: Sensor,
    pub tacho: Sensor,
    pub dac: Dac,
    /// Allowed joint angle [lo, hi], rad.
    pub range: [f64; 2],
}

/// A strain gauge on a link.
#[derive(Debug, Clone, PartialEq)]
pub struct StrainGauge {
    pub sensor: Sensor,
    /// Distance from the clamp, m (0 < position ≤ L).
    pub position: f64,
    /// What the gauge reads per µstrain of the surface (1 as catalogued; `design identify`
    /// measures it): part of the measurement model C_m.
    pub scale: f64,
    /// What it reads at zero strain, µstrain (0 as catalogued). The simulated rig reads it; the
    /// design model does not (the lab calibrates it out in rtd's `[io]` offset).
    pub offset: f64,
}

/// One flexible link and its strain gauges.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub beam: Beam,
    pub strain_gauges: Vec<StrainGauge>,
}

/// A validated rig: everything the model needs, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    pub name: String,
    /// The rig file it came from.
    pub file: PathBuf,
    pub mounting: Mounting,
    pub fidelity: Fidelity,
    /// Nominal payload, kg.
    pub payload: f64,
    /// Largest payload the rig is designed for, kg.
    pub payload_max: f64,
    /// FNV-1a 64 of the rig text and the database text, hex.
    pub digest: String,
    /// The lab-owned `[safety]` section (defaults where absent).
    pub safety: Safety,
    pub joints: Vec<Joint>,
    pub links: Vec<Link>,
}

impl Rig {
    /// Number of joints (1 or 2); equals the number of links.
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }
    /// The same rig with `n` modes per link (clamped to 1..=5).
    pub fn with_modes(&self, n: usize) -> Rig {
        let mut r = self.clone();
        r.fidelity.modes_per_link = n.clamp(1, 5);
        r
    }
    /// The same rig with other kinematics of the bent link.
    pub fn with_kinematics(&self, k: Kinematics) -> Rig {
        let mut r = self.clone();
        r.fidelity.kinematics = k;
        r
    }
    /// The same rig with Coulomb friction and stiction on or off.
    pub fn with_friction(&self, on: bool) -> Rig {
        let mut r = self.clone();
        r.fidelity.friction = on;
        r
    }
    /// The same rig with another beam model.
    pub fn with_beam(&self, beam: BeamModel) -> Rig {
        let mut r = self.clone();
        r.fidelity.beam = beam;
        r
    }
    /// The same rig with another nominal payload (kg; not range-checked here).
    pub fn with_payload(&self, kg: f64) -> Rig {
        let mut r = self.clone();
        r.payload = kg;
        r
    }
    /// Gravitational acceleration acting in the plane of motion: 0 horizontal, [`GRAVITY`] vertical.
    pub fn gravity(&self) -> f64 {
        match self.mounting {
            Mounting::Horizontal => 0.0,
            Mounting::Vertical => GRAVITY,
        }
    }
}

/// Read a rig file and the parameter database it names (relative to the rig file), apply the
/// overrides and validate.
pub fn load_rig(path: &Path) -> Result<Rig, ModelError> {
    let text = crate::files::read_bounded_string(path, crate::files::MAX_CONFIG_BYTES, "rig file")?;
    let mut raw = validate::parse_raw(&text, path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let db = ParamDb::load(&dir.join(&raw.params))?;
    // The overrides are part of what the rig is: their text enters the digest.
    let text = match raw.overrides.clone() {
        Some(o) => format!("{text}\n{}", overrides::apply(&mut raw, &dir.join(o))?),
        None => text,
    };
    validate::build(raw, &text, path, &db)
}

/// Parse and validate a rig from its text against an already loaded database (`origin` names the
/// rig in messages; its `params` key is not followed, and a rig with `overrides` is refused:
/// [`load_rig`] reads them).
pub fn parse_rig(text: &str, origin: &Path, db: &ParamDb) -> Result<Rig, ModelError> {
    let raw = validate::parse_raw(text, origin)?;
    if let Some(o) = &raw.overrides {
        return Err(ModelError::field(
            origin,
            "overrides",
            format!("{o:?}"),
            "no overrides file in a rig parsed from text (load the rig file to include it)",
        ));
    }
    validate::build(raw, text, origin, db)
}

/// FNV-1a, 64 bit: a stable digest for configs (not cryptographic).
pub fn fnv1a64(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for &b in *p {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        h ^= 0xff;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Rig {
    /// The digest of a rig's physics: mounting, fidelity, nominal payload and every component of
    /// joints and links, but not the envelope (joint ranges, `[safety]`, payload_max), the `[io]`
    /// map, names or comments. A controller is designed for this; the lab may narrow the envelope
    /// or re-wire the card without invalidating it. (Debug text of f64 is the shortest round-trip
    /// form, so equal digests mean bit-equal numbers.)
    pub fn physics_digest(&self) -> String {
        let rig = self;
        let joints: Vec<_> = rig
            .joints
            .iter()
            .map(|j| (&j.hub, &j.motor, &j.pot, &j.tacho, &j.dac))
            .collect();
        let text = format!(
            "{:?}|{:?}|{:?}|{:?}|{:?}",
            rig.mounting, rig.fidelity, rig.payload, joints, rig.links
        );
        format!("{:016x}", fnv1a64(&[text.as_bytes()]))
    }
}
