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
/// the elbow motor (mass and housing), hub 2, rotor 2 and link 2 locked straight with the payload: mass,
/// static moment and inertia about link 1's tip (link 2 and the payload lie beyond it along the tangent).
pub fn tip_bodies(rig: &Rig, payload: f64) -> Vec<TipBody> {
    let nj = rig.n_joints();
    let mut tips = vec![
        TipBody {
            mass: payload,
            ..TipBody::default()
        };
        nj
    ];
    if nj == 2 {
        let b2 = &rig.links[1].beam;
        let (m2, l2) = (b2.mass(), b2.length);
        let e = &rig.joints[1];
        // With θ_b2 locked, rotor 2 turns with the housing (its own inertia, not the reflected one).
        let rotor = crate::actuator::Actuator::new(&e.motor, rig.fidelity.actuator).rotor_inertia
            / (e.motor.gear_ratio * e.motor.gear_ratio);
        tips[0] = TipBody {
            mass: e.motor.mass + m2 + payload,
            static_moment: 0.5 * m2 * l2 + payload * l2,
            inertia: e.motor.housing_inertia
                + e.hub.inertia
                + rotor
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
/// when `coulomb_slope` (what an explicit integrator of the friction must resolve).
fn stiff_eigenvalues(
    rig: &Rig,
    arm: &ArmModel,
    theta: &[f64],
    coulomb_slope: bool,
) -> Result<Vec<nalgebra::Complex<f64>>, ModelError> {
    let mut a2 = arm.clone();
    if coulomb_slope {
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
    let ev = stiff_eigenvalues(rig, arm, theta, arm.friction)?;
    Ok(ev.iter().map(|c| c.norm()).fold(0.0, f64::max))
}

/// h·|λ| allowed for an oscillatory eigenvalue of damping ratio ζ. There RK4's numerical damping
/// ratio is ≈ c⁵/144 and its frequency error ≈ c⁴/120, so c is the largest value whose numerical
/// damping is at most [`NUMERICAL_DAMPING_SHARE`] of ζ, within [0.5, 0.65]. 0.5 (numerical damping
/// 2e-4, frequency error 0.05 %) is the bound for the most lightly damped material in the database
/// (ζ = 0.005); 0.65 caps the frequency error at 0.15 %. The shipped links (ζ ≥ 0.02) get 0.65.
pub fn rk4_oscillatory(zeta: f64) -> f64 {
    (144.0 * NUMERICAL_DAMPING_SHARE * zeta.max(0.0))
        .powf(0.2)
        .clamp(RK4_OSCILLATORY_MIN, RK4_OSCILLATORY_MAX)
}
/// The share of a mode's own damping that RK4 may add by its numerical damping.
pub const NUMERICAL_DAMPING_SHARE: f64 = 0.05;
/// The bounds of [`rk4_oscillatory`].
pub const RK4_OSCILLATORY_MIN: f64 = 0.5;
pub const RK4_OSCILLATORY_MAX: f64 = 0.65;
/// h·|λ| allowed for a real or heavily damped eigenvalue (damping ratio ≥ 1/√2: the actuator poles and
/// the friction-smoothing slope): 2.8× inside RK4's stability limit 2.785 on the negative real axis,
/// which leaves room for the joint inertia, and so the pole, to change with the configuration.
pub const RK4_DAMPED: f64 = 1.0;

/// The largest RK4 step (s) that resolves the linearisation at θ, the Coulomb slope included when
/// friction is on ([`ArmModel::rk4_step`] integrates the friction explicitly).
pub fn rk4_substep_limit(rig: &Rig, arm: &ArmModel, theta: &[f64]) -> Result<f64, ModelError> {
    Ok(substep_limit(&stiff_eigenvalues(
        rig,
        arm,
        theta,
        arm.friction,
    )?))
}

/// The largest step (s) of [`ArmModel::exponential_step`] at θ: that of RK4 for the linearisation
/// without the Coulomb slope, which the step integrates exactly.
pub fn exponential_substep_limit(
    rig: &Rig,
    arm: &ArmModel,
    theta: &[f64],
) -> Result<f64, ModelError> {
    Ok(substep_limit(&stiff_eigenvalues(rig, arm, theta, false)?))
}

/// min over the eigenvalues λ of c/|λ|, with ζ = −Re λ/|λ|: c = [`rk4_oscillatory`]\(ζ) when
/// ζ < 1/√2 and [`RK4_DAMPED`] otherwise (∞ if all λ = 0).
fn substep_limit(ev: &[nalgebra::Complex<f64>]) -> f64 {
    ev.iter()
        .filter(|l| l.norm() > 0.0)
        .map(|l| {
            let zeta = -l.re / l.norm();
            let c = if zeta >= std::f64::consts::FRAC_1_SQRT_2 {
                RK4_DAMPED
            } else {
                rk4_oscillatory(zeta)
            };
            c / l.norm()
        })
        .fold(f64::INFINITY, f64::min)
}
