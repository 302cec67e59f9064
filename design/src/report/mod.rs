//! `design report`: synthesise a design for a rig and document it in one Markdown and one HTML
//! page with its figures (PNG and SVG) beside them — model summary and modes, the schedule's
//! stability certificate, a step response on the nonlinear plant, the Bode plot of the loop at the
//! nominal grid point with its margins, the pole map over the schedule, the evaluation against
//! the design's goals, and a small Monte Carlo robustness study.

use crate::eval::report::{
    Block, Document, goals_block, margins_block, metrics_blocks, stats_block,
};
use crate::eval::{Goals, check, evaluate_with, gauge_noise};
use crate::plot::{
    artifact_loop, bode_data, draw_bode, draw_pole_map, draw_time, log_grid, margins,
    schedule_pole_sets, time_panels,
};
use crate::robust::{Perturbation, RobustSpec, robustness};
use crate::simulate::{SimSpec, simulate_to_run};
use crate::synth::{Design, synth_rig};
use ctl::{Reference, ReferenceContext};
use std::path::{Path, PathBuf};

/// Everything that can stop a report, with the file it concerns.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{0}")]
    Synth(#[from] crate::synth::SynthError),
    #[error(transparent)]
    Model(#[from] model::ModelError),
    #[error(transparent)]
    Sim(#[from] crate::simulate::SimError),
    #[error(transparent)]
    Eval(#[from] crate::eval::EvalError),
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    #[error(transparent)]
    Ctl(#[from] ctl::CtlError),
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

/// How to make the report.
#[derive(Debug, Clone)]
pub struct ReportSpec {
    pub trials: usize,
    pub seed: u64,
    pub reference: String,
    pub duration: f64,
}

impl Default for ReportSpec {
    fn default() -> Self {
        ReportSpec {
            trials: 8,
            seed: 1,
            reference: "step:0.5@0.5".into(),
            duration: 4.0,
        }
    }
}

/// What was written.
#[derive(Debug, Clone)]
pub struct ReportFiles {
    pub markdown: PathBuf,
    pub html: PathBuf,
    pub figures: Vec<PathBuf>,
    /// Did every goal pass on the nominal step response?
    pub goals_pass: bool,
}

/// The grid point nearest the rig's nominal operating point (its `payload`, the joints at 0),
/// each axis measured in its own span.
pub fn nominal_point(art: &ctl::Artifact, rig: &model::Rig) -> usize {
    let target = |var: ctl::AxisVar| match var {
        ctl::AxisVar::Payload => rig.payload,
        ctl::AxisVar::Theta1 | ctl::AxisVar::Theta2 => 0.0,
    };
    let distance = |at: &[f64]| -> f64 {
        art.axes
            .iter()
            .zip(at)
            .map(|(ax, &v)| {
                let span = (ax.grid[ax.grid.len() - 1] - ax.grid[0]).max(f64::MIN_POSITIVE);
                ((v - target(ax.var)) / span).powi(2)
            })
            .sum()
    };
    (0..art.points.len())
        .min_by(|&i, &j| distance(&art.points[i].at).total_cmp(&distance(&art.points[j].at)))
        .unwrap_or(0)
}

fn write(path: &Path, text: &str) -> Result<(), ReportError> {
    std::fs::write(path, text).map_err(|source| ReportError::Io {
        path: path.display().to_string(),
        source,
    })
}

fn fmt_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.3}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Writes `dir/report.md`, `dir/report.html` and the figures.
pub fn report(
    rig_path: &Path,
    design_path: &Path,
    dir: &Path,
    spec: &ReportSpec,
) -> Result<ReportFiles, ReportError> {
    let rig = model::load_rig(rig_path)?;
    let design = Design::load(design_path)?;
    let goals = Goals::read(design_path)?;
    let syn = synth_rig(rig_path, &design)?;
    let art = &syn.artifact;
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let mut figures = Vec::new();
    let mut both = |stem: &str,
                    draw: &dyn Fn(&Path) -> Result<(), ReportError>|
     -> Result<String, ReportError> {
        for ext in ["png", "svg"] {
            let p = dir.join(format!("{stem}.{ext}"));
            draw(&p)?;
            figures.push(p);
        }
        Ok(format!("{stem}.png"))
    };

    let mut doc = Document::new(&format!(
        "Design report: {} with {}",
        rig.name,
        design_path.display()
    ));
    doc.push(Block::Paragraph(format!(
        "Rig file `{}`, design file `{}`, sampling period {} s, integral action {}. Regenerate with \
         `design report {} --design {} -o {}`.",
        rig_path.display(),
        design_path.display(),
        art.ts,
        if art.integral { "on" } else { "off" },
        rig_path.display(),
        design_path.display(),
        dir.display()
    )));

    // Model summary and modes.
    doc.push(Block::Heading(2, "Model".into()));
    let f = &rig.fidelity;
    doc.push(Block::Table {
        header: vec!["item".into(), "value".into()],
        rows: vec![
            vec!["mounting".into(), format!("{:?}", rig.mounting)],
            vec!["joints".into(), rig.n_joints().to_string()],
            vec![
                "beam model".into(),
                format!("{:?}, {} mode(s) per link", f.beam, f.modes_per_link),
            ],
            vec!["actuator".into(), format!("{:?} order", f.actuator)],
            vec![
                "friction".into(),
                if f.friction { "on" } else { "off" }.into(),
            ],
            vec![
                "payload (nominal / max) [kg]".into(),
                format!("{} / {}", rig.payload, rig.payload_max),
            ],
            vec![
                "states / inputs / measurements".into(),
                format!(
                    "{} / {} / {}",
                    art.states.len(),
                    art.inputs.len(),
                    art.measurements.len()
                ),
            ],
        ],
    });
    let theta = vec![0.0; rig.n_joints()];
    let modes = model::modes::mode_report(&rig, &theta, rig.payload, 20)?;
    let mut rows: Vec<Vec<String>> = modes
        .links
        .iter()
        .enumerate()
        .map(|(j, l)| {
            vec![
                format!("link {} clamped (modal)", j + 1),
                fmt_list(&l.modal_hz),
            ]
        })
        .collect();
    rows.extend(modes.links.iter().enumerate().map(|(j, l)| {
        vec![
            format!("link {} clamped (FEM, 20 el.)", j + 1),
            fmt_list(&l.fem_hz),
        ]
    }));
    rows.push(vec![
        "arm, joints free, θ = 0".into(),
        fmt_list(&modes.arm_hz),
    ]);
    doc.push(Block::Table {
        header: vec![
            "natural frequencies at the nominal payload".into(),
            "Hz".into(),
        ],
        rows,
    });

    // Certificate.
    doc.push(Block::Heading(
        2,
        "Schedule and stability certificate".into(),
    ));
    let axes: Vec<String> = art
        .axes
        .iter()
        .map(|a| format!("{} ∈ [{}]", a.var.name(), fmt_list(&a.grid)))
        .collect();
    doc.push(Block::Table {
        header: vec!["item".into(), "value".into()],
        rows: vec![
            vec!["axes".into(), axes.join("; ")],
            vec![
                "grid points / points checked (incl. midpoints)".into(),
                format!("{} / {}", syn.grid_size, syn.checked),
            ],
            vec![
                "worst closed-loop spectral radius".into(),
                format!(
                    "{:.6} at {}{}",
                    art.worst_rho,
                    syn.worst_at,
                    if syn.worst_is_midpoint {
                        " (midpoint)"
                    } else {
                        ""
                    }
                ),
            ],
            vec![
                "slowest closed-loop pole".into(),
                format!("{:.6} {:+.6}i", syn.slowest_pole.re, syn.slowest_pole.im),
            ],
            vec![
                "largest relative Riccati residual".into(),
                format!("{:.2e}", syn.max_residual),
            ],
        ],
    });

    // Step response.
    doc.push(Block::Heading(2, "Step response (nonlinear plant)".into()));
    let reference = Reference::parse(&spec.reference, &ReferenceContext::from_artifact(art))?;
    let (run, summary) = simulate_to_run(
        &rig,
        art,
        reference,
        &SimSpec::new(spec.duration, spec.seed),
    )?;
    let panels = time_panels(&[&run], &["simulation".to_string()], &[])?;
    let step_fig = both("step", &|p| Ok(draw_time(&panels, p).map(|_| ())?))?;
    doc.push(Block::Figure {
        path: step_fig,
        caption: format!(
            "Reference `{}` on the rig's plant ({} mode(s) per link), {} s, seed {}; {}.",
            spec.reference,
            f.modes_per_link,
            spec.duration,
            spec.seed,
            if summary.faults == 0 {
                "no fault".to_string()
            } else {
                format!("fault word {:#x}", summary.faults)
            }
        ),
    });

    // Bode and margins at the nominal grid point.
    doc.push(Block::Heading(
        2,
        "Loop transfer function at the grid point nearest the nominal".into(),
    ));
    let nominal = nominal_point(art, &rig);
    let at = crate::synth::label(&art.axes, &art.points[nominal].at);
    let omega = log_grid(art.ts, 400);
    let mut loops = Vec::new();
    for i in 0..art.inputs.len() {
        let l = artifact_loop(art, nominal, i)?;
        let b = bode_data(&l, &omega);
        let m = margins(&l, &b);
        let name = art.inputs[i].name.clone();
        let title = format!("L(z) broken at {name}, {at}");
        let fig = both(&format!("bode_{name}"), &|p| {
            Ok(draw_bode(&title, &b, &m, p).map(|_| ())?)
        })?;
        doc.push(Block::Figure {
            path: fig,
            caption: format!("Bode plot of the LQG loop broken at input {name}, at {at}."),
        });
        loops.push((format!("{name} at {at}"), m));
    }
    doc.push(margins_block(&loops));

    // Poles.
    doc.push(Block::Heading(2, "Poles over the schedule".into()));
    let sets = schedule_pole_sets(art)?;
    let pole_fig = both("poles", &|p| {
        Ok(draw_pole_map("open and closed loop over the schedule", &sets, p).map(|_| ())?)
    })?;
    doc.push(Block::Figure { path: pole_fig, caption: "z-plane poles at every grid point: open loop and closed loop (plant, estimator, feedback).".into() });

    // Evaluation.
    doc.push(Block::Heading(2, "Evaluation against the goals".into()));
    let metrics = evaluate_with(&run, &gauge_noise(&rig))?;
    let rows = check(&metrics, &goals);
    let goals_pass = rows.iter().all(|r| r.pass);
    doc.push(goals_block(&rows));
    for b in metrics_blocks(&metrics) {
        doc.push(b);
    }

    // Online payload estimation.
    if let (Some(e), Some(lo_hi)) = (
        &art.payload_estimator,
        art.axes.iter().find(|a| a.var == ctl::AxisVar::Payload),
    ) {
        doc.push(Block::Heading(2, "Online payload estimation".into()));
        let max = lo_hi.grid[lo_hi.grid.len() - 1];
        let truths: Vec<f64> = [0.3, 0.6, 0.9].iter().map(|f| f * max).collect();
        let panel = crate::simulate::payload_panel(&rig, art, &truths, spec.duration, spec.seed)?;
        let fig = both("payload", &|p| {
            Ok(draw_time(std::slice::from_ref(&panel), p).map(|_| ())?)
        })?;
        doc.push(Block::Figure {
            path: fig,
            caption: format!(
                "Payload estimate (first bending mode's frequency by least squares, docs/payload.md) against the true payload \
                 0.3, 0.6 and 0.9 × {max} kg, unknown to the controller, which starts from {} kg; a 0.5 rad step at 0.5 s.",
                e.start
            ),
        });
    }

    // Robustness.
    doc.push(Block::Heading(2, "Robustness (Monte Carlo)".into()));
    let p = Perturbation::default();
    doc.push(Block::Paragraph(format!(
        "{} trials, seed {}: payload uniform over the schedule's payload range, beam EI and mass ±{:.0} %, motor gains ±{:.0} %, \
         friction on/off, initial modal deflection ±{} and rate ±{}, estimator started at the operating point.",
        spec.trials, spec.seed, 100.0 * p.beam, 100.0 * p.motor, p.q0, p.dq0
    )));
    let study = robustness(
        &rig,
        art,
        &RobustSpec {
            trials: spec.trials,
            seed: spec.seed,
            reference: spec.reference.clone(),
            duration: spec.duration,
            perturbation: p,
        },
    )?;
    doc.push(stats_block(&study.stats));

    let markdown = dir.join("report.md");
    let html = dir.join("report.html");
    write(&markdown, &doc.to_markdown())?;
    write(&html, &doc.to_html())?;
    Ok(ReportFiles {
        markdown,
        html,
        figures,
        goals_pass,
    })
}
