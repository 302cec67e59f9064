//! The design section: a design file's weights, noise, integral action and schedule as JSON, and
//! synthesis from the edited table — written as the work folder's `design.toml`, the same TOML
//! `design synth --design` reads, then synthesised by the command's own function.

use super::model_view::{config_file, current_rig};
use super::{ApiResult, Query, bad, parsed};
use crate::work::Workspace;
use design::cmd::synth::{SynthArgs, summary_json, synthesise};
use serde_json::{Value, json};

/// `GET /api/design?file=design-1dof.toml` (or the work folder's last `design.toml`).
pub fn read(ws: &Workspace, q: &Query) -> ApiResult {
    let path = match q.get("file") {
        Some(name) => config_file(ws, name)?,
        None => ws
            .selection()
            .design
            .ok_or_else(|| bad("file: give a design file of the config folder"))?,
    };
    let text =
        std::fs::read_to_string(&path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    let table: toml::Table = text
        .parse()
        .map_err(|e| bad(format!("{}: {e}", path.display())))?;
    Ok(json!({ "file": path.display().to_string(), "design": table, "text": text }))
}

/// `POST /api/synth {design: {...}}`: write `design.toml`, synthesise on the current rig, write
/// `ctl.bin`; the answer is `design synth --json`'s summary with the certificate.
pub fn synth(ws: &Workspace, b: &Value) -> ApiResult {
    let rig = current_rig(ws)?;
    let table = toml::Value::try_from(&b["design"])
        .map_err(|e| bad(format!("design: not a TOML table: {e}")))?;
    if !table.is_table() {
        return Err(bad(
            "design: expected a table of the design file's sections",
        ));
    }
    let text = toml::to_string(&table).map_err(bad)?;
    let design = ws.file("design.toml");
    std::fs::write(&design, &text).map_err(|e| bad(format!("{}: {e}", design.display())))?;
    let args = SynthArgs {
        rig: Some(rig),
        model: None,
        design: design.clone(),
        output: ws.file("ctl.bin"),
        reduce: None,
        json: true,
    };
    let s = synthesise(&args).map_err(bad)?;
    ctl::save(&args.output, &s.artifact).map_err(bad)?;
    ws.update(|sel| {
        sel.design = Some(design);
        sel.controller = Some(args.output.clone());
    });
    let mut summary = parsed(&summary_json(&s, &args))?;
    summary["design_toml"] = Value::String(text);
    Ok(summary)
}
