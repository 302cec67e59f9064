//! Typed components of the parameter database (`configs/params.toml`). Each mirrors one table of the
//! database; a rig may override any field of the component it picks.

use serde::Deserialize;

/// A DC motor with gear and tacho loop (§19.4.1). Motor-side quantities; the gear maps them to the joint.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motor {
    /// Rotor (plus gear input) inertia J_m, kg·m².
    pub inertia: f64,
    /// Viscous friction f of the motor shaft, N·m·s/rad.
    pub viscous: f64,
    /// Torque constant k_t, N·m/A.
    pub torque_constant: f64,
    /// Back-EMF constant k_e, V·s/rad.
    pub back_emf: f64,
    /// Armature resistance R_a, Ω.
    pub resistance: f64,
    /// Gear ratio N (θ_m = N θ_b).
    pub gear_ratio: f64,
    /// Tacho gain k_tg of the tacho loop, V·s/rad at the motor shaft.
    pub tacho_gain: f64,
    /// Amplifier gain k_p of the tacho loop (V_a = k_p (u − k_tg θ̇_m)).
    pub amplifier_gain: f64,
    /// Coulomb friction torque at the motor shaft, N·m.
    pub coulomb: f64,
    /// Breakaway (stiction) torque at the motor shaft, N·m (≥ coulomb).
    pub stiction: f64,
    /// Mass of motor and gear housing, kg (carried by link 1 when this is the elbow motor).
    pub mass: f64,
    /// Inertia of the housing about the motor axis, kg·m².
    pub housing_inertia: f64,
    /// Supply voltage of the amplifier, V: the armature voltage V_a is clipped to ±this.
    /// Default: unlimited (a database without it simulates as before the limits existed).
    #[serde(default = "unlimited")]
    pub supply_voltage: f64,
    /// The amplifier's current limit, A: the armature current is clipped to ±this. Default: unlimited.
    #[serde(default = "unlimited")]
    pub current_limit: f64,
    /// Continuous (thermal) current rating of the winding, A: a holding current above it is
    /// reported. Default: unrated (never reported).
    #[serde(default = "unlimited")]
    pub continuous_current: f64,
    /// Gear efficiency η in (0, 1]: the joint sees η N k_t i of the motor's torque. Default 1.
    #[serde(default = "one")]
    pub gear_efficiency: f64,
    /// Armature inductance L_a, H (electrical time constant L_a/R_a; not simulated yet). Default 0.
    #[serde(default)]
    pub inductance: f64,
}

fn unlimited() -> f64 {
    f64::INFINITY
}

fn one() -> f64 {
    1.0
}

/// A uniform aluminium (or other) link, clamped in its hub. Bending happens in the plane of motion:
/// `thickness` is the dimension in that plane (the seed's b), `height` the one across it (the seed's h),
/// so I = height·thickness³/12 (the seed's I = b³h/12).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Beam {
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Density ρ, kg/m³.
    pub density: f64,
    /// Dimension in the bending plane, m.
    pub thickness: f64,
    /// Dimension across the bending plane, m.
    pub height: f64,
    /// Free length L from the hub clamp to the tip, m.
    pub length: f64,
    /// Modal damping ratios ζ_i; the last one repeats for higher modes.
    pub damping: Vec<f64>,
}

impl Beam {
    /// Cross-section area a = thickness·height, m².
    pub fn area(&self) -> f64 {
        self.thickness * self.height
    }
    /// Second moment of area I = height·thickness³/12, m⁴.
    pub fn second_moment(&self) -> f64 {
        self.height * self.thickness.powi(3) / 12.0
    }
    /// Bending stiffness EI, N·m².
    pub fn ei(&self) -> f64 {
        self.youngs_modulus * self.second_moment()
    }
    /// Mass per length ρa, kg/m.
    pub fn rho_a(&self) -> f64 {
        self.density * self.area()
    }
    /// Link mass ρaL, kg.
    pub fn mass(&self) -> f64 {
        self.rho_a() * self.length
    }
    /// ζ of mode i (0-based); the last listed value repeats.
    pub fn zeta(&self, i: usize) -> f64 {
        self.damping
            .get(i)
            .or(self.damping.last())
            .copied()
            .unwrap_or(0.0)
    }
}

/// A hub (the rotating part that clamps a link), inertia about the joint axis.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hub {
    /// kg·m².
    pub inertia: f64,
}

/// A sensor channel: measured quantity q (in its unit) → voltage gain·q → ADC.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensor {
    /// Volts per unit of the measured quantity (V/rad, V per rad/s at the joint, V per µstrain).
    pub gain: f64,
    /// Standard deviation of the noise, in the measured quantity's unit.
    pub noise_std: f64,
    /// ADC resolution, bits.
    pub adc_bits: u32,
    /// ADC input range [lo, hi], V.
    pub adc_range: [f64; 2],
}

/// A DAC channel driving a motor's tacho-loop reference u.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dac {
    /// Resolution, bits.
    pub bits: u32,
    /// Output range [lo, hi], V.
    pub range: [f64; 2],
}

/// A payload (point mass at the tip of the last link).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// kg.
    pub mass: f64,
}
