//! The body of `ctl.bin`: what a controller was designed for, its schedule and its limits.
//!
//! The file format around it (header, CRC-32C, postcard) lives in `format.rs`; the checks in
//! `validate.rs`. All matrices are row-major [`Mat`]s; vectors are plain `Vec<f64>`.

use serde::{Deserialize, Serialize};

/// A dense row-major matrix as stored in the artifact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mat {
    pub rows: usize,
    pub cols: usize,
    /// `rows * cols` entries, row after row.
    pub data: Vec<f64>,
}

impl Mat {
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Mat {
            rows,
            cols,
            data: vec![0.0; rows * cols],
        }
    }
    pub fn get(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.cols + c]
    }

    /// Build from row-major nested rows (all rows must have the same length).
    pub fn from_rows(rows: &[&[f64]]) -> Mat {
        let cols = rows.first().map_or(0, |r| r.len());
        Mat {
            rows: rows.len(),
            cols,
            data: rows.iter().flat_map(|r| r.iter().copied()).collect(),
        }
    }

    /// `s·I` of size n.
    pub fn scaled_identity(n: usize, s: f64) -> Mat {
        let mut a = Mat::zeros(n, n);
        for i in 0..n {
            a.data[i * n + i] = s;
        }
        a
    }

    pub fn set(&mut self, r: usize, c: usize, v: f64) {
        self.data[r * self.cols + c] = v;
    }
}

/// A named signal with its unit (`"rad"`, `"rad/s"`, `"V"`, `"1"` for strain).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Signal {
    pub name: String,
    pub unit: String,
}

/// Which quantity a schedule axis runs over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AxisVar {
    /// Shoulder angle θ_b1 (matters only through gravity, vertical mounting).
    Theta1,
    /// Elbow angle θ_b2 (2DOF).
    Theta2,
    /// Payload mass m_p at the tip, kg.
    Payload,
}

impl AxisVar {
    pub fn name(self) -> &'static str {
        match self {
            AxisVar::Theta1 => "theta_b1",
            AxisVar::Theta2 => "theta_b2",
            AxisVar::Payload => "payload",
        }
    }
}

/// One schedule axis: a strictly increasing grid of its variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub var: AxisVar,
    pub grid: Vec<f64>,
}

/// The controller at one grid point.
///
/// Dimensions: n states, m inputs, p measurements, c controlled positions (one per joint); the
/// controlled outputs `c_c` stack positions then velocities (2c rows). `k_z` is m×c (zero columns
/// when integral action is off: c_z = 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// The value of each axis at this point, in axis order.
    pub at: Vec<f64>,
    pub a_d: Mat,
    pub b_d: Mat,
    pub c_m: Mat,
    pub c_c: Mat,
    /// Kalman data-update gain: x̂(t|t) = x̂(t|t−1) + k_est·(y − y0 − c_m·(x̂(t|t−1) − x0)), n×p.
    pub k_est: Mat,
    /// State feedback, m×n.
    pub k_c: Mat,
    /// Integral gain, m×c_z.
    pub k_z: Mat,
    /// Operating point: state, input and the measurements there.
    pub x0: Vec<f64>,
    pub u0: Vec<f64>,
    pub y0: Vec<f64>,
    /// Reference feed-forward: the equilibrium that puts the controlled positions at r is
    /// x_ref = x0 + n_x·(r − r0), u_ref = u0 + n_u·(r − r0), with r0 = c_p·x0 (n×c and m×c).
    pub n_x: Mat,
    pub n_u: Mat,
    /// Model feedforward of a planned reference's derivatives r′, r″, … r⁽ᴷ⁾ (K = `ff_x.cols / c`,
    /// 0 for none): x_ref += ff_x·[r′; r″; …], u_ref += ff_u·[r′; r″; …], where the stacked vector
    /// holds all joints' first derivatives, then all second ones, … (n×K·c and m×K·c). The terms
    /// are those of [`crate::verify::feedforward`], recomputed and compared at load.
    pub ff_x: Mat,
    pub ff_u: Mat,
    /// Spectral radius of the closed loop (plant, estimator and feedback) at this point.
    pub rho: f64,
}

/// Limits the runtime enforces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// DAC voltage range per input, V.
    pub u_min: Vec<f64>,
    pub u_max: Vec<f64>,
    /// Joint range per joint, rad (reference and measured angle).
    pub joint_min: Vec<f64>,
    pub joint_max: Vec<f64>,
    /// Maximum reference rate per joint, rad/s.
    pub rate_max: Vec<f64>,
    /// Plausible range of every measurement, in its unit; outside it a sample is a fault.
    pub y_min: Vec<f64>,
    pub y_max: Vec<f64>,
}

/// What the controller was designed for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    pub rig: String,
    /// Hex digest of the rig and design configuration text.
    pub config_digest: String,
    /// The physics digest of the rig it was designed for (`model::Rig::physics_digest`), which
    /// the daemon checks against the rig file it is started with; empty for a design from a
    /// user's own model (`design synth --model`), which only an operator override may run.
    pub rig_digest: String,
    pub tool_version: String,
}

/// The whole body of `ctl.bin`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Artifact {
    pub provenance: Provenance,
    /// Sampling period, s.
    pub ts: f64,
    pub states: Vec<String>,
    pub inputs: Vec<Signal>,
    pub measurements: Vec<Signal>,
    /// Controlled outputs: each joint's tip angle, then their velocities.
    pub controlled: Vec<Signal>,
    /// Which measurement carries each joint's angle (for the schedule and joint limits).
    pub joint_angle_measurement: Vec<usize>,
    /// How many of the last states are the estimator's input disturbances (0 or one per input).
    /// The plant is the rest: `a_d = [A B; 0 I]`, `b_d = [B; 0]`, `c_m = [C 0]`, which is how
    /// the certificate is recomputed from the artifact's own matrices (`crate::verify`).
    pub disturbance_states: usize,
    pub integral: bool,
    /// 1 to 3 axes; `points` are ordered row-major over them (the last axis varies fastest).
    pub axes: Vec<Axis>,
    pub points: Vec<GridPoint>,
    pub limits: Limits,
    /// The worst closed-loop spectral radius over grid points and midpoints (the certificate).
    pub worst_rho: f64,
    /// The online payload estimator that drives the payload axis (None: the payload is only set
    /// by hand, [`crate::Controller::set_payload`]).
    pub payload_estimator: Option<PayloadEstimation>,
}

impl Artifact {
    /// The span (first, last) of the schedule's payload axis, kg; None without one.
    pub fn payload_range(&self) -> Option<(f64, f64)> {
        let ax = self.axes.iter().find(|ax| ax.var == AxisVar::Payload)?;
        Some((*ax.grid.first()?, *ax.grid.last()?))
    }
}

/// Parameters of the online payload estimator (see [`crate::payload`] for the method), designed
/// offline by `design synth` from the rig model.
///
/// Signals are normalised before they are filtered: strain by `strain_ref`, joint rates by
/// `rate_ref`, time by `1/omega_ref` (so that the fitted ω² is of order 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PayloadEstimation {
    /// Measurement index of the strain gauge whose signal is fitted (the gauge where the arm's
    /// lowest bending mode with the joints held dominates).
    pub strain: usize,
    /// Measurement indices of the joint rates (tachos) whose derivatives drive the link's base.
    pub rates: Vec<usize>,
    /// Measurement indices of strain gauges on the links below it (2DOF: link 1), whose second
    /// derivatives (the lower link's bending) also drive the link's base.
    pub base_strains: Vec<usize>,
    /// Bandwidth λ of the state-variable filter λ⁴/(s+λ)⁴, rad/s.
    pub filter_bandwidth: f64,
    /// Normalisation of time (rad/s), strain (in the gauge's unit) and joint rates (rad/s).
    pub omega_ref: f64,
    pub strain_ref: f64,
    pub rate_ref: f64,
    /// The mode's ω² (rad²/s²) at each (θ_b2, payload) of `table_theta` × `table_payload`,
    /// row-major (one row of payloads per θ_b2; a single row when `table_theta` is empty), each
    /// row strictly decreasing. `table_payload` (kg) is strictly increasing and spans the
    /// schedule's payload axis.
    pub table_omega2: Vec<f64>,
    pub table_payload: Vec<f64>,
    /// The elbow angles θ_b2 (rad, strictly increasing) of the table's rows; empty: the mode
    /// does not depend on a joint angle (1DOF).
    pub table_theta: Vec<f64>,
    /// Measurement index of θ_b2 (the elbow's pot), read when `table_theta` is not empty.
    pub theta_measurement: usize,
    /// Under gravity the mode's ω² also changes with link 1's angle θ_b1 (the axial load of the
    /// links' weight): ω²(θ_b1) = table_omega2 + s·sin θ_b1 + c·(cos θ_b1 − 1), with s and c of
    /// each entry in `table_tilt_sin` and `table_tilt_cos` (shaped like `table_omega2`). Both
    /// empty: no θ_b1 dependence (horizontal rigs).
    pub table_tilt_sin: Vec<f64>,
    pub table_tilt_cos: Vec<f64>,
    /// Forgetting factor of the least-squares fit per excited sample, in (0, 1].
    pub forgetting: f64,
    /// Initial and largest diagonal of the (normalised) parameter covariance.
    pub p0: f64,
    /// Excitation threshold: the fit advances only while the filtered strain's oscillation
    /// amplitude exceeds this (gauge unit); below it the estimate is held.
    pub excitation_min: f64,
    /// Standard deviation of the payload estimate (kg) at which the confidence is ½.
    pub sigma_ok: f64,
    /// Confidence below which the schedule's payload is held.
    pub conf_min: f64,
    /// Largest rate of change of the scheduled payload, kg/s.
    pub rate_max: f64,
    /// The payload the schedule starts from (the rig's nominal), kg.
    pub start: f64,
}
