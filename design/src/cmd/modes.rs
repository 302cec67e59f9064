//! `design modes <rig.toml> [--payload KG] [--elements N] [--json]`: natural frequencies (Hz) of each
//! link clamped at its hub (exact modes and FEM) and of the whole linearised arm at θ = 0.

use super::{bad_input, print};
use clap::Args;
use model::holding::StaticLoad;
use model::modes::mode_report;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  design modes configs/rig1dof-horizontal.toml --payload 0.2 --json\n\n\
JSON: {\"links\":[{\"modal_hz\":[…],\"fem_hz\":[…]}…],\"arm_hz\":[…]}. Link frequencies are those of the \
link clamped at its hub carrying its tip body (the payload; for link 1 of a 2DOF arm the elbow motor and \
link 2 locked); arm_hz are the elastic modes of the whole arm with the joints free (rotor inertia \
included), linearised at θ = 0. Vertical rigs add static_load: each joint's holding torque, current, winding \
power i²R and fraction of the current limit at θ = 0, and the gauges' readings at rest against their range \
(null for a horizontal rig)."
)]
pub struct ModesArgs {
    /// The rig description.
    pub rig: PathBuf,
    /// Payload, kg (default: the rig's nominal payload).
    #[arg(long, value_name = "KG")]
    pub payload: Option<f64>,
    /// Elements of the FEM column (default: the rig's FEM elements, or 20 for a modal rig).
    #[arg(long, value_name = "N")]
    pub elements: Option<usize>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: ModesArgs) -> ExitCode {
    match report(&args) {
        Ok(s) => print(&s),
        Err(e) => bad_input(e),
    }
}

/// The command's output text.
pub fn report(args: &ModesArgs) -> Result<String, model::ModelError> {
    let rig = model::load_rig(&args.rig)?;
    let payload = args.payload.unwrap_or(rig.payload);
    let elements = args.elements.unwrap_or(match rig.fidelity.beam {
        model::config::BeamModel::Fem { elements } => elements,
        model::config::BeamModel::Modal => 20,
    });
    if !(1..=200).contains(&elements) {
        return Err(model::ModelError::OperatingPoint {
            what: "--elements".into(),
            value: elements.to_string(),
            expected: "1 to 200 elements".into(),
        });
    }
    let theta = vec![0.0; rig.n_joints()];
    let rep = mode_report(&rig, &theta, payload, elements)?;
    let load = static_load(&rig, &theta, payload)?;
    if args.json {
        let links: Vec<_> = rep
            .links
            .iter()
            .map(|l| json!({ "modal_hz": l.modal_hz, "fem_hz": l.fem_hz }))
            .collect();
        let v = json!({ "rig": rig.name, "payload": payload, "elements": elements, "links": links, "arm_hz": rep.arm_hz, "static_load": static_load_json(&load) });
        return Ok(serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    let mut s = format!(
        "{} — payload {payload} kg, {} mode(s) per link\n",
        rig.name, rig.fidelity.modes_per_link
    );
    for (j, l) in rep.links.iter().enumerate() {
        s += &format!("link {} clamped, modal (Hz): {}\n", j + 1, fmt(&l.modal_hz));
        s += &format!(
            "link {} clamped, FEM {elements} el. (Hz): {}\n",
            j + 1,
            fmt(&l.fem_hz)
        );
    }
    s += &format!("arm, joints free, at θ = 0 (Hz): {}", fmt(&rep.arm_hz));
    if let Some(load) = load {
        s += &format!("\n{}", load.to_string().trim_end());
    }
    Ok(s)
}

/// The static load of a vertical rig at θ and the payload (None for a horizontal rig).
pub(crate) fn static_load(
    rig: &model::Rig,
    theta: &[f64],
    payload: f64,
) -> Result<Option<StaticLoad>, model::ModelError> {
    if rig.mounting != model::config::Mounting::Vertical {
        return Ok(None);
    }
    let op = model::OperatingPoint {
        theta: theta.to_vec(),
        payload,
    };
    Ok(Some(model::holding::static_load(
        rig,
        &model::linearize(rig, &op)?,
    )))
}

/// `static_load` in JSON (null for a horizontal rig): joints (torque N·m, u0 V, voltage V,
/// current A, power W, current_limit and continuous_current A or null, limit_fraction,
/// over_rating, cannot_hold), gauges (name, reading µstrain, range, fraction, near_limit),
/// warnings.
pub(crate) fn static_load_json(load: &Option<StaticLoad>) -> serde_json::Value {
    let Some(l) = load else {
        return serde_json::Value::Null;
    };
    let finite = |v: f64| if v.is_finite() { json!(v) } else { json!(null) };
    let joints: Vec<_> = l
        .joints
        .iter()
        .map(|h| {
            json!({
                "torque": h.torque, "u0": h.input, "voltage": h.voltage, "current": h.current,
                "power": h.power, "current_limit": finite(h.current_limit),
                "continuous_current": finite(h.continuous_current),
                "limit_fraction": h.limit_fraction(), "over_rating": h.over_rating(),
                "cannot_hold": h.cannot_hold,
            })
        })
        .collect();
    let gauges: Vec<_> = l
        .gauges
        .iter()
        .map(|g| {
            json!({
                "name": g.name, "reading": g.reading, "range": g.range,
                "fraction": g.fraction(), "near_limit": g.near_limit(),
            })
        })
        .collect();
    json!({ "joints": joints, "gauges": gauges, "warnings": l.warnings() })
}

fn fmt(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.4}"))
        .collect::<Vec<_>>()
        .join(", ")
}
