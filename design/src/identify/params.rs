//! The physical parameters a fit can move, read from and written into a [`Rig`], and the
//! overrides file that carries them ([`model::config`]'s `overrides = "…"`).
//!
//! Positive parameters are fitted as θ = ln(p/p₀) (relative steps, no sign change, the
//! confidence interval in per cent); a gauge's offset, which may be zero or negative, as itself
//! in µstrain.

use model::Rig;

/// One fitted parameter of joint, link or gauge index as in the rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// k_tg of the tacho loop: with k_p it sets the loop's DC gain ≈ 1/(N·k_tg).
    TachoGain(usize),
    /// k_p of the tacho loop: with the inertia it sets the loop's time constant.
    AmplifierGain(usize),
    /// Viscous friction f of the motor shaft (N·m·s/rad).
    Viscous(usize),
    /// Coulomb friction (stiction moved in proportion).
    Coulomb(usize),
    /// The hub's inertia about the joint (kg·m²).
    HubInertia(usize),
    /// Young's modulus of the link: its modal frequencies scale with √E.
    YoungsModulus(usize),
    /// Modal damping ratio ζ of mode `.1` of link `.0`.
    Damping(usize, usize),
    /// Reading per µstrain of gauge `.1` of link `.0`.
    GaugeScale(usize, usize),
    /// Reading at zero strain of gauge `.1` of link `.0`, µstrain.
    GaugeOffset(usize, usize),
    /// The payload at the tip, kg.
    Payload,
}

impl Param {
    /// Its path in the rig (and the overrides file), e.g. `joints[0].motor.tacho_gain`.
    pub fn name(self) -> String {
        match self {
            Param::TachoGain(j) => format!("joints[{j}].motor.tacho_gain"),
            Param::AmplifierGain(j) => format!("joints[{j}].motor.amplifier_gain"),
            Param::Viscous(j) => format!("joints[{j}].motor.viscous"),
            Param::Coulomb(j) => format!("joints[{j}].motor.coulomb"),
            Param::HubInertia(j) => format!("joints[{j}].hub.inertia"),
            Param::YoungsModulus(l) => format!("links[{l}].beam.youngs_modulus"),
            Param::Damping(l, i) => format!("links[{l}].beam.damping[{i}]"),
            Param::GaugeScale(l, g) => format!("links[{l}].strain_gauges[{g}].scale"),
            Param::GaugeOffset(l, g) => format!("links[{l}].strain_gauges[{g}].offset"),
            Param::Payload => "payload.mass".into(),
        }
    }

    /// Whether it is fitted in ln (positive quantities) rather than as itself.
    pub fn logarithmic(self) -> bool {
        !matches!(self, Param::GaugeOffset(..))
    }

    /// Its value in `rig`.
    pub fn get(self, rig: &Rig) -> f64 {
        match self {
            Param::TachoGain(j) => rig.joints[j].motor.tacho_gain,
            Param::AmplifierGain(j) => rig.joints[j].motor.amplifier_gain,
            Param::Viscous(j) => rig.joints[j].motor.viscous,
            Param::Coulomb(j) => rig.joints[j].motor.coulomb,
            Param::HubInertia(j) => rig.joints[j].hub.inertia,
            Param::YoungsModulus(l) => rig.links[l].beam.youngs_modulus,
            Param::Damping(l, i) => rig.links[l].beam.zeta(i),
            Param::GaugeScale(l, g) => rig.links[l].strain_gauges[g].scale,
            Param::GaugeOffset(l, g) => rig.links[l].strain_gauges[g].offset,
            Param::Payload => rig.payload,
        }
    }

    /// Set it in `rig` (a damping list shorter than the mode is padded with its last value;
    /// Coulomb friction moves stiction by the same factor, keeping their ratio).
    pub fn set(self, rig: &mut Rig, v: f64) {
        match self {
            Param::TachoGain(j) => rig.joints[j].motor.tacho_gain = v,
            Param::AmplifierGain(j) => rig.joints[j].motor.amplifier_gain = v,
            Param::Viscous(j) => rig.joints[j].motor.viscous = v,
            Param::Coulomb(j) => {
                let m = &mut rig.joints[j].motor;
                let ratio = if m.coulomb > 0.0 {
                    m.stiction / m.coulomb
                } else {
                    1.0
                };
                m.coulomb = v;
                m.stiction = v * ratio;
            }
            Param::HubInertia(j) => rig.joints[j].hub.inertia = v,
            Param::YoungsModulus(l) => rig.links[l].beam.youngs_modulus = v,
            Param::Damping(l, i) => {
                let d = &mut rig.links[l].beam.damping;
                let last = d.last().copied().unwrap_or(0.0);
                while d.len() <= i {
                    d.push(last);
                }
                d[i] = v;
            }
            Param::GaugeScale(l, g) => rig.links[l].strain_gauges[g].scale = v,
            Param::GaugeOffset(l, g) => rig.links[l].strain_gauges[g].offset = v,
            Param::Payload => rig.payload = v,
        }
    }

    /// The fit coordinate θ of value `v` about the start value `v0`.
    pub fn to_theta(self, v: f64, v0: f64) -> f64 {
        if self.logarithmic() {
            (v / v0).ln()
        } else {
            v - v0
        }
    }

    /// The value of fit coordinate θ about the start value `v0`.
    pub fn from_theta(self, theta: f64, v0: f64) -> f64 {
        if self.logarithmic() {
            v0 * theta.exp()
        } else {
            v0 + theta
        }
    }
}

/// The default parameter set of a rig: per joint the tacho loop's k_tg and k_p, viscous and
/// Coulomb friction (when the rig's friction is on) and the hub inertia; per link E and the
/// damping of its first `damped_modes` modes, every gauge's scale and offset; the payload.
pub fn default_set(rig: &Rig, damped_modes: usize) -> Vec<Param> {
    let mut v = Vec::new();
    for j in 0..rig.n_joints() {
        v.extend([
            Param::TachoGain(j),
            Param::AmplifierGain(j),
            Param::Viscous(j),
        ]);
        if rig.fidelity.friction {
            v.push(Param::Coulomb(j));
        }
        v.push(Param::HubInertia(j));
    }
    for (l, link) in rig.links.iter().enumerate() {
        v.push(Param::YoungsModulus(l));
        let modes = damped_modes.min(rig.fidelity.modes_per_link);
        v.extend((0..modes).map(|i| Param::Damping(l, i)));
        for g in 0..link.strain_gauges.len() {
            v.extend([Param::GaugeScale(l, g), Param::GaugeOffset(l, g)]);
        }
    }
    v.push(Param::Payload);
    v
}

/// Parse a parameter by its [`Param::name`] against `rig` (`--fit` lists).
pub fn parse(name: &str, rig: &Rig, damped_modes: usize) -> Option<Param> {
    let mut all = default_set(&rig.with_friction(true), damped_modes.max(5));
    all.sort_by_key(|p| p.name());
    all.into_iter().find(|p| p.name() == name.trim())
}

/// The overrides file of `values` (one per parameter of `params`), with a comment header.
pub fn overrides_toml(rig: &Rig, params: &[Param], values: &[f64], header: &str) -> String {
    use toml::{Table, Value};
    let mut joints: Vec<(Table, Table)> = vec![(Table::new(), Table::new()); rig.n_joints()];
    let mut beams: Vec<Table> = vec![Table::new(); rig.links.len()];
    let mut gauges: Vec<Vec<Table>> = rig
        .links
        .iter()
        .map(|l| vec![Table::new(); l.strain_gauges.len()])
        .collect();
    let mut fitted = rig.clone();
    for (p, &v) in params.iter().zip(values) {
        p.set(&mut fitted, v);
    }
    let mut payload = None;
    for p in params {
        let f = Value::Float;
        match *p {
            Param::TachoGain(j)
            | Param::AmplifierGain(j)
            | Param::Viscous(j)
            | Param::Coulomb(j) => {
                let m = &fitted.joints[j].motor;
                let t = &mut joints[j].0;
                let key = p.name().rsplit('.').next().unwrap_or_default().to_string();
                t.insert(key, f(p.get(&fitted)));
                if matches!(p, Param::Coulomb(_)) {
                    t.insert("stiction".into(), f(m.stiction));
                }
            }
            Param::HubInertia(j) => {
                joints[j].1.insert("inertia".into(), f(p.get(&fitted)));
            }
            Param::YoungsModulus(l) => {
                beams[l].insert("youngs_modulus".into(), f(p.get(&fitted)));
            }
            Param::Damping(l, _) => {
                let d = fitted.links[l].beam.damping.iter().map(|&z| f(z)).collect();
                beams[l].insert("damping".into(), Value::Array(d));
            }
            Param::GaugeScale(l, g) => {
                gauges[l][g].insert("scale".into(), f(p.get(&fitted)));
            }
            Param::GaugeOffset(l, g) => {
                gauges[l][g].insert("offset".into(), f(p.get(&fitted)));
            }
            Param::Payload => payload = Some(fitted.payload),
        }
    }
    let mut doc = Table::new();
    let joints: Vec<Value> = joints
        .into_iter()
        .map(|(motor, hub)| {
            let mut t = Table::new();
            if !motor.is_empty() {
                t.insert("motor".into(), Value::Table(motor));
            }
            if !hub.is_empty() {
                t.insert("hub".into(), Value::Table(hub));
            }
            Value::Table(t)
        })
        .collect();
    doc.insert("joints".into(), Value::Array(joints));
    let links: Vec<Value> = beams
        .into_iter()
        .zip(gauges)
        .map(|(beam, g)| {
            let mut t = Table::new();
            if !beam.is_empty() {
                t.insert("beam".into(), Value::Table(beam));
            }
            if g.iter().any(|t| !t.is_empty()) {
                t.insert(
                    "strain_gauges".into(),
                    Value::Array(g.into_iter().map(Value::Table).collect()),
                );
            }
            Value::Table(t)
        })
        .collect();
    doc.insert("links".into(), Value::Array(links));
    if let Some(m) = payload {
        let mut t = Table::new();
        t.insert("mass".into(), Value::Float(m));
        doc.insert("payload".into(), Value::Table(t));
    }
    let body = toml::to_string(&doc).unwrap_or_default();
    let header: String = header.lines().map(|l| format!("# {l}\n")).collect();
    format!("{header}{body}")
}
