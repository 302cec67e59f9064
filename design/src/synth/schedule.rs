//! Gain schedules over 1–3 axes and their stability certificate.
//!
//! Grid points are ordered row-major over the axes (the last axis varies fastest), as in
//! `ctl::Artifact`. Every point is designed independently, in parallel (rayon). The certificate
//! then checks the closed loop — the true plant linearised *at* the point (without the
//! estimator's disturbance states), the controller matrices
//! interpolated multilinearly from the grid as the runtime does — at every grid point and at every
//! midpoint between neighbours: the points of the grid refined once along each axis (edge
//! midpoints and cell centres), (2N₁−1)(2N₂−1)… points in all.

use super::SynthError;
use super::point::{PlantPoint, PointDesign, Settings, design_point};
use crate::lti::{ControllerMatrices, closed_loop_matrix, spectral_radius};
use ctl::Axis;
use nalgebra::{Complex, DMatrix};
use rayon::prelude::*;

/// A designed schedule with its certificate.
#[derive(Debug, Clone)]
pub struct Schedule {
    pub axes: Vec<Axis>,
    pub points: Vec<PointDesign>,
    pub certificate: Certificate,
}

/// The result of the stability check over grid points and midpoints.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// Largest closed-loop spectral radius found, and where.
    pub worst_rho: f64,
    pub worst_at: Vec<f64>,
    pub worst_is_midpoint: bool,
    /// Points checked: grid points plus midpoints.
    pub checked: usize,
    /// The closed-loop pole of largest modulus over the grid points.
    pub slowest_pole: Complex<f64>,
}

/// `(a=.., b=..)` label of a point.
pub fn label(axes: &[Axis], at: &[f64]) -> String {
    if axes.is_empty() {
        return "(single point)".into();
    }
    let parts: Vec<String> = axes
        .iter()
        .zip(at)
        .map(|(a, v)| format!("{}={v:.4}", a.var.name()))
        .collect();
    format!("({})", parts.join(", "))
}

/// All multi-indices of a grid of the given shape, row-major.
fn multi_indices(shape: &[usize]) -> Vec<Vec<usize>> {
    ctl::verify::certificate::grid_indices(shape).collect()
}

/// Designs every grid point (in parallel) and certifies the schedule. `plant(at)` gives the
/// sampled plant at a point of the axes (grid point or midpoint).
pub fn build_schedule<F>(
    axes: &[Axis],
    settings: &Settings,
    plant: F,
) -> Result<Schedule, SynthError>
where
    F: Fn(&[f64]) -> Result<PlantPoint, SynthError> + Sync,
{
    let shape: Vec<usize> = axes.iter().map(|a| a.grid.len()).collect();
    let grid_idx = multi_indices(&shape);
    let points: Vec<PointDesign> = grid_idx
        .par_iter()
        .map(|idx| {
            let at: Vec<f64> = idx.iter().zip(axes).map(|(&i, a)| a.grid[i]).collect();
            let p = plant(&at)?;
            design_point(p, settings).map_err(|f| SynthError::Numerics {
                at: label(axes, &at),
                stage: f.stage,
                source: f.error,
            })
        })
        .collect::<Result<_, _>>()?;
    let certificate = certify(axes, &points, &plant)?;
    Ok(Schedule {
        axes: axes.to_vec(),
        points,
        certificate,
    })
}

/// Multilinear interpolation of the controllers at the corners `(flat index, weight)`.
pub fn interpolate(points: &[PointDesign], corners: &[(usize, f64)]) -> ControllerMatrices {
    let first = points[corners[0].0].controller();
    let zero = |m: &DMatrix<f64>| DMatrix::zeros(m.nrows(), m.ncols());
    let mut k = ControllerMatrices {
        a_d: zero(&first.a_d),
        b_d: zero(&first.b_d),
        c_m: zero(&first.c_m),
        c_p: zero(&first.c_p),
        k_est: zero(&first.k_est),
        k_c: zero(&first.k_c),
        k_z: zero(&first.k_z),
    };
    for &(i, w) in corners {
        let p = points[i].controller();
        k.a_d += &p.a_d * w;
        k.b_d += &p.b_d * w;
        k.c_m += &p.c_m * w;
        k.c_p += &p.c_p * w;
        k.k_est += &p.k_est * w;
        k.k_c += &p.k_c * w;
        k.k_z += &p.k_z * w;
    }
    k
}

fn certify<F>(axes: &[Axis], points: &[PointDesign], plant: &F) -> Result<Certificate, SynthError>
where
    F: Fn(&[f64]) -> Result<PlantPoint, SynthError> + Sync,
{
    let shape: Vec<usize> = axes.iter().map(|a| a.grid.len()).collect();
    // The same midpoints, with the same interpolation corners, that `rtd` re-certifies.
    let mids = ctl::verify::certificate::midpoints(axes);
    let mid_rho: Vec<(Vec<f64>, f64)> = mids
        .par_iter()
        .map(|ctl::verify::certificate::Midpoint { at, corners }| {
            let at = at.clone();
            let k = interpolate(points, corners);
            let p = plant(&at)?;
            let rho = closed_loop_matrix(&p.a_d, &p.b_d, &p.c_m, &k)
                .and_then(|cl| spectral_radius(&cl))
                .map_err(|e| SynthError::Numerics {
                    at: label(axes, &at),
                    stage: "certificate",
                    source: e,
                })?;
            Ok((at, rho))
        })
        .collect::<Result<_, SynthError>>()?;
    let checked = points.len() + mid_rho.len();
    let grid_all: Vec<(Vec<f64>, f64, bool)> = multi_indices(&shape)
        .iter()
        .zip(points)
        .map(|(idx, p)| {
            (
                idx.iter().zip(axes).map(|(&i, a)| a.grid[i]).collect(),
                p.rho,
                false,
            )
        })
        .chain(mid_rho.into_iter().map(|(at, r)| (at, r, true)))
        .collect();
    let failed = grid_all
        .iter()
        .filter(|(_, r, _)| r.is_nan() || *r >= 1.0)
        .count();
    let (worst_at, worst_rho, worst_is_midpoint) = grid_all
        .into_iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((Vec::new(), 0.0, false));
    if failed > 0 {
        return Err(SynthError::Certificate {
            kind: if worst_is_midpoint {
                "midpoint"
            } else {
                "grid point"
            },
            at: label(axes, &worst_at),
            rho: worst_rho,
            failed,
            checked,
        });
    }
    let slowest_pole = points
        .iter()
        .flat_map(|p| p.poles.iter().copied())
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or(Complex::new(0.0, 0.0));
    Ok(Certificate {
        worst_rho,
        worst_at,
        worst_is_midpoint,
        checked,
        slowest_pole,
    })
}
