//! The parameter database: components by kind and name (`configs/params.toml`).

use super::components::*;
use crate::ModelError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

type Tables = BTreeMap<String, toml::Table>;

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDb {
    #[serde(default)]
    motors: Tables,
    #[serde(default)]
    beams: Tables,
    #[serde(default)]
    hubs: Tables,
    #[serde(default)]
    pots: Tables,
    #[serde(default)]
    tachos: Tables,
    #[serde(default)]
    strain_gauges: Tables,
    #[serde(default)]
    dacs: Tables,
    #[serde(default)]
    payloads: Tables,
}

/// The parsed parameter database. Components stay untyped TOML tables until a rig picks one, so that the
/// rig's overrides are merged before the typed (unknown-key-rejecting) read.
#[derive(Debug, Clone)]
pub struct ParamDb {
    /// Where the database was read from (used in messages).
    pub file: PathBuf,
    /// The text it was parsed from (part of the rig digest).
    pub text: String,
    raw: RawDb,
}

/// The kinds of component the database holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Motor,
    Beam,
    Hub,
    Pot,
    Tacho,
    StrainGauge,
    Dac,
    Payload,
}

impl Kind {
    /// The database table that holds this kind.
    pub fn table(self) -> &'static str {
        match self {
            Kind::Motor => "motors",
            Kind::Beam => "beams",
            Kind::Hub => "hubs",
            Kind::Pot => "pots",
            Kind::Tacho => "tachos",
            Kind::StrainGauge => "strain_gauges",
            Kind::Dac => "dacs",
            Kind::Payload => "payloads",
        }
    }
}

impl ParamDb {
    /// Parse a database from its text; `file` names it in messages.
    pub fn parse(text: &str, file: &Path) -> Result<ParamDb, ModelError> {
        let raw: RawDb = toml::from_str(text).map_err(|e| ModelError::Syntax {
            file: file.to_path_buf(),
            message: crate::files::toml_error(&e, text),
        })?;
        Ok(ParamDb {
            file: file.to_path_buf(),
            text: text.to_string(),
            raw,
        })
    }

    /// Read and parse a database file.
    pub fn load(file: &Path) -> Result<ParamDb, ModelError> {
        let text = crate::files::read_bounded_string(
            file,
            crate::files::MAX_CONFIG_BYTES,
            "parameter database",
        )?;
        ParamDb::parse(&text, file)
    }

    fn tables(&self, kind: Kind) -> &Tables {
        let r = &self.raw;
        match kind {
            Kind::Motor => &r.motors,
            Kind::Beam => &r.beams,
            Kind::Hub => &r.hubs,
            Kind::Pot => &r.pots,
            Kind::Tacho => &r.tachos,
            Kind::StrainGauge => &r.strain_gauges,
            Kind::Dac => &r.dacs,
            Kind::Payload => &r.payloads,
        }
    }

    /// Resolve a rig's reference to a component: either `"name"` or `{ name = "…", field = override, … }`.
    /// `field` is the rig field holding the reference, `rig` the rig file (both for messages).
    pub fn resolve<T: for<'de> Deserialize<'de>>(
        &self,
        kind: Kind,
        reference: &toml::Value,
        field: &str,
        rig: &Path,
    ) -> Result<(String, T), ModelError> {
        let (name, overrides) = match reference {
            toml::Value::String(s) => (s.clone(), toml::Table::new()),
            toml::Value::Table(t) => {
                let mut t = t.clone();
                match t.remove("name") {
                    Some(toml::Value::String(s)) => (s, t),
                    Some(other) => {
                        return Err(ModelError::field(
                            rig,
                            format!("{field}.name"),
                            other,
                            "a component name (string)",
                        ));
                    }
                    None => {
                        return Err(ModelError::field(
                            rig,
                            format!("{field}.name"),
                            "(missing)",
                            format!(
                                "the name of a component in `{}` of {}",
                                kind.table(),
                                self.file.display()
                            ),
                        ));
                    }
                }
            }
            other => {
                return Err(ModelError::field(
                    rig,
                    field,
                    other,
                    "a component name or a table { name = \"…\", <overrides> }",
                ));
            }
        };
        let tables = self.tables(kind);
        let Some(base) = tables.get(&name) else {
            let known: Vec<&str> = tables.keys().map(String::as_str).collect();
            let known = if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            };
            let kind = kind.table().trim_end_matches('s').replace('_', " ");
            return Err(ModelError::UnknownComponent {
                file: rig.to_path_buf(),
                field: field.to_string(),
                name,
                detail: format!(
                    "no {kind} of that name in {} (known: {known})",
                    self.file.display()
                ),
            });
        };
        let mut merged = base.clone();
        for (k, v) in overrides {
            merged.insert(k, v);
        }
        let value: T = toml::Value::Table(merged)
            .try_into()
            .map_err(|e: toml::de::Error| {
                let msg = e.message().to_string();
                let value = if msg.contains("missing field") {
                    "(missing)".to_string()
                } else {
                    "(see message)".to_string()
                };
                ModelError::Field {
                    file: self.file.clone(),
                    field: format!(
                        "{}.{} (picked by `{field}` in {})",
                        kind.table(),
                        name,
                        rig.display()
                    ),
                    value,
                    expected: format!(
                        "a valid {} entry ({msg})",
                        kind.table().trim_end_matches('s').replace('_', " ")
                    ),
                }
            })?;
        Ok((name, value))
    }

    /// Convenience: resolve a motor.
    pub fn motor(
        &self,
        r: &toml::Value,
        field: &str,
        rig: &Path,
    ) -> Result<(String, Motor), ModelError> {
        self.resolve(Kind::Motor, r, field, rig)
    }
}
