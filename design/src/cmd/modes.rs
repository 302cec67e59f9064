//! `design modes <rig.toml> [--payload KG] [--elements N] [--json]`: natural frequencies (Hz) of each
//! link clamped at its hub (exact modes and FEM) and of the whole linearised arm at θ = 0.

use super::{bad_input, print};
use clap::Args;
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
included), linearised at θ = 0."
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
    if args.json {
        let links: Vec<_> = rep
            .links
            .iter()
            .map(|l| json!({ "modal_hz": l.modal_hz, "fem_hz": l.fem_hz }))
            .collect();
        let v = json!({ "rig": rig.name, "payload": payload, "elements": elements, "links": links, "arm_hz": rep.arm_hz });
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
    Ok(s)
}

fn fmt(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.4}"))
        .collect::<Vec<_>>()
        .join(", ")
}
