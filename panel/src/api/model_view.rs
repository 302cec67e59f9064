//! The model section: which rigs and designs there are, the rig's components with their database
//! parameters (and the panel's overrides), its modes and mode shapes.

use super::{ApiError, ApiResult, bad, parsed};
use crate::work::Workspace;
use design::analysis::PlantArgs;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// The component references of a rig file: (path in the file, database table).
const JOINT_PARTS: [(&str, &str); 5] = [
    ("hub", "hubs"),
    ("motor", "motors"),
    ("pot", "pots"),
    ("tacho", "tachos"),
    ("dac", "dacs"),
];

pub fn configs(ws: &Workspace) -> ApiResult {
    let mut rigs = Vec::new();
    let mut designs = Vec::new();
    let entries = std::fs::read_dir(&ws.configs)
        .map_err(|e| bad(format!("{}: {e}", ws.configs.display())))?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with("rig") && name.ends_with(".toml") {
            rigs.push(name);
        } else if name.starts_with("design") && name.ends_with(".toml") {
            designs.push(name);
        }
    }
    rigs.sort();
    designs.sort();
    Ok(json!({ "rigs": rigs, "designs": designs, "daemon_rig": ws.daemon_rig }))
}

/// A config file by its bare name (no folders: the panel offers its config folder only).
pub fn config_file(ws: &Workspace, name: &str) -> Result<PathBuf, ApiError> {
    let ok = !name.is_empty()
        && name.ends_with(".toml")
        && !name.contains('/')
        && !name.contains('\\')
        && !name.starts_with('.');
    if !ok {
        return Err(bad(format!(
            "{name:?}: expected a file name of the config folder"
        )));
    }
    Ok(ws.configs.join(name))
}

/// The current rig file, or an error telling to choose one.
pub fn current_rig(ws: &Workspace) -> Result<PathBuf, ApiError> {
    ws.selection()
        .rig
        .ok_or_else(|| bad("choose a rig first (model section)"))
}

fn read_toml(path: &Path) -> Result<toml::Table, ApiError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    text.parse::<toml::Table>()
        .map_err(|e| bad(format!("{}: {e}", path.display())))
}

/// Every component reference of the rig file: (where, table, the reference value).
fn references(rig: &toml::Table) -> Vec<(String, &'static str, toml::Value)> {
    let mut refs = Vec::new();
    let arr = |k: &str| {
        rig.get(k)
            .and_then(|v| v.as_array())
            .cloned()
            .unwrap_or_default()
    };
    for (i, j) in arr("joints").iter().enumerate() {
        for (field, table) in JOINT_PARTS {
            if let Some(v) = j.get(field) {
                refs.push((format!("joints.{i}.{field}"), table, v.clone()));
            }
        }
    }
    for (i, l) in arr("links").iter().enumerate() {
        if let Some(v) = l.get("beam") {
            refs.push((format!("links.{i}.beam"), "beams", v.clone()));
        }
    }
    if let Some(v) = rig.get("payload").and_then(|p| p.get("nominal")) {
        refs.push(("payload.nominal".into(), "payloads", v.clone()));
    }
    refs
}

/// Each component with its database fields, the rig's overrides applied.
fn components(rig_path: &Path, rig: &toml::Table) -> Result<Vec<Value>, ApiError> {
    let params = rig
        .get("params")
        .and_then(|v| v.as_str())
        .unwrap_or("params.toml");
    let db_path = rig_path.parent().unwrap_or(Path::new(".")).join(params);
    let db = read_toml(&db_path)?;
    let mut out = Vec::new();
    for (at, table, reference) in references(rig) {
        let (name, overrides) = match &reference {
            toml::Value::String(s) => (s.clone(), toml::Table::new()),
            toml::Value::Table(t) => (
                t.get("name")
                    .and_then(|v| v.as_str())
                    .unwrap_or("")
                    .to_string(),
                t.iter()
                    .filter(|(k, _)| *k != "name")
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .collect(),
            ),
            _ => continue,
        };
        let mut fields = db
            .get(table)
            .and_then(|t| t.get(&name))
            .and_then(|v| v.as_table())
            .cloned()
            .unwrap_or_default();
        for (k, v) in &overrides {
            fields.insert(k.clone(), v.clone());
        }
        let numeric: serde_json::Map<String, Value> = fields
            .iter()
            .filter_map(|(k, v)| {
                v.as_float()
                    .or(v.as_integer().map(|i| i as f64))
                    .map(|x| (k.clone(), json!(x)))
            })
            .collect();
        out.push(json!({
            "at": at,
            "table": table,
            "name": name,
            "fields": numeric,
            "overridden": overrides.keys().collect::<Vec<_>>(),
        }));
    }
    Ok(out)
}

/// `POST /api/rig {rig, modes?, elements?, overrides: [{at, field, value}]}`: choose a rig and
/// its parameter overrides. With overrides the work folder's `rig.toml` is the config file with
/// those references turned into `{ name = …, field = value }` tables (the rig file's own override
/// syntax), loaded by `model::load_rig` like any rig file.
pub fn select_rig(ws: &Workspace, b: &Value) -> ApiResult {
    let name = b["rig"]
        .as_str()
        .ok_or_else(|| bad("rig: expected a config file name"))?;
    let base = config_file(ws, name)?;
    let overrides = b["overrides"].as_array().cloned().unwrap_or_default();
    let size = |k: &str| -> Result<Option<usize>, ApiError> {
        match &b[k] {
            Value::Null => Ok(None),
            v => v
                .as_u64()
                .map(|n| Some(n as usize))
                .ok_or_else(|| bad(format!("{k}: expected a whole number"))),
        }
    };
    let (modes, elements) = (size("modes")?, size("elements")?);
    let path = if overrides.is_empty() {
        base
    } else {
        let mut rig = read_toml(&base)?;
        let db = base.parent().unwrap_or(Path::new(".")).join(
            rig.get("params")
                .and_then(|v| v.as_str())
                .unwrap_or("params.toml"),
        );
        let db = std::fs::canonicalize(&db).map_err(|e| bad(format!("{}: {e}", db.display())))?;
        rig.insert(
            "params".into(),
            toml::Value::String(db.display().to_string()),
        );
        for o in &overrides {
            apply_override(&mut rig, o)?;
        }
        let out = ws.file("rig.toml");
        let text = toml::to_string(&rig).map_err(bad)?;
        std::fs::write(&out, text).map_err(|e| bad(format!("{}: {e}", out.display())))?;
        out
    };
    // The same loader and validation as every command's.
    model::load_rig(&path).map_err(bad)?;
    ws.update(|s| {
        s.rig = Some(path);
        s.modes = modes;
        s.elements = elements;
    });
    model(ws)
}

fn apply_override(rig: &mut toml::Table, o: &Value) -> Result<(), ApiError> {
    let at = o["at"]
        .as_str()
        .ok_or_else(|| bad("override: expected at"))?;
    let field = o["field"]
        .as_str()
        .ok_or_else(|| bad("override: expected field"))?;
    let value = o["value"]
        .as_f64()
        .ok_or_else(|| bad(format!("override {at}.{field}: expected a number")))?;
    if field == "name" {
        return Err(bad(format!(
            "override {at}.name: choose another component in the rig file"
        )));
    }
    let parts: Vec<&str> = at.split('.').collect();
    let slot: Option<&mut toml::Value> = match parts.as_slice() {
        [group @ ("joints" | "links"), i, key] => i.parse::<usize>().ok().and_then(|i| {
            rig.get_mut(*group)
                .and_then(|v| v.as_array_mut())
                .and_then(|a| a.get_mut(i))
                .and_then(|e| e.get_mut(*key))
        }),
        ["payload", "nominal"] => rig.get_mut("payload").and_then(|p| p.get_mut("nominal")),
        _ => None,
    };
    let slot = slot.ok_or_else(|| bad(format!("override: the rig has no component at {at}")))?;
    let mut table = match slot.clone() {
        toml::Value::String(name) => {
            let mut t = toml::Table::new();
            t.insert("name".into(), toml::Value::String(name));
            t
        }
        toml::Value::Table(t) => t,
        other => return Err(bad(format!("override: {at} is {other}, not a component"))),
    };
    // A whole number stays an integer (a bit count, a point count); f64 fields take it too.
    let v = if value.fract() == 0.0 && value.abs() < 1e15 {
        toml::Value::Integer(value as i64)
    } else {
        toml::Value::Float(value)
    };
    table.insert(field.into(), v);
    *slot = toml::Value::Table(table);
    Ok(())
}

/// The plant arguments of the current selection (the analysis commands' `PlantArgs`).
pub fn plant_args(ws: &Workspace) -> Result<PlantArgs, ApiError> {
    let s = ws.selection();
    let mut args = PlantArgs::rig(current_rig(ws)?);
    args.modes = s.modes;
    args.elements = s.elements;
    Ok(args)
}

/// `GET /api/model`: the rig's components and its modes (`design modes --json`).
pub fn model(ws: &Workspace) -> ApiResult {
    let path = current_rig(ws)?;
    let rig = read_toml(&path)?;
    let s = ws.selection();
    let modes = design::cmd::modes::report(&design::cmd::modes::ModesArgs {
        rig: path.clone(),
        payload: None,
        elements: s.elements,
        json: true,
    })
    .map_err(bad)?;
    Ok(json!({
        "rig": path.display().to_string(),
        "name": rig.get("name").and_then(|v| v.as_str()),
        "fidelity": rig.get("fidelity").map(|f| serde_json::to_value(f).unwrap_or(Value::Null)),
        "modes_per_link": s.modes,
        "elements": s.elements,
        "components": components(&path, &rig)?,
        "modes": parsed(&modes)?,
    }))
}

/// `GET /api/shapes`: `design shapes --json` of the current model.
pub fn shapes(ws: &Workspace) -> ApiResult {
    let args = design::cmd::shapes::ShapesArgs {
        plant: plant_args(ws)?,
        points: 41,
        plot: None,
        json: true,
    };
    parsed(&design::cmd::shapes::report(&args).map_err(bad)?)
}
