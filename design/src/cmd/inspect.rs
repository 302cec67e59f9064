//! `design inspect ctl.bin [--json]`: everything in a controller artifact.

use super::{bad_input, print};
use clap::Args;
use ctl::{Artifact, Mat};
use serde_json::{Map, Value, json};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  design inspect ctl.bin --json | jq '.points[0].k_c'\n  \
design inspect ctl.bin --rig configs/rig1dof-horizontal.toml   # would rtd run it on this rig?\n\n\
The artifact is verified as rtd verifies it: the closed-loop spectral radius of every grid point \
and midpoint is recomputed from its own matrices (and with --rig, it is bound to the rig file: \
name, physics digest, signals, envelope); a refused artifact exits 2 with the reason.\n\n\
JSON keys: format_version, ts, rig, rig_digest, config_digest, tool_version, integral, states, \
inputs, measurements, controlled [{name, unit}], joint_angle_measurement, axes [{name, grid}], worst_rho, \
recomputed {grid_rho, midpoint_rho, checked}, limits, points [{at {axis: value}, \
a_d, b_d, c_m, c_c, k_est, k_c, k_z, x0, u0, rho}] (matrices row-major)."
)]
pub struct InspectArgs {
    /// The controller artifact.
    pub artifact: PathBuf,
    /// Also check it against this rig file, as `rtd` does at start.
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: InspectArgs) -> ExitCode {
    let rig = match args.rig.as_deref().map(model::config::load_rig).transpose() {
        Ok(r) => r,
        Err(e) => return bad_input(e),
    };
    // ctl's errors already name the file; the verification's are given it here.
    let checked = ctl::load(&args.artifact).and_then(|a| {
        let v = ctl::verify::verify(&a, rig.as_ref(), ctl::verify::Override::default()).map_err(
            |e| ctl::CtlError::InFile {
                path: args.artifact.clone(),
                source: Box::new(e),
            },
        )?;
        Ok((a, v.certificate))
    });
    match checked {
        Ok((a, cert)) => print(&if args.json {
            let mut v = to_json(&a);
            v["recomputed"] = json!({
                "grid_rho": cert.grid_rho, "midpoint_rho": cert.midpoint_rho,
                "checked": cert.checked,
            });
            v.to_string()
        } else {
            let mut t = to_text(&a);
            t += &format!(
                "\nrecomputed from the artifact's matrices: grid points rho ≤ {:.6} (as declared), \
midpoints rho ≤ {:.6}, {} points checked{}\n",
                cert.grid_rho,
                cert.midpoint_rho,
                cert.checked,
                rig.as_ref()
                    .map_or(String::new(), |r| format!("; fits rig {}", r.name))
            );
            t
        }),
        Err(e) => bad_input(e),
    }
}

fn rows(m: &Mat) -> Value {
    json!(
        (0..m.rows)
            .map(|r| m.data[r * m.cols..(r + 1) * m.cols].to_vec())
            .collect::<Vec<_>>()
    )
}

/// The `--json` document.
pub fn to_json(a: &Artifact) -> Value {
    let axes: Vec<Value> = a
        .axes
        .iter()
        .map(|x| json!({ "name": x.var.name(), "grid": x.grid }))
        .collect();
    let l = &a.limits;
    let points: Vec<Value> = a
        .points
        .iter()
        .map(|p| {
            let at: Map<String, Value> = a
                .axes
                .iter()
                .zip(&p.at)
                .map(|(x, v)| (x.var.name().to_string(), json!(v)))
                .collect();
            json!({
                "at": at,
                "a_d": rows(&p.a_d), "b_d": rows(&p.b_d), "c_m": rows(&p.c_m), "c_c": rows(&p.c_c),
                "k_est": rows(&p.k_est), "k_c": rows(&p.k_c), "k_z": rows(&p.k_z),
                "x0": p.x0, "u0": p.u0, "rho": p.rho,
            })
        })
        .collect();
    let signals = |v: &[ctl::Signal]| -> Vec<Value> {
        v.iter()
            .map(|s| json!({ "name": s.name, "unit": s.unit }))
            .collect()
    };
    json!({
        "format_version": ctl::FORMAT_VERSION,
        "ts": a.ts,
        "rig": a.provenance.rig,
        "rig_digest": a.provenance.rig_digest,
        "config_digest": a.provenance.config_digest,
        "tool_version": a.provenance.tool_version,
        "integral": a.integral,
        "states": a.states,
        "inputs": signals(&a.inputs),
        "measurements": signals(&a.measurements),
        "controlled": signals(&a.controlled),
        "joint_angle_measurement": a.joint_angle_measurement,
        "axes": axes,
        "worst_rho": a.worst_rho,
        "limits": {
            "u_min": l.u_min, "u_max": l.u_max, "joint_min": l.joint_min, "joint_max": l.joint_max,
            "rate_max": l.rate_max, "y_min": l.y_min, "y_max": l.y_max,
        },
        "points": points,
    })
}

fn mat_text(name: &str, m: &Mat, rows: &[String], cols: &[String]) -> String {
    let dm = nalgebra::DMatrix::from_row_slice(m.rows, m.cols, &m.data);
    super::format_matrix(name, &dm, rows, cols)
}

/// The human-readable report.
pub fn to_text(a: &Artifact) -> String {
    let names = |v: &[ctl::Signal]| {
        v.iter()
            .map(|s| format!("{} [{}]", s.name, s.unit))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut t = format!(
        "ctl.bin format {}: controller for {}\n",
        ctl::FORMAT_VERSION,
        a.provenance.rig
    );
    t += &format!(
        "  config digest {}, rig physics digest {}, tool {}\n",
        a.provenance.config_digest,
        if a.provenance.rig_digest.is_empty() {
            "(none: a user's model)"
        } else {
            &a.provenance.rig_digest
        },
        a.provenance.tool_version
    );
    t += &format!(
        "  ts = {} s, integral action {}\n",
        a.ts,
        if a.integral { "on" } else { "off" }
    );
    t += &format!("  states ({}): {}\n", a.states.len(), a.states.join(", "));
    t += &format!(
        "  inputs: {}\n  measurements: {}\n  controlled: {}\n",
        names(&a.inputs),
        names(&a.measurements),
        names(&a.controlled)
    );
    t += &format!(
        "  joint angle measurements: {:?}\n",
        a.joint_angle_measurement
    );
    for x in &a.axes {
        t += &format!("  axis {}: {:?}\n", x.var.name(), x.grid);
    }
    let l = &a.limits;
    t += &format!(
        "  limits: u [{:?}, {:?}] V, joints [{:?}, {:?}] rad, rate_max {:?} rad/s\n          y_min {:?}\n          y_max {:?}\n",
        l.u_min, l.u_max, l.joint_min, l.joint_max, l.rate_max, l.y_min, l.y_max
    );
    t += &format!(
        "  worst closed-loop spectral radius (certificate): {:.6}\n",
        a.worst_rho
    );
    let st = a.states.clone();
    let inp: Vec<String> = a.inputs.iter().map(|s| s.name.clone()).collect();
    let meas: Vec<String> = a.measurements.iter().map(|s| s.name.clone()).collect();
    let ctrl: Vec<String> = a.controlled.iter().map(|s| s.name.clone()).collect();
    let joints: Vec<String> = ctrl[..ctrl.len() / 2].to_vec();
    for (i, p) in a.points.iter().enumerate() {
        t += &format!(
            "\npoint {i} {}: rho = {:.6}\n",
            ctl::validate::point_label(a, &p.at),
            p.rho
        );
        t += &format!("x0 = {:?}\nu0 = {:?}\ny0 = {:?}\n", p.x0, p.u0, p.y0);
        t += &mat_text("a_d", &p.a_d, &st, &st);
        t += &mat_text("b_d", &p.b_d, &st, &inp);
        t += &mat_text("c_m", &p.c_m, &meas, &st);
        t += &mat_text("c_c", &p.c_c, &ctrl, &st);
        t += &mat_text("k_est", &p.k_est, &st, &meas);
        t += &mat_text("k_c", &p.k_c, &inp, &st);
        t += &mat_text("k_z", &p.k_z, &inp, &joints);
        t += &mat_text("n_x", &p.n_x, &st, &joints);
        t += &mat_text("n_u", &p.n_u, &inp, &joints);
    }
    t
}
