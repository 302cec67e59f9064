//! Checks that an [`Artifact`] is a usable controller: consistent dimensions, finite numbers,
//! strictly increasing grids, a complete grid of points, a stability certificate (every closed-loop
//! spectral radius ρ < 1), a sampling period in [`TS_MIN`]..=[`TS_MAX`], at most
//! [`MAX_GRID_POINTS`] grid points and consistent limits.
//!
//! Every message names the field, the grid point (by its axis values) and the offending value,
//! e.g. `k_c at point (theta_b2=0.52, payload=0.2) has 3 columns, expected 12`.

use crate::artifact::{Artifact, AxisVar, GridPoint, Mat};
use crate::error::CtlError;

/// The largest controller `rtd` runs (its telemetry sample has room for this many; the layout is
/// fixed, docs/telemetry.md): checked here so that `design` never writes a larger one, and before
/// anything is computed from a file's matrices.
pub const MAX_STATES: usize = 64;
pub const MAX_INPUTS: usize = 4;
pub const MAX_MEASUREMENTS: usize = 16;
pub const MAX_JOINTS: usize = 2;
/// Derivatives of a planned reference the feedforward may use (the plans have at most 7).
pub const MAX_FF_ORDER: usize = 8;

/// The dimensions every grid point must agree on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims {
    /// States.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// Measurements.
    pub p: usize,
    /// Joints = controlled positions; `c_c` has 2c rows (positions then velocities).
    pub c: usize,
    /// Integral states: `c` with integral action, 0 without.
    pub cz: usize,
    /// Derivatives of the reference in the model feedforward (0: the static map only).
    pub k: usize,
}

impl Dims {
    /// The dimensions the artifact's signal lists declare.
    pub fn of(a: &Artifact) -> Dims {
        let c = a.controlled.len() / 2;
        Dims {
            n: a.states.len(),
            m: a.inputs.len(),
            p: a.measurements.len(),
            c,
            cz: if a.integral { c } else { 0 },
            k: match a.points.first() {
                Some(pt) if c > 0 => pt.ff_x.cols / c,
                _ => 0,
            },
        }
    }
}

/// The axis a scheduling variable reads its joint angle from (θ_b1 → joint 0, θ_b2 → joint 1).
pub fn axis_joint(var: AxisVar) -> Option<usize> {
    match var {
        AxisVar::Theta1 => Some(0),
        AxisVar::Theta2 => Some(1),
        AxisVar::Payload => None,
    }
}

/// Most grid points a schedule may have (the product of its axes' lengths): each is one LQG
/// synthesis in `design synth` (≈ 0.17 s for the 2DOF vertical rig, certificate midpoints
/// included, on a 2-core machine: 1024 points ≈ 3 min) and ≈ 5 KB of `ctl.bin` (2DOF), and `rtd`
/// checks them all at load. The largest shipped schedule has 135.
pub const MAX_GRID_POINTS: usize = 1024;
/// Shortest sampling period, s: what `rtd`'s loop can keep (10 µs).
pub const TS_MIN: f64 = 1e-5;
/// Longest sampling period, s.
pub const TS_MAX: f64 = 1.0;

/// The number of grid points of axes of these lengths, if it is at most [`MAX_GRID_POINTS`]
/// (checked arithmetic: lengths whose product overflows `usize` are refused, not wrapped to 0).
pub fn grid_points(lengths: impl IntoIterator<Item = usize>) -> Option<usize> {
    lengths
        .into_iter()
        .try_fold(1usize, |acc, n| acc.checked_mul(n))
        .filter(|&n| n <= MAX_GRID_POINTS)
}

fn invalid(msg: String) -> CtlError {
    CtlError::Invalid(msg)
}

/// Human label of a point: `(theta_b2=0.52, payload=0.2)`.
pub fn point_label(a: &Artifact, at: &[f64]) -> String {
    if a.axes.is_empty() {
        return "(single point)".to_string();
    }
    let parts: Vec<String> = a
        .axes
        .iter()
        .zip(at)
        .map(|(ax, v)| format!("{}={}", ax.var.name(), v))
        .collect();
    format!("({})", parts.join(", "))
}

/// Validate the whole artifact; the first problem found is returned.
pub fn validate(a: &Artifact) -> Result<(), CtlError> {
    let d = Dims::of(a);
    check_header_fields(a, d)?;
    check_axes(a, d)?;
    check_limits(a, d)?;
    if let Some(e) = &a.payload_estimator {
        crate::payload::check(e, d)?;
    }
    let shape: Vec<String> = a.axes.iter().map(|ax| ax.grid.len().to_string()).collect();
    // Checked: a product that wrapped to 0 would let an empty `points` through.
    let Some(expected_points) = grid_points(a.axes.iter().map(|ax| ax.grid.len())) else {
        return Err(invalid(format!(
            "schedule grid {} has more than {MAX_GRID_POINTS} points",
            shape.join("×")
        )));
    };
    if a.points.len() != expected_points {
        return Err(invalid(format!(
            "points has {} entries, expected {} (grid {})",
            a.points.len(),
            expected_points,
            if shape.is_empty() {
                "of no axes".to_string()
            } else {
                shape.join("×")
            }
        )));
    }
    let mut max_rho = 0.0f64;
    for (i, pt) in a.points.iter().enumerate() {
        check_point(a, d, i, pt)?;
        max_rho = max_rho.max(pt.rho);
    }
    if !a.worst_rho.is_finite() || a.worst_rho < 0.0 {
        return Err(invalid(format!(
            "stability certificate missing: worst_rho is {}",
            a.worst_rho
        )));
    }
    if a.worst_rho >= 1.0 {
        return Err(invalid(format!(
            "unstable: worst_rho = {} (closed-loop spectral radius must be < 1)",
            a.worst_rho
        )));
    }
    if a.worst_rho < max_rho {
        return Err(invalid(format!(
            "worst_rho = {} is smaller than the largest grid-point rho = {}",
            a.worst_rho, max_rho
        )));
    }
    Ok(())
}

fn check_header_fields(a: &Artifact, d: Dims) -> Result<(), CtlError> {
    if !(a.ts.is_finite() && (TS_MIN..=TS_MAX).contains(&a.ts)) {
        return Err(invalid(format!(
            "ts = {:?} s, expected a sampling period in [{TS_MIN}, {TS_MAX}] s",
            a.ts
        )));
    }
    for (what, got, max) in [
        ("states", d.n, MAX_STATES),
        ("inputs", d.m, MAX_INPUTS),
        ("measurements", d.p, MAX_MEASUREMENTS),
        ("joints", d.c, MAX_JOINTS),
        ("feedforward derivatives", d.k, MAX_FF_ORDER),
    ] {
        if got > max {
            return Err(invalid(format!(
                "{got} {what}, at most {max} (what rtd's telemetry carries)"
            )));
        }
    }
    if d.n == 0 || d.m == 0 || d.p == 0 {
        return Err(invalid(format!(
            "empty dimensions: {} states, {} inputs, {} measurements",
            d.n, d.m, d.p
        )));
    }
    if a.disturbance_states != 0 && a.disturbance_states != d.m || a.disturbance_states >= d.n {
        return Err(invalid(format!(
            "disturbance_states = {}, expected 0 or one per input ({}) and fewer than the {} states",
            a.disturbance_states, d.m, d.n
        )));
    }
    if a.controlled.is_empty() || a.controlled.len() % 2 == 1 {
        return Err(invalid(format!(
            "controlled has {} signals, expected 2 per joint (positions then velocities)",
            a.controlled.len()
        )));
    }
    if a.joint_angle_measurement.len() != d.c {
        return Err(invalid(format!(
            "joint_angle_measurement has {} entries, expected {} (one per joint)",
            a.joint_angle_measurement.len(),
            d.c
        )));
    }
    for (j, &k) in a.joint_angle_measurement.iter().enumerate() {
        if k >= d.p {
            return Err(invalid(format!(
                "joint_angle_measurement[{j}] = {k}, but there are only {} measurements",
                d.p
            )));
        }
    }
    Ok(())
}

fn check_axes(a: &Artifact, d: Dims) -> Result<(), CtlError> {
    if a.axes.len() > 3 {
        return Err(invalid(format!(
            "{} schedule axes, at most 3 are supported",
            a.axes.len()
        )));
    }
    for (i, ax) in a.axes.iter().enumerate() {
        let name = ax.var.name();
        if a.axes[..i].iter().any(|o| o.var == ax.var) {
            return Err(invalid(format!("axis {name} appears twice")));
        }
        if let Some(j) = axis_joint(ax.var)
            && j >= d.c
        {
            return Err(invalid(format!(
                "axis {name} needs joint {} but the artifact has {} joint(s)",
                j + 1,
                d.c
            )));
        }
        if ax.grid.is_empty() {
            return Err(invalid(format!("axis {name} has an empty grid")));
        }
        for (k, &g) in ax.grid.iter().enumerate() {
            if !g.is_finite() {
                return Err(invalid(format!(
                    "axis {name} grid[{k}] = {g} is not finite"
                )));
            }
            if k > 0 && g <= ax.grid[k - 1] {
                return Err(invalid(format!(
                    "axis {name} grid is not strictly increasing: grid[{}] = {}, grid[{k}] = {g}",
                    k - 1,
                    ax.grid[k - 1]
                )));
            }
        }
    }
    Ok(())
}

fn check_vec(field: &str, v: &[f64], len: usize) -> Result<(), CtlError> {
    if v.len() != len {
        return Err(invalid(format!(
            "{field} has {} entries, expected {len}",
            v.len()
        )));
    }
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        return Err(invalid(format!("{field}[{k}] = {} is not finite", v[k])));
    }
    Ok(())
}

/// (lower name, lower values, upper name, upper values, expected length).
type LimitPair<'a> = (&'a str, &'a [f64], &'a str, &'a [f64], usize);

fn check_limits(a: &Artifact, d: Dims) -> Result<(), CtlError> {
    let l = &a.limits;
    let pairs: [LimitPair; 3] = [
        ("limits.u_min", &l.u_min, "limits.u_max", &l.u_max, d.m),
        (
            "limits.joint_min",
            &l.joint_min,
            "limits.joint_max",
            &l.joint_max,
            d.c,
        ),
        ("limits.y_min", &l.y_min, "limits.y_max", &l.y_max, d.p),
    ];
    for (lo_name, lo, hi_name, hi, len) in pairs {
        check_vec(lo_name, lo, len)?;
        check_vec(hi_name, hi, len)?;
        for k in 0..len {
            if lo[k] >= hi[k] {
                return Err(invalid(format!(
                    "{lo_name}[{k}] = {} is not below {hi_name}[{k}] = {}",
                    lo[k], hi[k]
                )));
            }
        }
    }
    // The safe output is 0 V: a range without it can neither hold the arm nor fail safe.
    if let Some(k) = (0..d.m).find(|&k| !(l.u_min[k] <= 0.0 && 0.0 <= l.u_max[k])) {
        return Err(invalid(format!(
            "limits.u_min[{k}] = {} .. limits.u_max[{k}] = {} does not contain 0 V, the safe output",
            l.u_min[k], l.u_max[k]
        )));
    }
    check_vec("limits.rate_max", &l.rate_max, d.c)?;
    if let Some(k) = l.rate_max.iter().position(|&r| r <= 0.0) {
        return Err(invalid(format!(
            "limits.rate_max[{k}] = {} must be > 0",
            l.rate_max[k]
        )));
    }
    Ok(())
}

fn check_mat(
    field: &str,
    label: &str,
    mat: &Mat,
    rows: usize,
    cols: usize,
) -> Result<(), CtlError> {
    if mat.rows != rows {
        return Err(invalid(format!(
            "{field} at point {label} has {} rows, expected {rows}",
            mat.rows
        )));
    }
    if mat.cols != cols {
        return Err(invalid(format!(
            "{field} at point {label} has {} columns, expected {cols}",
            mat.cols
        )));
    }
    if mat.data.len() != rows * cols {
        return Err(invalid(format!(
            "{field} at point {label} has {} entries, expected {rows}×{cols} = {}",
            mat.data.len(),
            rows * cols
        )));
    }
    if let Some(k) = mat.data.iter().position(|x| !x.is_finite()) {
        return Err(invalid(format!(
            "{field}[{},{}] at point {label} = {} is not finite",
            k / cols.max(1),
            k % cols.max(1),
            mat.data[k]
        )));
    }
    Ok(())
}

fn check_point_vec(field: &str, label: &str, v: &[f64], len: usize) -> Result<(), CtlError> {
    check_vec(&format!("{field} at point {label}"), v, len)
}

fn check_point(a: &Artifact, d: Dims, i: usize, pt: &GridPoint) -> Result<(), CtlError> {
    let label = point_label(a, &pt.at);
    if pt.at.len() != a.axes.len() {
        return Err(invalid(format!(
            "points[{i}].at has {} values, expected {} (one per axis)",
            pt.at.len(),
            a.axes.len()
        )));
    }
    // Row-major over the axes, the last axis fastest.
    let mut rem = i;
    for k in (0..a.axes.len()).rev() {
        let len = a.axes[k].grid.len();
        let expected = a.axes[k].grid[rem % len];
        rem /= len;
        if pt.at[k].to_bits() != expected.to_bits() {
            return Err(invalid(format!(
                "points[{i}] is at {label}, but the grid puts {} = {expected} there",
                a.axes[k].var.name()
            )));
        }
    }
    let Dims { n, m, p, c, cz, k } = d;
    let l = label.as_str();
    check_mat("a_d", l, &pt.a_d, n, n)?;
    check_mat("b_d", l, &pt.b_d, n, m)?;
    check_mat("c_m", l, &pt.c_m, p, n)?;
    check_mat("c_c", l, &pt.c_c, 2 * c, n)?;
    check_mat("k_est", l, &pt.k_est, n, p)?;
    check_mat("k_c", l, &pt.k_c, m, n)?;
    check_mat("k_z", l, &pt.k_z, m, cz)?;
    check_mat("n_x", l, &pt.n_x, n, c)?;
    check_mat("n_u", l, &pt.n_u, m, c)?;
    check_mat("ff_x", l, &pt.ff_x, n, k * c)?;
    check_mat("ff_u", l, &pt.ff_u, m, k * c)?;
    check_point_vec("x0", l, &pt.x0, n)?;
    check_point_vec("u0", l, &pt.u0, m)?;
    check_point_vec("y0", l, &pt.y0, p)?;
    if !pt.rho.is_finite() || pt.rho < 0.0 {
        return Err(invalid(format!(
            "rho at point {label} = {} is not a spectral radius",
            pt.rho
        )));
    }
    if pt.rho >= 1.0 {
        return Err(invalid(format!(
            "unstable closed loop at point {label}: rho = {} (must be < 1)",
            pt.rho
        )));
    }
    Ok(())
}
