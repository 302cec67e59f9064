//! Where a run's generalised coordinates z = [θ_b…, q…] come from: the controller's estimate x̂
//! (every run, simulated or logged) or the simulated plant's truth.

use super::{AnimateError, ArmGeometry};
use crate::run::Run;

/// The columns the frames are drawn from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Source {
    /// The controller's estimate: `xhat_<coordinate>`, tips `yc_tip<j>` (every run).
    Estimate,
    /// The simulated plant: `true_<q>`, tips `true_tip<j>`, θ_bj = tip_j − w_j(L_j)/L_j.
    Truth,
}

impl Source {
    pub fn name(self) -> &'static str {
        match self {
            Source::Estimate => "estimate",
            Source::Truth => "truth",
        }
    }
}

/// z and the tip angles at every row of a run.
pub struct Coordinates<'a> {
    /// Per coordinate of z, its column (None: θ_bj of the truth, derived from the tip).
    z: Vec<Option<&'a [f64]>>,
    tips: Vec<&'a [f64]>,
    /// Per joint, its link's w_j(L_j)/L_j as a row of weights over z (for the derived θ_b).
    tip_w: Vec<Vec<f64>>,
    n_joints: usize,
}

impl Coordinates<'_> {
    /// z at `row`.
    pub fn z(&self, row: usize) -> Vec<f64> {
        let mut z: Vec<f64> = self.z.iter().map(|c| c.map_or(0.0, |c| c[row])).collect();
        for j in 0..self.n_joints {
            if self.z[j].is_none() {
                let bend: f64 = self.tip_w[j].iter().zip(&z).map(|(a, b)| a * b).sum();
                z[j] = self.tips[j][row] - bend;
            }
        }
        z
    }

    /// The run's tip angles at `row`.
    pub fn tips(&self, row: usize) -> Vec<f64> {
        self.tips.iter().map(|c| c[row]).collect()
    }
}

fn column<'a>(run: &'a Run, name: &str, why: &str) -> Result<&'a [f64], AnimateError> {
    run.column(name).ok_or_else(|| AnimateError::Column {
        path: run.path.clone(),
        column: name.into(),
        why: why.into(),
        have: run
            .columns
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
    })
}

/// The columns of `run` that hold z on the geometry's arm, by the model's coordinate names.
pub fn coordinates<'a>(
    geo: &ArmGeometry,
    run: &'a Run,
    source: Source,
) -> Result<Coordinates<'a>, AnimateError> {
    let arm = geo.arm();
    let nj = arm.n_joints();
    let names = arm.coordinate_names();
    let mut z = Vec::with_capacity(names.len());
    let mut tips = Vec::with_capacity(nj);
    let mismatch = "the run's states are not this rig's coordinates (another rig, fidelity or a reduced design?)";
    for (i, name) in names.iter().enumerate() {
        z.push(match source {
            Source::Estimate => Some(column(run, &format!("xhat_{name}"), mismatch)?),
            Source::Truth if i < nj => None,
            Source::Truth => Some(column(
                run,
                &format!("true_{name}"),
                "only a simulated run has the plant's coordinates",
            )?),
        });
    }
    for j in 1..=nj {
        tips.push(match source {
            Source::Estimate => {
                column(run, &format!("yc_tip{j}"), "the controller's tip estimate")?
            }
            Source::Truth => column(
                run,
                &format!("true_tip{j}"),
                "only a simulated run has the true tip",
            )?,
        });
    }
    let tip_w = arm
        .links
        .iter()
        .map(|l| {
            let mut w = vec![0.0; names.len()];
            for k in 0..l.basis.n() {
                w[l.offset + k] = l.basis.eval(k, l.length)[0] / l.length;
            }
            w
        })
        .collect();
    Ok(Coordinates {
        z,
        tips,
        tip_w,
        n_joints: nj,
    })
}
