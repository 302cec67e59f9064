//! The plots section's frequency views: the plant's Bode plot (`design bode --json`) and the
//! pole–zero map with the controller's closed loop (`design pzmap --json`).

use super::model_view::plant_args;
use super::{ApiResult, Query, bad, parsed};
use crate::work::Workspace;
use design::cmd::bode::{BodeArgs, report as bode_report};
use design::cmd::pzmap::{PzmapArgs, report as pzmap_report};

/// `GET /api/bode?input=u1&output=tip1`.
pub fn bode(ws: &Workspace, q: &Query) -> ApiResult {
    let args = BodeArgs {
        plant: plant_args(ws)?,
        input: q.get("input").unwrap_or("u1").to_string(),
        output: q.get("output").unwrap_or("tip1").to_string(),
        wmin: None,
        wmax: None,
        points: 400,
        output_file: None,
        json: true,
    };
    parsed(&bode_report(&args).map_err(bad)?)
}

/// `GET /api/pzmap`: the plant's poles and zeros, and the closed loop of the last controller.
pub fn pzmap(ws: &Workspace) -> ApiResult {
    let args = PzmapArgs {
        plant: plant_args(ws)?,
        input: None,
        output: None,
        controller: ws.selection().controller,
        plot: None,
        json: true,
    };
    parsed(&pzmap_report(&args).map_err(bad)?)
}
