//! Stage two of reading a rig: resolve the components and check every value.

use super::raw::*;
use super::*;

pub(super) fn parse_raw(text: &str, file: &Path) -> Result<RawRig, ModelError> {
    // Without the source line the parser would quote: the file may not be a rig at all.
    toml::from_str(text).map_err(|e| ModelError::Syntax {
        file: file.to_path_buf(),
        message: crate::files::toml_error(&e, text),
    })
}

/// A value check: `ok` or an error naming file, field and value.
fn check(
    ok: bool,
    file: &Path,
    field: &str,
    value: impl std::fmt::Display,
    expected: &str,
) -> Result<(), ModelError> {
    if ok {
        Ok(())
    } else {
        Err(ModelError::field(file, field, value, expected))
    }
}

fn positive(file: &Path, field: &str, v: f64) -> Result<(), ModelError> {
    check(
        v.is_finite() && v > 0.0,
        file,
        field,
        v,
        "a finite number > 0",
    )
}

fn non_negative(file: &Path, field: &str, v: f64) -> Result<(), ModelError> {
    check(
        v.is_finite() && v >= 0.0,
        file,
        field,
        v,
        "a finite number ≥ 0",
    )
}

fn range(file: &Path, field: &str, r: [f64; 2]) -> Result<(), ModelError> {
    check(
        r[0].is_finite() && r[1].is_finite() && r[0] < r[1],
        file,
        field,
        format!("[{}, {}]", r[0], r[1]),
        "[lo, hi] with lo < hi",
    )
}

fn motor(m: &Motor, f: &Path, at: &str) -> Result<(), ModelError> {
    for (k, v) in [
        ("inertia", m.inertia),
        ("torque_constant", m.torque_constant),
        ("resistance", m.resistance),
        ("gear_ratio", m.gear_ratio),
        ("amplifier_gain", m.amplifier_gain),
    ] {
        positive(f, &format!("{at}.{k}"), v)?;
    }
    for (k, v) in [
        ("viscous", m.viscous),
        ("back_emf", m.back_emf),
        ("tacho_gain", m.tacho_gain),
        ("coulomb", m.coulomb),
        ("mass", m.mass),
        ("housing_inertia", m.housing_inertia),
    ] {
        non_negative(f, &format!("{at}.{k}"), v)?;
    }
    check(
        m.stiction.is_finite() && m.stiction >= m.coulomb,
        f,
        &format!("{at}.stiction"),
        m.stiction,
        "a finite number ≥ coulomb",
    )?;
    // inf (TOML `inf`, or the field left out) means no limit.
    for (k, v) in [
        ("supply_voltage", m.supply_voltage),
        ("current_limit", m.current_limit),
        ("continuous_current", m.continuous_current),
    ] {
        check(
            v > 0.0,
            f,
            &format!("{at}.{k}"),
            v,
            "a number > 0 (inf or left out: no limit)",
        )?;
    }
    check(
        m.gear_efficiency > 0.0 && m.gear_efficiency <= 1.0,
        f,
        &format!("{at}.gear_efficiency"),
        m.gear_efficiency,
        "an efficiency 0 < η ≤ 1",
    )?;
    non_negative(f, &format!("{at}.inductance"), m.inductance)
}

fn beam(b: &Beam, f: &Path, at: &str) -> Result<(), ModelError> {
    for (k, v) in [
        ("youngs_modulus", b.youngs_modulus),
        ("density", b.density),
        ("thickness", b.thickness),
        ("height", b.height),
        ("length", b.length),
    ] {
        positive(f, &format!("{at}.{k}"), v)?;
    }
    check(
        !b.damping.is_empty(),
        f,
        &format!("{at}.damping"),
        "[]",
        "at least one damping ratio",
    )?;
    for (i, z) in b.damping.iter().enumerate() {
        check(
            z.is_finite() && (0.0..1.0).contains(z),
            f,
            &format!("{at}.damping[{i}]"),
            z,
            "a damping ratio 0 ≤ ζ < 1",
        )?;
    }
    Ok(())
}

fn sensor(s: &Sensor, f: &Path, at: &str) -> Result<(), ModelError> {
    check(
        s.gain.is_finite() && s.gain != 0.0,
        f,
        &format!("{at}.gain"),
        s.gain,
        "a finite non-zero gain",
    )?;
    non_negative(f, &format!("{at}.noise_std"), s.noise_std)?;
    check(
        (1..=24).contains(&s.adc_bits),
        f,
        &format!("{at}.adc_bits"),
        s.adc_bits,
        "1 to 24 bits",
    )?;
    range(f, &format!("{at}.adc_range"), s.adc_range)
}

fn dac(d: &Dac, f: &Path, at: &str) -> Result<(), ModelError> {
    check(
        (1..=24).contains(&d.bits),
        f,
        &format!("{at}.bits"),
        d.bits,
        "1 to 24 bits",
    )?;
    range(f, &format!("{at}.range"), d.range)
}

fn fidelity(r: &RawFidelity, f: &Path) -> Result<Fidelity, ModelError> {
    check(
        (1..=5).contains(&r.modes_per_link),
        f,
        "fidelity.modes_per_link",
        r.modes_per_link,
        "1 to 5 modes per link",
    )?;
    let beam = match r.beam.as_str() {
        "modal" => BeamModel::Modal,
        "fem" => {
            let e = r.elements.ok_or_else(|| {
                ModelError::field(
                    f,
                    "fidelity.elements",
                    "(missing)",
                    "the number of elements (1 to 40) when beam = \"fem\"",
                )
            })?;
            check(
                (1..=40).contains(&e),
                f,
                "fidelity.elements",
                e,
                "1 to 40 elements",
            )?;
            BeamModel::Fem {
                elements: e as usize,
            }
        }
        other => {
            return Err(ModelError::field(
                f,
                "fidelity.beam",
                format!("\"{other}\""),
                "\"modal\" or \"fem\"",
            ));
        }
    };
    let actuator = match r.actuator.as_str() {
        "second" => ActuatorOrder::Second,
        "first" => ActuatorOrder::First,
        other => {
            return Err(ModelError::field(
                f,
                "fidelity.actuator",
                format!("\"{other}\""),
                "\"second\" (eq. 19.1) or \"first\"",
            ));
        }
    };
    let vs = r.friction_smoothing.unwrap_or(0.02);
    positive(f, "fidelity.friction_smoothing", vs)?;
    let kinematics = match r.kinematics.as_deref().unwrap_or("second-order") {
        "second-order" => Kinematics::SecondOrder,
        "first-order" => Kinematics::FirstOrder,
        other => {
            return Err(ModelError::field(
                f,
                "fidelity.kinematics",
                format!("\"{other}\""),
                "\"second-order\" (foreshortening) or \"first-order\" (the seed's assumed modes)",
            ));
        }
    };
    Ok(Fidelity {
        kinematics,
        modes_per_link: r.modes_per_link as usize,
        beam,
        actuator,
        friction: r.friction,
        friction_smoothing: vs,
    })
}

pub(super) fn build(raw: RawRig, text: &str, file: &Path, db: &ParamDb) -> Result<Rig, ModelError> {
    let f = file;
    let mounting = match raw.mounting.as_str() {
        "horizontal" => Mounting::Horizontal,
        "vertical" => Mounting::Vertical,
        other => {
            return Err(ModelError::field(
                f,
                "mounting",
                format!("\"{other}\""),
                "\"horizontal\" or \"vertical\"",
            ));
        }
    };
    let fidelity = fidelity(&raw.fidelity, f)?;
    let n = raw.links.len();
    check(n == 1 || n == 2, f, "links", n, "1 or 2 links")?;
    check(
        raw.joints.len() == n,
        f,
        "joints",
        raw.joints.len(),
        &format!("one joint per link ({n})"),
    )?;

    let mut joints = Vec::with_capacity(n);
    for (i, j) in raw.joints.iter().enumerate() {
        let at = |k: &str| format!("joints[{i}].{k}");
        let (_, hub): (_, Hub) = db.resolve(Kind::Hub, &j.hub, &at("hub"), f)?;
        non_negative(f, &at("hub.inertia"), hub.inertia)?;
        let (_, m): (_, Motor) = db.resolve(Kind::Motor, &j.motor, &at("motor"), f)?;
        motor(&m, f, &at("motor"))?;
        let (_, pot): (_, Sensor) = db.resolve(Kind::Pot, &j.pot, &at("pot"), f)?;
        sensor(&pot, f, &at("pot"))?;
        let (_, tacho): (_, Sensor) = db.resolve(Kind::Tacho, &j.tacho, &at("tacho"), f)?;
        sensor(&tacho, f, &at("tacho"))?;
        let (_, d): (_, Dac) = db.resolve(Kind::Dac, &j.dac, &at("dac"), f)?;
        dac(&d, f, &at("dac"))?;
        range(f, &at("range"), j.range)?;
        check(
            j.range[0] <= 0.0 && j.range[1] >= 0.0,
            f,
            &at("range"),
            format!("[{}, {}]", j.range[0], j.range[1]),
            "a range that contains 0 (the start position)",
        )?;
        // Beyond its measurable range a pot saturates and reads a wrong angle inside the range:
        // the fault limits must lie strictly inside what the pot can see.
        let (seen_lo, seen_hi) = super::safety::measurable(pot.adc_range, pot.gain);
        check(
            seen_lo < j.range[0] && j.range[1] < seen_hi,
            f,
            &at("range"),
            format!("[{}, {}]", j.range[0], j.range[1]),
            &format!(
                "a range strictly inside what the pot measures, [{seen_lo:.4}, {seen_hi:.4}] rad"
            ),
        )?;
        check(
            d.range[0] <= 0.0 && d.range[1] >= 0.0,
            f,
            &at("dac.range"),
            format!("[{}, {}]", d.range[0], d.range[1]),
            "a DAC range that contains 0 V (the safe output)",
        )?;
        joints.push(Joint {
            hub,
            motor: m,
            pot,
            tacho,
            dac: d,
            range: j.range,
        });
    }

    let mut links = Vec::with_capacity(n);
    for (i, l) in raw.links.iter().enumerate() {
        let at = |k: &str| format!("links[{i}].{k}");
        let (_, b): (_, Beam) = db.resolve(Kind::Beam, &l.beam, &at("beam"), f)?;
        beam(&b, f, &at("beam"))?;
        let mut gauges = Vec::new();
        for (g, raw_g) in l.strain_gauges.iter().enumerate() {
            let at_g = at(&format!("strain_gauges[{g}]"));
            let (_, s): (_, Sensor) = db.resolve(
                Kind::StrainGauge,
                &raw_g.sensor,
                &format!("{at_g}.sensor"),
                f,
            )?;
            sensor(&s, f, &format!("{at_g}.sensor"))?;
            let p = raw_g.position;
            check(
                p.is_finite() && p > 0.0 && p <= b.length,
                f,
                &format!("{at_g}.position"),
                p,
                &format!("a distance from the clamp in (0, L = {}] m", b.length),
            )?;
            let scale = raw_g.scale.unwrap_or(1.0);
            check(
                scale.is_finite() && scale > 0.0,
                f,
                &format!("{at_g}.scale"),
                scale,
                "a reading per µstrain > 0 (1 as catalogued)",
            )?;
            let offset = raw_g.offset.unwrap_or(0.0);
            check(
                offset.is_finite(),
                f,
                &format!("{at_g}.offset"),
                offset,
                "a finite reading at zero strain, µstrain",
            )?;
            gauges.push(StrainGauge {
                sensor: s,
                position: p,
                scale,
                offset,
            });
        }
        links.push(Link {
            beam: b,
            strain_gauges: gauges,
        });
    }

    let (_, p): (_, Payload) =
        db.resolve(Kind::Payload, &raw.payload.nominal, "payload.nominal", f)?;
    non_negative(f, "payload.nominal.mass", p.mass)?;
    non_negative(f, "payload.max", raw.payload.max)?;
    check(
        p.mass <= raw.payload.max,
        f,
        "payload.nominal.mass",
        p.mass,
        &format!("a mass ≤ payload.max = {} kg", raw.payload.max),
    )?;
    check(
        !raw.name.trim().is_empty(),
        f,
        "name",
        "\"\"",
        "a non-empty rig name",
    )?;

    let safety = super::safety::build(raw.safety.as_ref(), &joints, f)?;
    let digest = format!("{:016x}", fnv1a64(&[text.as_bytes(), db.text.as_bytes()]));
    Ok(Rig {
        name: raw.name,
        file: file.to_path_buf(),
        mounting,
        fidelity,
        payload: p.mass,
        payload_max: raw.payload.max,
        digest,
        safety,
        joints,
        links,
    })
}
