//! Natural frequencies for `design modes`: each link clamped at its hub (exact modes and FEM), and the
//! whole linearised arm with the hub rotation coupled in.

use crate::ModelError;
use crate::arm::ArmModel;
use crate::beam::{ClampedFree, FemMesh, TipBody};
use crate::config::Rig;
use crate::linalg::gen_sym_eig;
use crate::linear::{OperatingPoint, linearize};
use std::f64::consts::TAU;

/// Frequencies of one link, Hz.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkFrequencies {
    /// Exact clamped-free modes with the link's tip body (frequency equation).
    pub modal_hz: Vec<f64>,
    /// Cubic FEM with `elements` elements, same tip body.
    pub fem_hz: Vec<f64>,
}

/// All frequencies `design modes` reports.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeReport {
    pub links: Vec<LinkFrequencies>,
    /// Elastic modes of the arm at the operating point: joints free to rotate (actuator torque off,
    /// reflected rotor inertia included), undamped; Hz, ascending.
    pub arm_hz: Vec<f64>,
}

/// The tip body each link carries at `payload`: the payload on the last link; for link 1 of a 2DOF arm,
/// the elbow motor, hub 2 and link 2 locked straight with the payload.
pub fn tip_bodies(rig: &Rig, payload: f64) -> Vec<TipBody> {
    let nj = rig.n_joints();
    let mut tips = vec![
        TipBody {
            mass: payload,
            inertia: 0.0
        };
        nj
    ];
    if nj == 2 {
        let b2 = &rig.links[1].beam;
        let (m2, l2) = (b2.mass(), b2.length);
        let e = &rig.joints[1];
        tips[0] = TipBody {
            mass: e.motor.mass + m2 + payload,
            inertia: e.motor.housing_inertia
                + e.hub.inertia
                + m2 * l2 * l2 / 3.0
                + payload * l2 * l2,
        };
    }
    tips
}

/// Frequencies of `rig` at `payload` with the joints at `theta`; `elements` for the FEM column.
pub fn mode_report(
    rig: &Rig,
    theta: &[f64],
    payload: f64,
    elements: usize,
) -> Result<ModeReport, ModelError> {
    let n = rig.fidelity.modes_per_link;
    let mut links = Vec::new();
    for (l, tip) in rig.links.iter().zip(tip_bodies(rig, payload)) {
        let b = &l.beam;
        let modal_hz = ClampedFree::new(b, tip, n)?.hz();
        let mut fem_hz = FemMesh::new(b.length, elements).frequencies(b.ei(), b.rho_a(), tip)?;
        fem_hz.truncate(n);
        links.push(LinkFrequencies { modal_hz, fem_hz });
    }
    let lin = linearize(
        rig,
        &OperatingPoint {
            theta: theta.to_vec(),
            payload,
        },
    )?;
    let (lam, _) = gen_sym_eig(&lin.mass, &lin.stiffness)?;
    let nj = rig.n_joints();
    let mut arm_hz: Vec<f64> = lam
        .iter()
        .skip(nj)
        .map(|l| l.max(0.0).sqrt() / TAU)
        .collect();
    arm_hz.sort_by(f64::total_cmp);
    Ok(ModeReport { links, arm_hz })
}

/// Eigenvalues of the arm's linearisation at θ, with the Coulomb slope added to the joint damping
/// when friction is on (what an explicit integrator must resolve).
fn stiff_eigenvalues(
    rig: &Rig,
    arm: &ArmModel,
    theta: &[f64],
) -> Result<Vec<nalgebra::Complex<f64>>, ModelError> {
    let mut a2 = arm.clone();
    if arm.friction {
        for j in &mut a2.joints {
            j.actuator.damping += j.actuator.stiction / arm.friction_smoothing;
        }
    }
    let lin = crate::linear::linearize_arm(rig, &a2, theta)?;
    Ok(lin.a.complex_eigenvalues().iter().copied().collect())
}

/// The largest |eigenvalue| of the arm's linearisation (rad/s), with the Coulomb slope added to the
/// joint damping when friction is on: what an explicit integrator must resolve.
pub fn stiffest_rate(rig: &Rig, arm: &ArmModel, theta: &[f64]) -> Result<f64, ModelError> {
    let ev = stiff_eigenvalues(rig, arm, theta)?;
    Ok(ev.iter().map(|c| c.norm()).fold(0.0, f64::max))
}

/// h·|λ| allowed for an oscillatory eigenvalue: RK4's numerical damping ratio there is ≈ c⁵/144 = 2e-4
/// (4 % of the smallest structural ζ in the database) and its frequency error ≈ c⁴/120 = 0.05 %.
pub const RK4_OSCILLATORY: f64 = 0.5;
/// h·|λ| allowed for a real or heavily damped eigenvalue (damping ratio ≥ 1/√2: the actuator poles and
/// the friction-smoothing slope): 2.8× inside RK4's stability limit 2.785 on the negative real axis,
/// which leaves room for the joint inertia, and so the pole, to change with the configuration.
pub const RK4_DAMPED: f64 = 1.0;

/// The largest RK4 step (s) that resolves the linearisation at θ: min over its eigenvalues λ of c/|λ|,
/// c = [`RK4_OSCILLATORY`] when −Re λ < |λ|/√2 and [`RK4_DAMPED`] otherwise (∞ if all λ = 0).
pub fn rk4_substep_limit(rig: &Rig, arm: &ArmModel, theta: &[f64]) -> Result<f64, ModelError> {
    let ev = stiff_eigenvalues(rig, arm, theta)?;
    Ok(ev
        .iter()
        .filter(|l| l.norm() > 0.0)
        .map(|l| {
            let damped = -l.re >= l.norm() * std::f64::consts::FRAC_1_SQRT_2;
            let c = if damped { RK4_DAMPED } else { RK4_OSCILLATORY };
            c / l.norm()
        })
        .fold(f64::INFINITY, f64::min))
}
