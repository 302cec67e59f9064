//! The payload estimator's parameters (`ctl::payload`), designed from the rig model: which gauge
//! and which tachos it reads, the table of the arm's lowest held-joint bending frequency
//! ω₁²(θ_b2, m_p) (from the linearisation at every point: the joint rows and columns of mass and
//! stiffness removed, because the fit takes the measured joint motion as its input) over the
//! elbow's range and the schedule's payload axis, the filter bandwidth, the memory, the
//! excitation threshold from the gauge's noise, the confidence scale and the rate limit.
//!
//! Design file (all optional):
//!
//! ```toml
//! [payload_estimation]
//! enabled = true        # default: on when the schedule has a payload axis and the arm a gauge
//! memory_s = 0.15       # forgetting time of the fit, s of excited motion
//! bandwidth = 1.2       # filter bandwidth λ as a multiple of the highest ω₁ in the table
//! rate_max = 0.5        # largest change of the scheduled payload, payload ranges per s
//! ```

use super::SynthError;
use ctl::{Axis, AxisVar, PayloadEstimation};
use model::Rig;
use model::arm::ArmModel;
use model::linalg::gen_sym_eig;
use nalgebra::DMatrix;
use serde::Deserialize;

/// Points of the ω₁²(θ_b2, m_p) table along each axis.
pub const TABLE_POINTS: usize = 17;
/// Link 1's angle (rad) either side of 0 at which the θ_b1 dependence of the table is sampled.
const TILT_ANGLE: f64 = 0.5;
/// Excitation threshold as a multiple of the gauge's noise standard deviation.
pub const EXCITATION_SIGMAS: f64 = 20.0;
/// Standard deviation of the estimate at which the confidence is ½, fraction of the range.
pub const SIGMA_OK: f64 = 0.02;

/// `[payload_estimation]` as written in the design file.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPayloadEstimation {
    pub enabled: Option<bool>,
    pub memory_s: Option<f64>,
    pub bandwidth: Option<f64>,
    pub rate_max: Option<f64>,
}

/// The validated settings.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimationSettings {
    pub enabled: bool,
    pub memory_s: f64,
    pub bandwidth: f64,
    pub rate_max: f64,
}

impl Default for EstimationSettings {
    fn default() -> Self {
        EstimationSettings {
            enabled: true,
            memory_s: 0.15,
            bandwidth: 1.2,
            rate_max: 0.5,
        }
    }
}

impl RawPayloadEstimation {
    pub fn validate(self, path: &str) -> Result<EstimationSettings, SynthError> {
        let d = EstimationSettings::default();
        let pos = |v: Option<f64>, field: &str, default: f64| match v {
            None => Ok(default),
            Some(x) if x.is_finite() && x > 0.0 => Ok(x),
            Some(x) => Err(SynthError::field(
                path,
                format!("payload_estimation.{field}"),
                x,
                "a finite number > 0",
            )),
        };
        Ok(EstimationSettings {
            enabled: self.enabled.unwrap_or(d.enabled),
            memory_s: pos(self.memory_s, "memory_s", d.memory_s)?,
            bandwidth: pos(self.bandwidth, "bandwidth", d.bandwidth)?,
            rate_max: pos(self.rate_max, "rate_max", d.rate_max)?,
        })
    }
}

/// Held-joint modes of the linearised arm at `theta` with `payload`: the bending dynamics the
/// strain gauges show when the joint motion is given (the estimator measures it), i.e. the
/// eigenpairs of (M_qq, K_qq), the arm's mass and stiffness without the joint rows and columns.
/// Returns (ω² ascending, M_qq-orthonormal mode shapes as columns, the linear model).
fn held_joint_modes(
    rig: &Rig,
    arm: &ArmModel,
    theta: &[f64],
) -> Result<(Vec<f64>, DMatrix<f64>, model::LinearModel), SynthError> {
    let lin = model::linear::linearize_arm(rig, arm, theta).map_err(|e| {
        SynthError::Model(format!(
            "payload table: linearisation at θ {theta:?}, {} kg: {e}",
            arm.payload
        ))
    })?;
    let (n, nj) = (lin.mass.nrows(), rig.n_joints());
    let mq = lin.mass.view((nj, nj), (n - nj, n - nj)).into_owned();
    let kq = lin.stiffness.view((nj, nj), (n - nj, n - nj)).into_owned();
    let (w2, v) = gen_sym_eig(&mq, &kq)
        .map_err(|e| SynthError::Model(format!("payload table: held-joint modes: {e}")))?;
    Ok((w2, v, lin))
}

/// ω₁² (rad²/s²) of the arm's lowest bending mode with the joints held, at elbow angle `theta2`
/// (ignored for 1DOF) and `payload`: the frequency the estimator fits.
pub fn omega2(rig: &Rig, theta2: f64, payload: f64) -> Result<f64, SynthError> {
    let mut arm = ArmModel::new(rig).map_err(|e| SynthError::Model(e.to_string()))?;
    arm.payload = payload;
    let (w2, _, _) = held_joint_modes(rig, &arm, &joint_angles(rig, theta2))?;
    Ok(w2[0])
}

/// θ = (0, θ_b2) for 2DOF, (0) for 1DOF.
fn joint_angles(rig: &Rig, theta2: f64) -> Vec<f64> {
    let mut th = vec![0.0; rig.n_joints()];
    if th.len() > 1 {
        th[1] = theta2;
    }
    th
}

/// The gauge (measurement index) whose response to joint accelerations the lowest held-joint
/// mode dominates most: for each gauge g and mode k, |c_g·φ_k|·Σ_j|φ_kᵀ·M_qθ_j| (strain per unit
/// joint acceleration above the mode's resonance, what the fitted s̈ sees), mode 1's share of
/// the sum over the modes. At the operating point θ = 0, `payload`.
fn fitted_gauge(rig: &Rig, arm: &ArmModel) -> Result<usize, SynthError> {
    let (_, v, lin) = held_joint_modes(rig, arm, &joint_angles(rig, 0.0))?;
    let (n, nj) = (lin.mass.nrows(), rig.n_joints());
    let nq = n - nj;
    let gamma: Vec<f64> = (0..nq)
        .map(|k| {
            (0..nj)
                .map(|j| {
                    (0..nq)
                        .map(|a| v[(a, k)] * lin.mass[(nj + a, j)])
                        .sum::<f64>()
                        .abs()
                })
                .sum()
        })
        .collect();
    let mut best = (2 * nj, f64::NEG_INFINITY);
    for g in 2 * nj..lin.c_m.nrows() {
        let part: Vec<f64> = (0..nq)
            .map(|k| {
                let c: f64 = (0..nq).map(|a| lin.c_m[(g, nj + a)] * v[(a, k)]).sum();
                c.abs() * gamma[k]
            })
            .collect();
        let share = part[0] / part.iter().sum::<f64>().max(f64::MIN_POSITIVE);
        if share > best.1 {
            best = (g, share);
        }
    }
    Ok(best.0)
}

/// The estimator for `rig` over the payload axis of `axes` at period `ts`; None when disabled,
/// when the schedule has no payload axis or the arm has no strain gauge.
pub fn payload_estimation(
    rig: &Rig,
    s: &EstimationSettings,
    axes: &[Axis],
    ts: f64,
    rate_max: &[f64],
) -> Result<Option<PayloadEstimation>, SynthError> {
    let Some(axis) = axes.iter().find(|a| a.var == AxisVar::Payload) else {
        return Ok(None);
    };
    let nj = rig.n_joints();
    let gauges: usize = rig.links.iter().map(|l| l.strain_gauges.len()).sum();
    if !s.enabled || gauges == 0 || axis.grid.len() < 2 {
        return Ok(None);
    }
    let (lo, hi) = (axis.grid[0], axis.grid[axis.grid.len() - 1]);
    let table_payload: Vec<f64> = (0..TABLE_POINTS)
        .map(|k| lo + (hi - lo) * k as f64 / (TABLE_POINTS - 1) as f64)
        .collect();
    // 2DOF: the held-joint modes change with the elbow angle (link 2's mass seen by link 1).
    let table_theta: Vec<f64> = if nj > 1 {
        let [a, b] = rig.joints[1].range;
        (0..TABLE_POINTS)
            .map(|k| a + (b - a) * k as f64 / (TABLE_POINTS - 1) as f64)
            .collect()
    } else {
        Vec::new()
    };
    let mut arm = ArmModel::new(rig).map_err(|e| SynthError::Model(e.to_string()))?;
    let start = rig.payload.clamp(lo, hi);
    arm.payload = start;
    let strain = fitted_gauge(rig, &arm)?;
    let rows: Vec<f64> = if table_theta.is_empty() {
        vec![0.0]
    } else {
        table_theta.clone()
    };
    let mut table_omega2 = Vec::with_capacity(rows.len() * TABLE_POINTS);
    // Under gravity the links' axial load makes ω² depend on θ_b1 too: fitted per entry as
    // s·sin θ_b1 + c·(cos θ_b1 − 1) from ±TILT_ANGLE (the first harmonic of a load ∝ sin θ_b1 and
    // of a sag ∝ cos θ_b1).
    let tilted = rig.gravity() != 0.0;
    let (mut tilt_sin, mut tilt_cos) = (Vec::new(), Vec::new());
    for &th in &rows {
        for &m in &table_payload {
            arm.payload = m;
            let mut angles = joint_angles(rig, th);
            let (w2, _, _) = held_joint_modes(rig, &arm, &angles)?;
            table_omega2.push(w2[0]);
            if tilted {
                let mut at = |t1: f64| {
                    angles[0] = t1;
                    held_joint_modes(rig, &arm, &angles).map(|(w, _, _)| w[0])
                };
                let (up, down) = (at(TILT_ANGLE)?, at(-TILT_ANGLE)?);
                tilt_sin.push((up - down) / (2.0 * TILT_ANGLE.sin()));
                tilt_cos.push((up + down - 2.0 * w2[0]) / (2.0 * (TILT_ANGLE.cos() - 1.0)));
            }
        }
    }
    let (w_hi, w_lo) = (
        table_omega2.iter().copied().fold(0.0, f64::max).sqrt(),
        table_omega2
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .sqrt(),
    );
    // The gauge's noise and quantisation, as the Kalman filters are designed with.
    let noise = super::rig::sensor_variances(rig)[strain].sqrt();
    let range = hi - lo;
    Ok(Some(PayloadEstimation {
        strain,
        rates: (nj..2 * nj).collect(),
        // The joints' accelerations are the whole drive of the held-joint modes: no gauge of
        // another link is needed (nor wanted: its second derivative is noisy).
        base_strains: Vec::new(),
        filter_bandwidth: s.bandwidth * w_hi,
        omega_ref: (w_hi * w_lo).sqrt(),
        strain_ref: EXCITATION_SIGMAS * noise,
        rate_ref: rate_max.iter().copied().fold(0.0, f64::max).max(1e-3),
        table_omega2,
        table_payload,
        table_theta,
        theta_measurement: if nj > 1 { 1 } else { 0 },
        table_tilt_sin: tilt_sin,
        table_tilt_cos: tilt_cos,
        forgetting: 1.0 - ts / s.memory_s.max(ts),
        p0: 1e4,
        excitation_min: EXCITATION_SIGMAS * noise,
        sigma_ok: SIGMA_OK * range,
        conf_min: 0.5,
        rate_max: s.rate_max * range,
        start,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::beam::ClampedFree;
    use std::f64::consts::TAU;

    fn rig(name: &str) -> Rig {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../configs")
            .join(name);
        model::load_rig(&path).unwrap()
    }

    fn estimator(rig: &Rig) -> PayloadEstimation {
        let axes = [Axis {
            var: AxisVar::Payload,
            grid: vec![0.0, 0.125, 0.25],
        }];
        let s = EstimationSettings::default();
        payload_estimation(rig, &s, &axes, 1e-3, &[2.0, 2.0])
            .unwrap()
            .unwrap()
    }

    /// With one joint held, the arm's lowest mode is the link clamped at its hub carrying the
    /// payload: the table agrees with the exact clamped-free frequency (up to the assumed-modes
    /// basis' Ritz error, an upper bound).
    #[test]
    fn one_dof_table_is_the_clamped_link_with_its_payload() {
        let r = rig("rig1dof-horizontal.toml");
        for m in [0.0, 0.1, 0.25] {
            let tip = model::modes::tip_bodies(&r, m)[0];
            let exact = (TAU * ClampedFree::new(&r.links[0].beam, tip, 1).unwrap().hz()[0]).powi(2);
            let table = omega2(&r, 0.0, m).unwrap();
            assert!(
                table >= exact * (1.0 - 1e-9) && table <= exact * 1.01,
                "{m} kg: table {table}, exact {exact}"
            );
        }
    }

    /// 2DOF: the table's rows mirror in θ_b2 (a horizontal arm bent left or right is the same
    /// structure), ω² falls with the payload in every row, and the fitted gauge is link 1's outer
    /// one (sg1_2), where the lowest held-joint mode dominates.
    #[test]
    fn two_dof_table_is_symmetric_in_the_elbow_angle_and_fits_link_1() {
        let r = rig("rig2dof-horizontal.toml");
        let e = estimator(&r);
        let np = e.table_payload.len();
        let rows: Vec<&[f64]> = e.table_omega2.chunks(np).collect();
        assert_eq!(rows.len(), e.table_theta.len());
        for (k, row) in rows.iter().enumerate() {
            let mirror = rows[rows.len() - 1 - k];
            for (a, b) in row.iter().zip(mirror) {
                assert!((a - b).abs() <= 1e-6 * a, "row {k}: {a} vs {b}");
            }
            assert!(row.windows(2).all(|w| w[1] < w[0]), "row {k}: {row:?}");
        }
        assert_eq!(e.theta_measurement, 1);
        assert_eq!(
            e.strain, 5,
            "sg1_2 is measurement 5 (pots, tachos, sg1_1, sg1_2, …)"
        );
        assert!(e.base_strains.is_empty());
        let r1 = rig("rig1dof-horizontal.toml");
        assert_eq!(estimator(&r1).strain, 2, "1DOF: the root gauge sg1_1");
    }
}
