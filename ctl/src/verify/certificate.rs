//! The stability certificate recomputed from an artifact's own matrices.
//!
//! At every grid point the plant is the artifact's model without its disturbance states
//! (`a_d = [A B; 0 I]` → A), the controller the point's matrices: the closed-loop spectral radius
//! must be < 1 and equal the declared `rho` (the design computed it with the same code on the
//! same numbers). At every midpoint of the grid refined once along each axis (edge midpoints and
//! cell centres), plant and controller are both the runtime's multilinear interpolation of the
//! neighbouring points: ρ must be < 1 there too. (The design's own midpoint check used the rig
//! linearised at the midpoint, which the artifact does not carry, so midpoint values are compared
//! with 1, not with the declared certificate.)

use super::closed_loop::{ControllerMatrices, assemble, spectral_radius};
use crate::artifact::{Artifact, Axis, GridPoint, Mat};
use crate::error::CtlError;
use crate::validate::point_label;
use nalgebra::DMatrix;

/// |recomputed − declared| allowed at a grid point: the same arithmetic gives the same bits;
/// this only absorbs a different build's floating-point contraction.
pub const RHO_TOLERANCE: f64 = 1e-9;

/// What the recomputation found.
#[derive(Debug, Clone, PartialEq)]
pub struct Recertified {
    /// Largest ρ over the grid points, and over the midpoints (0 without midpoints).
    pub grid_rho: f64,
    pub midpoint_rho: f64,
    /// Where the largest of the two was found, and whether that is a midpoint.
    pub worst_at: Vec<f64>,
    pub worst_is_midpoint: bool,
    /// Grid points plus midpoints.
    pub checked: usize,
}

fn dm(m: &Mat) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

/// One point's plant (A, B, C_m) and controller, as nalgebra matrices.
struct PointMatrices {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c_m: DMatrix<f64>,
    k: ControllerMatrices,
}

impl PointMatrices {
    fn of(pt: &GridPoint, np: usize, c: usize) -> Self {
        let (a_d, b_d, c_m) = (dm(&pt.a_d), dm(&pt.b_d), dm(&pt.c_m));
        PointMatrices {
            a: a_d.view((0, 0), (np, np)).into_owned(),
            b: b_d.rows(0, np).into_owned(),
            c_m: c_m.columns(0, np).into_owned(),
            k: ControllerMatrices {
                c_p: dm(&pt.c_c).rows(0, c).into_owned(),
                k_est: dm(&pt.k_est),
                k_c: dm(&pt.k_c),
                k_z: dm(&pt.k_z),
                a_d,
                b_d,
                c_m,
            },
        }
    }

    fn scaled_add(&mut self, o: &PointMatrices, w: f64) {
        self.a += &o.a * w;
        self.b += &o.b * w;
        self.c_m += &o.c_m * w;
        let (k, ok) = (&mut self.k, &o.k);
        k.a_d += &ok.a_d * w;
        k.b_d += &ok.b_d * w;
        k.c_m += &ok.c_m * w;
        k.c_p += &ok.c_p * w;
        k.k_est += &ok.k_est * w;
        k.k_c += &ok.k_c * w;
        k.k_z += &ok.k_z * w;
    }

    fn scaled(&self, w: f64) -> PointMatrices {
        let s = |m: &DMatrix<f64>| m * w;
        PointMatrices {
            a: s(&self.a),
            b: s(&self.b),
            c_m: s(&self.c_m),
            k: ControllerMatrices {
                a_d: s(&self.k.a_d),
                b_d: s(&self.k.b_d),
                c_m: s(&self.k.c_m),
                c_p: s(&self.k.c_p),
                k_est: s(&self.k.k_est),
                k_c: s(&self.k.k_c),
                k_z: s(&self.k.k_z),
            },
        }
    }

    fn rho(&self) -> Option<f64> {
        spectral_radius(&assemble(&self.a, &self.b, &self.c_m, &self.k))
    }
}

fn refused(msg: String) -> CtlError {
    CtlError::Certificate(msg)
}

/// The disturbance states must be what the certificate assumes: `[A B; 0 I]`, `[B; 0]`, `[C 0]`.
fn check_disturbance_structure(a: &Artifact, pt: &GridPoint, np: usize) -> Result<(), CtlError> {
    let n = a.states.len();
    if np == n {
        return Ok(());
    }
    let bad = |what: &str| {
        refused(format!(
            "{what} at point {} is not the input-disturbance structure its {} disturbance states declare",
            point_label(a, &pt.at),
            n - np
        ))
    };
    for r in np..n {
        for c in 0..n {
            let want = if r == c { 1.0 } else { 0.0 };
            if pt.a_d.get(r, c) != want {
                return Err(bad("a_d"));
            }
        }
        if (0..pt.b_d.cols).any(|c| pt.b_d.get(r, c) != 0.0) {
            return Err(bad("b_d"));
        }
    }
    for r in 0..np {
        if (0..pt.b_d.cols).any(|c| pt.a_d.get(r, np + c) != pt.b_d.get(r, c)) {
            return Err(bad("a_d (disturbance columns ≠ b_d)"));
        }
    }
    if (0..pt.c_m.rows).any(|r| (np..n).any(|c| pt.c_m.get(r, c) != 0.0)) {
        return Err(bad("c_m"));
    }
    Ok(())
}

/// The closed-loop spectral radius of one grid point whose last `n − np` states are input
/// disturbances (`c` joints); None when the eigenvalues do not converge.
pub fn point_rho(pt: &GridPoint, np: usize, c: usize) -> Option<f64> {
    PointMatrices::of(pt, np, c).rho()
}

/// All multi-indices of a grid of this shape, row-major (the last index fastest).
pub fn grid_indices(shape: &[usize]) -> impl Iterator<Item = Vec<usize>> + '_ {
    let total: usize = shape.iter().product();
    (0..total).map(move |mut i| {
        let mut idx = vec![0; shape.len()];
        for k in (0..shape.len()).rev() {
            idx[k] = i % shape[k];
            i /= shape[k];
        }
        idx
    })
}

/// A point between grid points where the schedule is certified too.
#[derive(Debug, Clone, PartialEq)]
pub struct Midpoint {
    /// The value of each axis there.
    pub at: Vec<f64>,
    /// The grid points (row-major flat index) and weights of the runtime's multilinear
    /// interpolation there: ½ along every axis on which it lies between two grid values.
    pub corners: Vec<(usize, f64)>,
}

/// The midpoints of a schedule: the points of the grid refined once along each axis (edge
/// midpoints and cell centres) that are not grid points, (2N₁−1)(2N₂−1)… − N₁N₂… of them, in
/// row-major order of the refined grid. `design`'s certificate and [`recertify`] both check these.
pub fn midpoints(axes: &[Axis]) -> Vec<Midpoint> {
    let shape: Vec<usize> = axes.iter().map(|ax| ax.grid.len()).collect();
    let fine: Vec<usize> = shape.iter().map(|&k| 2 * k - 1).collect();
    grid_indices(&fine)
        .filter(|f| f.iter().any(|i| i % 2 == 1))
        .map(|f| {
            let odd: Vec<usize> = (0..f.len()).filter(|&k| f[k] % 2 == 1).collect();
            let w = 0.5f64.powi(odd.len() as i32);
            let corners = (0..(1usize << odd.len()))
                .map(|bits| {
                    let flat = f.iter().enumerate().fold(0, |acc, (k, &i)| {
                        // The first odd axis is the most significant bit: corners in
                        // row-major order of the cell (lower neighbour first on every axis).
                        let up = odd
                            .iter()
                            .position(|&o| o == k)
                            .is_some_and(|b| bits >> (odd.len() - 1 - b) & 1 == 1);
                        acc * shape[k] + i / 2 + usize::from(up)
                    });
                    (flat, w)
                })
                .collect();
            let at = f
                .iter()
                .zip(axes)
                .map(|(&i, ax)| {
                    if i % 2 == 0 {
                        ax.grid[i / 2]
                    } else {
                        0.5 * (ax.grid[i / 2] + ax.grid[i / 2 + 1])
                    }
                })
                .collect();
            Midpoint { at, corners }
        })
        .collect()
}

/// Recompute the certificate of a validated artifact ([`crate::validate()`] first: dimensions
/// and grid are assumed consistent).
pub fn recertify(a: &Artifact) -> Result<Recertified, CtlError> {
    let n = a.states.len();
    let np = n - a.disturbance_states;
    let c = a.controlled.len() / 2;
    let mut mats = Vec::with_capacity(a.points.len());
    let mut grid_rho = 0.0f64;
    let mut worst_at = Vec::new();
    for pt in &a.points {
        check_disturbance_structure(a, pt, np)?;
        let m = PointMatrices::of(pt, np, c);
        let label = || point_label(a, &pt.at);
        let rho = m
            .rho()
            .ok_or_else(|| refused(format!("eigenvalues at point {} did not converge", label())))?;
        if rho.is_nan() || rho >= 1.0 {
            return Err(refused(format!(
                "unstable closed loop at point {}: recomputed rho = {rho:.6} (declared {})",
                label(),
                pt.rho
            )));
        }
        if (rho - pt.rho).abs() > RHO_TOLERANCE {
            return Err(refused(format!(
                "point {} declares rho = {} but its matrices give {rho:.12}",
                label(),
                pt.rho
            )));
        }
        if rho > grid_rho || worst_at.is_empty() {
            grid_rho = grid_rho.max(rho);
            worst_at = pt.at.clone();
        }
        mats.push(m);
    }
    if a.worst_rho < grid_rho - RHO_TOLERANCE {
        return Err(refused(format!(
            "worst_rho = {} is below the recomputed grid-point rho {grid_rho:.12}",
            a.worst_rho
        )));
    }
    let mut midpoint_rho = 0.0f64;
    let mut worst_is_midpoint = false;
    let mut checked = a.points.len();
    for Midpoint { at, corners } in midpoints(&a.axes) {
        let mut sum: Option<PointMatrices> = None;
        for (flat, w) in corners {
            match &mut sum {
                None => sum = Some(mats[flat].scaled(w)),
                Some(s) => s.scaled_add(&mats[flat], w),
            }
        }
        let rho = sum.and_then(|s| s.rho()).ok_or_else(|| {
            refused(format!(
                "eigenvalues at midpoint {} did not converge",
                point_label(a, &at)
            ))
        })?;
        if rho.is_nan() || rho >= 1.0 {
            return Err(refused(format!(
                "unstable closed loop at midpoint {}: recomputed rho = {rho:.6} (declared worst {})",
                point_label(a, &at),
                a.worst_rho
            )));
        }
        if rho > midpoint_rho {
            midpoint_rho = rho;
            if rho > grid_rho {
                worst_at = at;
                worst_is_midpoint = true;
            }
        }
        checked += 1;
    }
    Ok(Recertified {
        grid_rho,
        midpoint_rho,
        worst_at,
        worst_is_midpoint,
        checked,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::artifact::AxisVar;

    #[test]
    fn midpoints_are_the_refined_grid_less_the_grid_with_their_cells_corners() {
        let axes = [
            Axis {
                var: AxisVar::Theta2,
                grid: vec![-1.0, 1.0],
            },
            Axis {
                var: AxisVar::Payload,
                grid: vec![0.0, 0.1, 0.3],
            },
        ];
        let m = midpoints(&axes);
        assert_eq!(m.len(), 3 * 5 - 2 * 3);
        // Edge midpoint between (θ=-1, 0.1) and (θ=-1, 0.3): flat indices 1 and 2.
        assert_eq!(m[1].at, vec![-1.0, 0.2]);
        assert_eq!(m[1].corners, vec![(1, 0.5), (2, 0.5)]);
        // Cell centre of the second cell: its four corners, lower first on each axis.
        let centre = m.iter().find(|p| p.at == vec![0.0, 0.2]).unwrap();
        assert_eq!(
            centre.corners,
            vec![(1, 0.25), (2, 0.25), (4, 0.25), (5, 0.25)]
        );
        // Weights sum to one everywhere.
        for p in &m {
            let w: f64 = p.corners.iter().map(|c| c.1).sum();
            assert_eq!(w, 1.0, "{p:?}");
        }
    }
}
