//! Runs: simulate (the command's own function, writing the work folder's `sim.csv`), an uploaded
//! experiment (`exp.csv`, from `rtd-log`), their time series for the plots, the evaluation
//! against the design's goals, and the animation frames.

use super::model_view::current_rig;
use super::{ApiError, ApiResult, Query, bad};
use crate::work::Workspace;
use design::animate::{AnimateOptions, Source, animate as frames};
use design::cmd::evaluate::{EvaluateArgs, judge};
use design::cmd::simulate::{SimulateArgs, simulate_cmd};
use design::run::{Role, Run};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Buckets of a plotted run: each keeps its minimum and maximum, so ringing stays visible.
const PLOT_BUCKETS: usize = 1500;

fn opt_f64(b: &Value, k: &str) -> Result<Option<f64>, ApiError> {
    match &b[k] {
        Value::Null => Ok(None),
        v => v
            .as_f64()
            .map(Some)
            .ok_or_else(|| bad(format!("{k}: expected a number"))),
    }
}

/// `POST /api/simulate {reference, duration, seed, plant_payload?, plant_modes?, feedforward?}`.
pub fn simulate(ws: &Workspace, b: &Value) -> ApiResult {
    let sel = ws.selection();
    let controller = sel
        .controller
        .ok_or_else(|| bad("synthesise a controller first (design section)"))?;
    let feedforward = match b["feedforward"].as_str() {
        None | Some("") => None,
        Some(f) => Some(f.parse::<ctl::Feedforward>().map_err(bad)?),
    };
    let args = SimulateArgs {
        rig: current_rig(ws)?,
        controller,
        reference: b["reference"]
            .as_str()
            .unwrap_or("step:0.5@0.5")
            .to_string(),
        duration: opt_f64(b, "duration")?.unwrap_or(5.0),
        seed: b["seed"].as_u64().unwrap_or(1),
        plant_modes: opt_f64(b, "plant_modes")?.map(|n| n as usize),
        friction: None,
        plant_payload: opt_f64(b, "plant_payload")?,
        controller_payload: None,
        disturbance: Vec::new(),
        disturbance_at: 0.0,
        disturbance_until: None,
        feedforward,
        output: ws.file("sim.csv"),
        plot: None,
    };
    if !(args.duration > 0.0 && args.duration <= 600.0) {
        return Err(bad(format!(
            "duration = {}: expected 0 to 600 s",
            args.duration
        )));
    }
    let done = simulate_cmd(&args).map_err(bad)?;
    ws.update(|s| {
        s.runs.insert("sim".into(), args.output.clone());
    });
    Ok(json!({
        "text": done.text,
        "samples": done.samples,
        "faults": done.faults,
        "run": series_of(&read(&args.output)?),
    }))
}

fn read(path: &Path) -> Result<Run, ApiError> {
    design::cmd::read_run(path).map_err(bad)
}

fn run_path(ws: &Workspace, q: &Query) -> Result<PathBuf, ApiError> {
    let name = q.get("run").unwrap_or("sim");
    ws.selection()
        .runs
        .get(name)
        .cloned()
        .ok_or_else(|| bad(format!("run {name:?}: simulate or upload it first")))
}

/// What a plotted column is.
fn group(role: Role, name: &str) -> Option<&'static str> {
    Some(match role {
        Role::Ref(_) => "reference",
        Role::Controlled(_) if name.starts_with("yc_tip") => "tip",
        Role::Truth(_) if name.starts_with("true_tip") => "true_tip",
        Role::Input(_) => "input",
        Role::Measurement(_) if name.starts_with("pot") => "joint",
        Role::Measurement(_) if name.starts_with("sg") => "strain",
        _ => return None,
    })
}

/// A run's plotted columns, min/max per bucket (two points a bucket), and its last row whole.
pub fn series_of(run: &Run) -> Value {
    let t = run.time();
    let n = t.len();
    let per = n.div_ceil(PLOT_BUCKETS).max(1);
    let mut times = Vec::new();
    let mut columns = Vec::new();
    for b in (0..n).step_by(per) {
        let e = (b + per).min(n);
        times.push(t[b]);
        if e - b > 1 {
            times.push(t[e - 1]);
        }
    }
    let mut last = serde_json::Map::new();
    for (c, col) in run.columns.iter().enumerate() {
        let Some(g) = group(col.role, &col.name) else {
            continue;
        };
        let v = &run.data[c];
        let mut out = Vec::with_capacity(times.len());
        for b in (0..n).step_by(per) {
            let e = (b + per).min(n);
            let s = &v[b..e];
            let (lo, hi) = s.iter().enumerate().fold((0, 0), |(lo, hi), (i, x)| {
                (
                    if *x < s[lo] { i } else { lo },
                    if *x > s[hi] { i } else { hi },
                )
            });
            // In the bucket's time order, so the line goes through both extremes.
            let (a, z) = if lo <= hi {
                (s[lo], s[hi])
            } else {
                (s[hi], s[lo])
            };
            out.push(a);
            if e - b > 1 {
                out.push(z);
            }
        }
        if let Some(x) = v.last() {
            last.insert(col.name.clone(), json!(x));
        }
        columns.push(json!({ "name": col.name, "unit": col.unit, "group": g, "v": out }));
    }
    json!({
        "path": run.path,
        "rows": n,
        "t": times,
        "columns": columns,
        "last": last,
        "t_last": t.last(),
    })
}

/// `GET /api/run?run=sim|exp`.
pub fn series(ws: &Workspace, q: &Query) -> ApiResult {
    Ok(series_of(&read(&run_path(ws, q)?)?))
}

/// `POST /api/runs/exp` with a run file as the body (from `rtd-log`): kept as `exp.csv`.
pub fn upload(ws: &Workspace, body: &[u8]) -> ApiResult {
    let text = std::str::from_utf8(body).map_err(|_| bad("the run file is not UTF-8 text"))?;
    let run = Run::parse_whole_rows(text, "uploaded run").map_err(bad)?;
    let path = ws.file("exp.csv");
    std::fs::write(&path, body).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    ws.update(|s| {
        s.runs.insert("exp".into(), path.clone());
    });
    Ok(series_of(&run))
}

/// `POST /api/evaluate {run}`: `design evaluate --json` against the design file's goals.
pub fn evaluate(ws: &Workspace, b: &Value) -> ApiResult {
    let q = Query::parse(&format!("run={}", b["run"].as_str().unwrap_or("sim")));
    let args = EvaluateArgs {
        run: run_path(ws, &q)?,
        rig: Some(current_rig(ws)?),
        goals: ws.selection().design,
        json: true,
    };
    serde_json::to_value(judge(&args).map_err(bad)?).map_err(bad)
}

/// `GET /api/animate?run=sim&source=estimate|truth&exaggerate=K&fps=F&speed=S`: the frames of
/// `design animate --json`.
pub fn animate(ws: &Workspace, q: &Query) -> ApiResult {
    let run = read(&run_path(ws, q)?)?;
    let rig = model::load_rig(&current_rig(ws)?).map_err(bad)?;
    let d = AnimateOptions::default();
    let opts = AnimateOptions {
        fps: q.number("fps", d.fps)?,
        speed: q.number("speed", d.speed)?,
        exaggerate: q.number("exaggerate", d.exaggerate)?,
        source: match q.get("source") {
            Some("truth") => Source::Truth,
            None | Some("estimate") => Source::Estimate,
            Some(s) => return Err(bad(format!("source = {s:?}: expected estimate or truth"))),
        },
        ..d
    };
    serde_json::to_value(frames(&rig, &run, &opts).map_err(bad)?).map_err(bad)
}
