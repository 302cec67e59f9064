//! Mode shapes along each link (the seed's Fig. 19.17): the clamped-free basis functions of
//! each link with its tip body, and the arm's coupled modes — the eigenvectors of the
//! linearised undamped system K v = ω² M v — mapped onto each link's displacement
//! W_j(x) = x·θ_j + Σ_k ψ_k(x) q_k (θ_j the joint angle: link 1 from the base, link 2 from
//! link 1's tip tangent, so each curve is the link's shape in its own frame).

use super::{AnalysisError, Plant};
use model::arm::ArmModel;
use model::beam::ClampedFree;
use std::f64::consts::TAU;

/// One shape: its frequency and, per link, the displacement at `x` (normalised: the largest
/// |W| over all links is 1, the tip of the link that moves most is positive).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Shape {
    pub hz: f64,
    /// Per link: displacement at the sample points.
    pub w: Vec<Vec<f64>>,
}

/// The shapes of a plant: positions along each link (m), the clamped basis functions of each
/// link (`clamped[j]`: link j's modes alone) and the arm's coupled elastic modes.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Shapes {
    pub x: Vec<Vec<f64>>,
    pub clamped: Vec<Vec<Shape>>,
    pub coupled: Vec<Shape>,
}

fn normalise(w: &mut [Vec<f64>]) {
    let (mut big, mut sign) = (0.0, 1.0);
    for link in w.iter() {
        if let Some(&t) = link.last() {
            let m = link.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            if m > big {
                big = m;
                sign = if t < 0.0 { -1.0 } else { 1.0 };
            }
        }
    }
    if big > 0.0 {
        for v in w.iter_mut().flatten() {
            *v *= sign / big;
        }
    }
}

/// `points` samples along each link (at least 2).
pub fn shapes(plant: &Plant, points: usize) -> Result<Shapes, AnalysisError> {
    let points = points.max(2);
    let rig = &plant.rig;
    let arm = ArmModel::new(rig)?;
    let x: Vec<Vec<f64>> = arm
        .links
        .iter()
        .map(|l| {
            (0..points)
                .map(|k| l.length * k as f64 / (points - 1) as f64)
                .collect()
        })
        .collect();
    let n_modes = rig.fidelity.modes_per_link;
    let tips = model::modes::tip_bodies(rig, plant.op.payload);
    let mut clamped = Vec::new();
    for ((link, tip), xs) in rig.links.iter().zip(tips).zip(&x) {
        let cf = ClampedFree::new(&link.beam, tip, n_modes)?;
        let hz = cf.hz();
        let mut modes = Vec::new();
        for (i, f) in hz.iter().enumerate() {
            // A clamped link's shape lives on that link alone: one curve.
            let mut w = vec![xs.iter().map(|&xx| cf.eval(i, xx)[0]).collect::<Vec<_>>()];
            normalise(&mut w);
            modes.push(Shape { hz: *f, w });
        }
        clamped.push(modes);
    }
    let (lam, v) = model::linalg::gen_sym_eig(&plant.lin.mass, &plant.lin.stiffness)?;
    let nj = rig.n_joints();
    let mut coupled = Vec::new();
    // The first nj eigenvalues are the joints' rigid (or gravity-pendulum) motions.
    for (k, l) in lam.iter().enumerate().skip(nj) {
        let mut w: Vec<Vec<f64>> = arm
            .links
            .iter()
            .enumerate()
            .map(|(j, link)| {
                x[j].iter()
                    .map(|&xx| {
                        let mut s = xx * v[(j, k)];
                        for q in 0..link.basis.n() {
                            s += link.basis.eval(q, xx)[0] * v[(link.offset + q, k)];
                        }
                        s
                    })
                    .collect()
            })
            .collect();
        normalise(&mut w);
        coupled.push(Shape {
            hz: l.max(0.0).sqrt() / TAU,
            w,
        });
    }
    coupled.truncate(n_modes * nj);
    Ok(Shapes {
        x,
        clamped,
        coupled,
    })
}
