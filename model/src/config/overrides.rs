//! A rig's overrides file: calibrated values (from `design identify`) that a rig file includes
//! with `overrides = "rig-calibrated.toml"` (relative to the rig file), merged over its picks
//! from the database before validation. The database is never edited: the catalogue stays the
//! catalogue, and the rig says which of its values were measured.
//!
//! ```toml
//! [[joints]]                                  # one table per joint, in order
//! motor = { tacho_gain = 0.0203, coulomb = 1.6e-3 }
//! hub = { inertia = 2.3e-3 }
//! [[links]]                                   # one per link
//! beam = { youngs_modulus = 6.6e10, damping = [0.012, 0.009, 0.006] }
//! strain_gauges = [{ scale = 1.04, offset = 2.1 }, { scale = 0.97 }]
//! [payload]
//! mass = 0.118
//! ```
//!
//! Every key of a component table is a field of that component (checked by the same typed read
//! as the database's); a component's `name` cannot be overridden (that would be another rig).

use super::raw::{RawGauge, RawRig};
use crate::ModelError;
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOverrides {
    #[serde(default)]
    joints: Vec<JointOverride>,
    #[serde(default)]
    links: Vec<LinkOverride>,
    payload: Option<PayloadOverride>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointOverride {
    hub: Option<toml::Table>,
    motor: Option<toml::Table>,
    pot: Option<toml::Table>,
    tacho: Option<toml::Table>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkOverride {
    beam: Option<toml::Table>,
    #[serde(default)]
    strain_gauges: Vec<GaugeOverride>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct GaugeOverride {
    scale: Option<f64>,
    offset: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PayloadOverride {
    mass: f64,
}

/// Merge `fields` over a pick (`"name"` or `{ name = …, … }`), refusing a new `name`.
fn merge(
    pick: &mut toml::Value,
    fields: &toml::Table,
    file: &Path,
    at: &str,
) -> Result<(), ModelError> {
    if fields.contains_key("name") {
        return Err(ModelError::field(
            file,
            format!("{at}.name"),
            "(set)",
            "no `name`: an overrides file changes fields of the rig's component, not which one",
        ));
    }
    let mut table = match pick {
        toml::Value::String(s) => {
            let mut t = toml::Table::new();
            t.insert("name".into(), toml::Value::String(s.clone()));
            t
        }
        toml::Value::Table(t) => t.clone(),
        // The rig's own validation names a malformed pick.
        _ => return Ok(()),
    };
    for (k, v) in fields {
        table.insert(k.clone(), v.clone());
    }
    *pick = toml::Value::Table(table);
    Ok(())
}

fn count(file: &Path, field: &str, have: usize, rig: usize, what: &str) -> Result<(), ModelError> {
    if have <= rig {
        Ok(())
    } else {
        Err(ModelError::field(
            file,
            field,
            have,
            format!("at most one entry per {what} of the rig ({rig})"),
        ))
    }
}

/// Read the overrides file `path` and merge it into `raw`; returns its text (for the digest).
pub(super) fn apply(raw: &mut RawRig, path: &Path) -> Result<String, ModelError> {
    let text =
        crate::files::read_bounded_string(path, crate::files::MAX_CONFIG_BYTES, "overrides file")?;
    let ov: RawOverrides = toml::from_str(&text).map_err(|e| ModelError::Syntax {
        file: path.to_path_buf(),
        message: crate::files::toml_error(&e, &text),
    })?;
    count(path, "joints", ov.joints.len(), raw.joints.len(), "joint")?;
    count(path, "links", ov.links.len(), raw.links.len(), "link")?;
    for (i, (j, o)) in raw.joints.iter_mut().zip(&ov.joints).enumerate() {
        for (name, pick, fields) in [
            ("hub", &mut j.hub, &o.hub),
            ("motor", &mut j.motor, &o.motor),
            ("pot", &mut j.pot, &o.pot),
            ("tacho", &mut j.tacho, &o.tacho),
        ] {
            if let Some(f) = fields {
                merge(pick, f, path, &format!("joints[{i}].{name}"))?;
            }
        }
    }
    for (i, (l, o)) in raw.links.iter_mut().zip(&ov.links).enumerate() {
        if let Some(f) = &o.beam {
            merge(&mut l.beam, f, path, &format!("links[{i}].beam"))?;
        }
        count(
            path,
            &format!("links[{i}].strain_gauges"),
            o.strain_gauges.len(),
            l.strain_gauges.len(),
            "strain gauge",
        )?;
        for (g, go) in l.strain_gauges.iter_mut().zip(&o.strain_gauges) {
            let g: &mut RawGauge = g;
            g.scale = go.scale.or(g.scale);
            g.offset = go.offset.or(g.offset);
        }
    }
    if let Some(p) = &ov.payload {
        let mut t = toml::Table::new();
        t.insert("mass".into(), toml::Value::Float(p.mass));
        merge(&mut raw.payload.nominal, &t, path, "payload")?;
    }
    Ok(text)
}
