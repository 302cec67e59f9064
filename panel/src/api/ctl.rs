//! The commands section and the live scope: `rtd`'s command client (start, stop, reference,
//! payload) and its decimating scope, on the daemon of a telemetry name (`?rig=NAME`, else the
//! panel's `--daemon NAME`).

use super::{ApiError, ApiResult, Query, bad};
use crate::daemon::client::{Client, CtlCommand};
use crate::daemon::scope::{Scope, ScopeOptions};
use crate::work::Workspace;
use serde_json::{Value, json};
use std::time::Duration;

/// How long a command waits for the daemon's answer.
const ANSWER_TIMEOUT: Duration = Duration::from_secs(2);

fn daemon_name(ws: &Workspace, q: &Query) -> Result<String, ApiError> {
    q.get("rig")
        .filter(|r| !r.is_empty())
        .map(str::to_string)
        .or_else(|| ws.daemon_rig.clone())
        .ok_or_else(|| {
            bad("rig: name the daemon's telemetry name (rtd --telemetry-name, or the rig's name)")
        })
}

fn unavailable(e: impl std::fmt::Display) -> ApiError {
    ApiError {
        status: 503,
        message: e.to_string(),
    }
}

/// `GET /api/scope?cursor=N&rig=NAME`: everything newer than the cursor (the scope attaches on
/// the first request for a name and stays attached).
pub fn scope(ws: &Workspace, q: &Query) -> ApiResult {
    let rig = daemon_name(ws, q)?;
    let cursor = q.number("cursor", 0.0)?.max(0.0) as u64;
    let mut slot = ws.scope.lock().unwrap_or_else(|p| p.into_inner());
    if slot.as_ref().is_none_or(|(name, _)| *name != rig) {
        *slot = None;
        let s = Scope::attach(&rig, ScopeOptions::default()).map_err(unavailable)?;
        *slot = Some((rig.clone(), s));
    }
    let (_, s) = slot.as_ref().expect("attached above");
    serde_json::to_value(s.frame_since(cursor)).map_err(bad)
}

/// `GET /api/status?rig=NAME`.
pub fn status(ws: &Workspace, q: &Query) -> ApiResult {
    let mut c = Client::connect(&daemon_name(ws, q)?).map_err(unavailable)?;
    serde_json::to_value(c.status(ANSWER_TIMEOUT).map_err(unavailable)?).map_err(bad)
}

/// `POST /api/ctl/<start|stop|reference|payload>?rig=NAME`; reference `{theta: [rad…]}`, payload
/// `{kg: x}` or `{release: true}`. The daemon's answer (accepted, reason, state) comes back as is.
pub fn command(ws: &Workspace, what: &str, q: &Query, b: &Value) -> ApiResult {
    let cmd = match what {
        "start" => CtlCommand::Start,
        "stop" => CtlCommand::Stop,
        "reference" => {
            let theta: Option<Vec<f64>> = b["theta"]
                .as_array()
                .and_then(|a| a.iter().map(Value::as_f64).collect());
            CtlCommand::Reference(
                theta.ok_or_else(|| bad("reference: expected {\"theta\": [rad per joint]}"))?,
            )
        }
        "payload" if b["release"].as_bool() == Some(true) => CtlCommand::PayloadRelease,
        "payload" => CtlCommand::PayloadOverride(
            b["kg"]
                .as_f64()
                .ok_or_else(|| bad("payload: expected {\"kg\": x} or {\"release\": true}"))?,
        ),
        other => {
            return Err(ApiError {
                status: 404,
                message: format!("{other:?}: the commands are start, stop, reference, payload"),
            });
        }
    };
    let mut c = Client::connect(&daemon_name(ws, q)?).map_err(unavailable)?;
    let answer = c.send(cmd, ANSWER_TIMEOUT).map_err(unavailable)?;
    Ok(json!(answer))
}
