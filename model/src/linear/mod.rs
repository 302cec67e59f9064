//! Linearisation at an operating point (θ_b1, θ_b2, payload): the static equilibrium (deflection under
//! gravity and the holding input u0) and the continuous state space of eq. 19.8,
//! ẋ = A x + B u, y_m = C_m x, y_c = C_c x, x = [z; ż], with
//! A = [0 I; −M⁻¹(K + ∂²(E4 + V_g)/∂z²)  −M⁻¹(D + C_joint)], B = [0; M⁻¹ B_u], all at the
//! equilibrium (E4 the quartic bending energy of the sagged link, `arm::curvature`).
//! (Convective terms are quadratic in ż and M⁻¹'s derivative multiplies the zero equilibrium force, so
//! they drop out.) Coulomb friction and stiction are left out of the linear model: at rest their
//! smoothed slope is an artifact of the smoothing, not a damping the controller can rely on.

mod gravity;

use crate::arm::ArmModel;
use crate::config::Rig;
use crate::{ModelError, Signal, sensors};
use nalgebra::{DMatrix, DVector};

/// Where to linearise: joint angles (rad, θ_b1 then θ_b2) and the payload (kg).
#[derive(Debug, Clone, PartialEq)]
pub struct OperatingPoint {
    pub theta: Vec<f64>,
    pub payload: f64,
}

/// The linearised arm.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    pub states: Vec<String>,
    pub inputs: Vec<Signal>,
    pub measurements: Vec<Signal>,
    /// Tip angle of each link, then their rates.
    pub controlled: Vec<Signal>,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c_m: DMatrix<f64>,
    pub c_c: DMatrix<f64>,
    /// Equilibrium state, holding input and measurements there.
    pub x0: DVector<f64>,
    pub u0: DVector<f64>,
    pub y0: DVector<f64>,
    /// Index of each joint's pot in `measurements`.
    pub joint_angle_measurement: Vec<usize>,
    /// Mass and stiffness (K + Hessian of the quartic bending energy and of gravity, + the elbow's
    /// holding torque τ_2w'ψ'ψ'ᵀ on link 1) matrices at the equilibrium, ndof²; both symmetric.
    pub mass: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
}

fn check_op(rig: &Rig, op: &OperatingPoint) -> Result<(), ModelError> {
    let nj = rig.n_joints();
    if op.theta.len() != nj {
        return Err(ModelError::OperatingPoint {
            what: "theta".into(),
            value: format!("{:?}", op.theta),
            expected: format!("{nj} joint angle(s) for {}", rig.name),
        });
    }
    for (j, (t, jn)) in op.theta.iter().zip(&rig.joints).enumerate() {
        if !t.is_finite() || *t < jn.range[0] || *t > jn.range[1] {
            return Err(ModelError::OperatingPoint {
                what: format!("theta_b{}", j + 1),
                value: t.to_string(),
                expected: format!(
                    "within the joint range [{}, {}] rad",
                    jn.range[0], jn.range[1]
                ),
            });
        }
    }
    if !op.payload.is_finite() || op.payload < 0.0 || op.payload > rig.payload_max {
        return Err(ModelError::OperatingPoint {
            what: "payload".into(),
            value: op.payload.to_string(),
            expected: format!("0 ≤ payload ≤ payload_max = {} kg", rig.payload_max),
        });
    }
    Ok(())
}

impl ArmModel {
    /// The static equilibrium with the joints held at `theta`: q solving K q + ∂(E4 + V_g)/∂q = 0
    /// (Newton with the analytic Hessian), and the holding input u0_j = (∂V_g/∂θ_j)/b_u,j. Returns (z0, u0).
    pub fn equilibrium(&self, theta: &[f64]) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
        let n = self.ndof;
        let nj = self.n_joints();
        let nq = n - nj;
        let mut z = vec![0.0; n];
        z[..nj].copy_from_slice(theta);
        let mut last_step = f64::INFINITY;
        for it in 0..60 {
            let g = self.gravity_gradient(&z);
            let h = self.gravity_hessian(&z);
            // The quartic bending energy joins gravity (its gradient and Hessian vanish at q = 0).
            let (g4, h4) = (self.curvature_gradient(&z), self.curvature_hessian(&z));
            let g: Vec<f64> = g.iter().zip(&g4).map(|(a, b)| a + b).collect();
            let h: Vec<f64> = h.iter().zip(&h4).map(|(a, b)| a + b).collect();
            let mut r = DVector::zeros(nq);
            let mut jac = DMatrix::zeros(nq, nq);
            for a in 0..nq {
                let mut s = g[nj + a];
                for c in 0..nq {
                    s += self.k[(nj + a) * n + nj + c] * z[nj + c];
                    jac[(a, c)] = self.k[(nj + a) * n + nj + c] + h[(nj + a) * n + nj + c];
                }
                r[a] = s;
            }
            // The elbow's holding torque τ_2 = ∂V/∂θ_b2 acts along e_2 − ½w'²Eψ'(L_1) (`add_forces`):
            // + τ_2 ½w'² ψ' on link 1's q, differentiated exactly.
            if nj == 2 {
                let l1 = &self.links[0];
                let w1 = self.elbow_tip_slope(&z);
                let t2 = g[1];
                for (a, sa) in l1.tip_slope.iter().enumerate() {
                    let ra = l1.offset - nj + a;
                    r[ra] += 0.5 * w1 * w1 * t2 * sa;
                    for c in 0..nq {
                        jac[(ra, c)] += 0.5 * w1 * w1 * sa * h[n + nj + c];
                    }
                    for (b, sb) in l1.tip_slope.iter().enumerate() {
                        jac[(ra, l1.offset - nj + b)] += t2 * w1 * sa * sb;
                    }
                }
            }
            if nq == 0 {
                break;
            }
            let dq = jac
                .lu()
                .solve(&r)
                .ok_or_else(|| ModelError::Numeric("equilibrium: singular stiffness".into()))?;
            let scale = z[nj..].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            for a in 0..nq {
                z[nj + a] -= dq[a];
            }
            let step = dq.amax();
            // Quadratic convergence down to round-off; stop there.
            if step <= 1e-12 * scale
                || step == 0.0
                || (it > 2 && step >= 0.5 * last_step && step <= 1e-8 * scale)
            {
                break;
            }
            last_step = step;
            if it == 59 {
                return Err(ModelError::Numeric(format!(
                    "equilibrium: Newton did not converge (last step {step:e})"
                )));
            }
        }
        let g = self.gravity_gradient(&z);
        let u0 = (0..nj)
            .map(|j| g[j] / self.joints[j].actuator.torque_gain)
            .collect();
        Ok((z, u0))
    }
}

/// Linearise `rig` (its fidelity; the basis of its nominal payload) at `op`.
pub fn linearize(rig: &Rig, op: &OperatingPoint) -> Result<LinearModel, ModelError> {
    check_op(rig, op)?;
    let mut arm = ArmModel::new(rig)?;
    arm.payload = op.payload;
    linearize_arm(rig, &arm, &op.theta)
}

/// Linearise an already built arm (its current payload) with the joints at `theta`.
pub fn linearize_arm(rig: &Rig, arm: &ArmModel, theta: &[f64]) -> Result<LinearModel, ModelError> {
    let n = arm.ndof;
    let nj = arm.n_joints();
    let (z0, u0) = arm.equilibrium(theta)?;
    let m = DMatrix::from_row_slice(n, n, &arm.mass_matrix(&z0));
    let h = arm.gravity_hessian(&z0);
    let h4 = arm.curvature_hessian(&z0);
    let mut stiff = DMatrix::from_row_slice(n, n, &arm.k)
        + DMatrix::from_row_slice(n, n, &h)
        + DMatrix::from_row_slice(n, n, &h4);
    let mut damp = DMatrix::from_row_slice(n, n, &arm.d);
    let mut bu = DMatrix::zeros(n, nj);
    // Joint j's torque acts along g_j: e_1, and e_2 − ½w'²Eψ'(L_1) for the elbow (`add_forces`).
    let w1 = arm.elbow_tip_slope(&z0);
    for (j, jb) in arm.joints.iter().enumerate() {
        let mut gj = DVector::zeros(n);
        gj[j] = 1.0;
        if j == 1 {
            let l1 = &arm.links[0];
            for (a, s) in l1.tip_slope.iter().enumerate() {
                gj[l1.offset + a] = -0.5 * w1 * w1 * s;
                // −∂(τ_2 g_2)/∂q at the holding torque τ_2 = b_u u0_2.
                for (b, sb) in l1.tip_slope.iter().enumerate() {
                    stiff[(l1.offset + a, l1.offset + b)] +=
                        jb.actuator.torque_gain * u0[1] * w1 * s * sb;
                }
            }
        }
        for r in 0..n {
            damp[(r, j)] += jb.actuator.damping * gj[r];
            bu[(r, j)] = jb.actuator.torque_gain * gj[r];
        }
    }
    let chol = m.clone().cholesky().ok_or_else(|| {
        ModelError::Numeric("mass matrix not positive definite at the equilibrium".into())
    })?;
    let mk = chol.solve(&stiff);
    let md = chol.solve(&damp);
    let mb = chol.solve(&bu);
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let mut b = DMatrix::zeros(2 * n, nj);
    for r in 0..n {
        a[(r, n + r)] = 1.0;
        for c in 0..n {
            a[(n + r, c)] = -mk[(r, c)];
            a[(n + r, n + c)] = -md[(r, c)];
        }
        for c in 0..nj {
            b[(n + r, c)] = mb[(r, c)];
        }
    }
    let c_m = sensors::c_m(rig, arm);
    let c_c = sensors::c_c(arm);
    let mut x0 = DVector::zeros(2 * n);
    for (i, v) in z0.iter().enumerate() {
        x0[i] = *v;
    }
    let y0 = &c_m * &x0;
    Ok(LinearModel {
        states: arm.state_names(),
        inputs: sensors::input_signals(rig),
        measurements: sensors::measurement_signals(rig),
        controlled: sensors::controlled_signals(rig),
        a,
        b,
        c_m,
        c_c,
        x0,
        u0: DVector::from_vec(u0),
        y0,
        joint_angle_measurement: (0..nj).collect(),
        mass: m,
        stiffness: stiff,
    })
}
