//! The arm drawn from a run: each link's bent centre line and the payload, frame by frame.
//!
//! One geometry serves `design animate` (a GIF) and the panel (the server sends the frames as
//! polylines, the page draws them), so the figure and the browser show the same arm.
//!
//! A link j is drawn in its own frame as the points [ξ, K·w_j(ξ)], w_j = ψ_jᵀ q_j (the model's
//! shape functions: clamped-free modes or FEM nodes), rotated by its base angle: link 1 by θ_b1
//! from the +x axis, link 2 from link 1's tip by θ_b1 + K·w_1'(L_1) + θ_b2 (the elbow motor turns
//! with link 1's tip tangent, `model::arm`). K exaggerates the bending for the eye (1: true
//! scale). The axial foreshortening (second order in q) is left out of the drawing. The payload is
//! a point at the last link's tip.
//!
//! The run's tip angle is θ_bj + w_j(L_j)/L_j (C_c); the drawn tip at K = 1 sits at the angle
//! θ_bj + atan(w_j(L_j)/L_j) from the link's base direction, within |w/L|³/3 of it.

mod draw;
mod source;

pub use draw::draw_gif;
pub use source::{Source, coordinates};

use crate::run::Run;
use model::ModelError;
use model::arm::ArmModel;
use model::config::Rig;

/// The arm at one instant, in metres (x along the rig's +x axis, y up or sideways).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Frame {
    /// Time of the run's row, s.
    pub t: f64,
    /// Row of the run the frame was drawn from.
    pub row: usize,
    /// Per link, the centre line from its base to its tip.
    pub links: Vec<Vec<[f64; 2]>>,
    /// The payload at the last tip.
    pub payload: [f64; 2],
    /// The run's tip angle of each joint at that row (the column the coordinates came from), rad.
    pub tip: Vec<f64>,
}

/// What to draw from a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnimateOptions {
    /// Frames per second of the animation.
    pub fps: f64,
    /// Run seconds per animation second.
    pub speed: f64,
    /// Points along each link.
    pub points: usize,
    /// Bending exaggeration K (1: true scale).
    pub exaggerate: f64,
    pub source: Source,
}

impl Default for AnimateOptions {
    fn default() -> Self {
        AnimateOptions {
            fps: 25.0,
            speed: 1.0,
            points: 21,
            exaggerate: 1.0,
            source: Source::Estimate,
        }
    }
}

/// A run turned into frames.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Animation {
    pub rig: String,
    /// Where the coordinates came from: "estimate" (x̂) or "truth" (the simulated plant).
    pub source: String,
    pub exaggerate: f64,
    /// Sum of the link lengths, m: the drawing's scale.
    pub reach_m: f64,
    /// Payload drawn at the tip, kg (the rig's nominal).
    pub payload_kg: f64,
    pub fps: f64,
    pub speed: f64,
    pub frames: Vec<Frame>,
}

/// Errors of turning a run into frames.
#[derive(Debug, thiserror::Error)]
pub enum AnimateError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error("{path}: no column {column} ({why}); the run has: {have}")]
    Column {
        path: String,
        column: String,
        why: String,
        have: String,
    },
    #[error("{what} = {value}: expected {expected}")]
    Value {
        what: &'static str,
        value: String,
        expected: String,
    },
    #[error("{path}: the run has no rows")]
    Empty { path: String },
    #[error("{0}")]
    Draw(String),
}

/// The arm's shape functions, read from the rig the run was made on.
pub struct ArmGeometry {
    arm: ArmModel,
}

impl ArmGeometry {
    pub fn new(rig: &Rig) -> Result<ArmGeometry, ModelError> {
        Ok(ArmGeometry {
            arm: ArmModel::new(rig)?,
        })
    }

    pub fn arm(&self) -> &ArmModel {
        &self.arm
    }

    /// Sum of the link lengths, m.
    pub fn reach(&self) -> f64 {
        self.arm.links.iter().map(|l| l.length).sum()
    }

    /// The deflection w_j(ξ) and slope w_j'(ξ) of link j for the coordinates z.
    pub fn deflection(&self, z: &[f64], j: usize, xi: f64) -> (f64, f64) {
        let l = &self.arm.links[j];
        (0..l.basis.n()).fold((0.0, 0.0), |(w, s), k| {
            let e = l.basis.eval(k, xi);
            (w + e[0] * z[l.offset + k], s + e[1] * z[l.offset + k])
        })
    }

    /// Each link's centre line at the coordinates z = [θ_b…, q…], `points` per link, bending
    /// scaled by `k`; and the tip of the last link.
    pub fn pose(&self, z: &[f64], points: usize, k: f64) -> (Vec<Vec<[f64; 2]>>, [f64; 2]) {
        let points = points.max(2);
        let (mut origin, mut angle) = ([0.0, 0.0], 0.0);
        let mut links = Vec::with_capacity(self.arm.links.len());
        for (j, link) in self.arm.links.iter().enumerate() {
            angle += z[j];
            let (c, s) = (angle.cos(), angle.sin());
            let line: Vec<[f64; 2]> = (0..points)
                .map(|p| {
                    let xi = link.length * p as f64 / (points - 1) as f64;
                    let w = k * self.deflection(z, j, xi).0;
                    [origin[0] + c * xi - s * w, origin[1] + s * xi + c * w]
                })
                .collect();
            origin = *line.last().unwrap_or(&origin);
            // The next link starts along this one's tip tangent.
            angle += k * self.deflection(z, j, link.length).1;
            links.push(line);
        }
        (links, origin)
    }
}

/// The frames of `run` on `rig`: one every `speed / fps` s of the run, from its first row.
pub fn animate(rig: &Rig, run: &Run, opts: &AnimateOptions) -> Result<Animation, AnimateError> {
    for (what, v, expected) in [
        ("--fps", opts.fps, "1 to 200 frames per second"),
        ("--speed", opts.speed, "a run-time factor in (0, 100]"),
        ("--exaggerate", opts.exaggerate, "a factor in [0, 1000]"),
    ] {
        let ok = match what {
            "--fps" => (1.0..=200.0).contains(&v),
            "--speed" => v > 0.0 && v <= 100.0,
            _ => (0.0..=1000.0).contains(&v),
        };
        if !ok {
            return Err(AnimateError::Value {
                what,
                value: v.to_string(),
                expected: expected.into(),
            });
        }
    }
    if !(2..=1000).contains(&opts.points) {
        return Err(AnimateError::Value {
            what: "--points",
            value: opts.points.to_string(),
            expected: "2 to 1000 points per link".into(),
        });
    }
    let plant;
    let rig = match plant_modes(rig, run, opts.source) {
        Some(n) => {
            plant = rig.with_modes(n);
            &plant
        }
        None => rig,
    };
    let geo = ArmGeometry::new(rig)?;
    let coords = coordinates(&geo, run, opts.source)?;
    let time = run.time();
    let (Some(&t0), Some(&t1)) = (time.first(), time.last()) else {
        return Err(AnimateError::Empty {
            path: run.path.clone(),
        });
    };
    let step = opts.speed / opts.fps;
    let n = ((t1 - t0) / step).floor() as usize + 1;
    let mut frames = Vec::with_capacity(n);
    let mut row = 0;
    for f in 0..n {
        let t = t0 + f as f64 * step;
        // The last row at or before t (rows are in time order).
        while row + 1 < time.len() && time[row + 1] <= t + 1e-12 {
            row += 1;
        }
        let z = coords.z(row);
        let (links, payload) = geo.pose(&z, opts.points, opts.exaggerate);
        frames.push(Frame {
            t: time[row],
            row,
            links,
            payload,
            tip: coords.tips(row),
        });
    }
    Ok(Animation {
        rig: rig.name.clone(),
        source: opts.source.name().into(),
        exaggerate: opts.exaggerate,
        reach_m: geo.reach(),
        payload_kg: rig.payload,
        fps: opts.fps,
        speed: opts.speed,
        frames,
    })
}

/// A simulated plant may carry more modes than the rig file (`design simulate --plant-modes`):
/// its truth is drawn with as many as its columns hold.
fn plant_modes(rig: &Rig, run: &Run, source: Source) -> Option<usize> {
    if source != Source::Truth || rig.fidelity.beam != model::config::BeamModel::Modal {
        return None;
    }
    let n = run
        .columns
        .iter()
        .filter(|c| c.name.starts_with("true_q1_"))
        .count();
    (n > 0 && n != rig.fidelity.modes_per_link).then_some(n)
}
