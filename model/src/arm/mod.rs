//! The nonlinear 1DOF/2DOF flexible arm (assumed modes or finite elements, Lagrangian).
//!
//! Generalised coordinates z = [θ_b1, (θ_b2), q_1…, (q_2…)]; x = [z; ż]. Kinematics (planar, angles from
//! the +x axis, gravity along −y in the vertical mounting), second order in the bending (the bent,
//! inextensible link foreshortens): a point at arc length ξ along link j sits at
//! p = O_j + R(α_j)[ξ − ½qᵀG(ξ)q, w_j(ξ)], w_j = ψ_jᵀ q_j, G(ξ) = ∫₀^ξ ψ'ψ'ᵀ ds, with
//! O_1 = 0, α_1 = θ_b1, O_2 = tip of link 1, α_2 = θ_b1 + w_1'(L_1) + θ_b2 (θ_b2 is measured from the
//! tangent at link 1's tip to first order, where the elbow motor sits). The shortening is what makes an axial load
//! (gravity along a hanging or upright link, the centrifugal force) stiffen or soften the bending.
//!
//! Each link's mass is lumped on fixed Gauss points (`beam::Basis::quadrature`), so
//! T = ½ Σ m_g |ṗ_g|² + ½ Σ J_r α̇_r² = ½ żᵀ M(z) ż exactly for that discretised mass, and d'Alembert per
//! point gives M(z) z̈ = −Σ m_g J_gᵀ (J̇_g ż + g e_y) − K q − ∇E4 − D q̇ + Q_joint(u, θ̇), the convective term
//! J̇_g ż = R(α)[−2α̇ẇ − α̇²u − q̇ᵀGq̇, 2α̇u̇ − α̇² w] + (that of O_j), u = ξ − ½qᵀGq, being analytic.
//! Rigid bodies: hub 1 (+ reflected rotor 1) rotates with θ_b1; the elbow motor's mass sits at link 1's
//! tip and its housing rotates with link 1's tip tangent β_1 = θ_b1 + w_1'(L_1); hub 2 rotates with α_2;
//! rotor 2 spins at N_2θ̇_b2 relative to its housing, T = ½J_m2(β̇_1 + N_2θ̇_b2)²; the elbow torque acts on
//! the joint's own angle θ_b2 − w'³/6 (the housing turns with the exact tangent β_1 + w'³/6, w' =
//! w_1'(L_1)), i.e. along e_2 − ½w'²Eψ'(L_1). The bending energy is ½qᵀKq plus the quartic E4 of the
//! centre line's curvature (`curvature`). The payload is a point
//! mass at the last link's tip, so M, the gravity force and the linearisation at a given z are affine in
//! m_p (eq. 19.6); the equilibrium sag, and hence the linearisation at the equilibrium, is not.
//! K = ∫EI ψ''ψ''ᵀ; modal damping ζ_i of the clamped link's modes.
//!
//! The simulation does not visit the points: `inertia` sums them once (m_t, S_x, S, M_ψψ, G_m, T4, …)
//! and `dynamics` (with `shorten`) evaluates M(z), the convective and gravity terms in closed form from those sums (the
//! floating-frame form). `reference` keeps the point-by-point assembly for tests and benchmarks.

mod build;
mod curvature;
mod dynamics;
mod exponential;
pub mod inertia;
mod names;
pub(crate) mod point;
mod reference;
mod rotor;
mod shorten;

pub use dynamics::Workspace;

/// One fixed step of the arm, x ← x(t + h) with u and the disturbance held: the signature of
/// [`ArmModel::rk4_step`] and [`ArmModel::exponential_step`] (false: M lost definiteness).
pub type ArmStep = fn(&ArmModel, &mut Workspace, &mut [f64], &[f64], &[f64], f64) -> bool;
pub use inertia::{FloatingFrame, LinkInertia};
pub use names::state_unit;
pub use rotor::Rotor2;

use crate::actuator::Actuator;
use crate::beam::Basis;

/// One flexible link as the dynamics see it.
#[derive(Debug, Clone)]
pub struct LinkBody {
    pub length: f64,
    /// Half thickness (distance of the gauge surface from the neutral axis), m.
    pub half_thickness: f64,
    pub basis: Basis,
    /// First index of this link's q in z.
    pub offset: usize,
    /// Mass points (ξ, m) along the link, including lumped bodies at the tip (not the payload).
    pub points: Vec<(f64, f64)>,
    /// ψ_k at each point, row-major points × n.
    pub psi: Vec<f64>,
    /// G(ξ) = ∫₀^ξ ψ'ψ'ᵀ at each point (row-major points × n²): the point's axial shortening is ½qᵀGq.
    pub gram: Vec<f64>,
    /// ψ_k(L) and ψ_k'(L), and G(L).
    pub tip_psi: Vec<f64>,
    pub tip_slope: Vec<f64>,
    pub tip_gram: Vec<f64>,
    /// C4 = ∫EI ψ''_a ψ''_b ψ'_c ψ'_d (row-major n⁴, as an n²×n² matrix [ab][cd]) and S = C4 + C4ᵀ:
    /// the quartic bending energy of `curvature`.
    pub curvature: Vec<f64>,
    pub curvature_sym: Vec<f64>,
    /// Indices of z that move points of this link (for sparse accumulation).
    pub active: Vec<usize>,
}

/// A joint as the dynamics see it.
#[derive(Debug, Clone, Copy)]
pub struct JointBody {
    pub actuator: Actuator,
    pub hub_inertia: f64,
}

/// The nonlinear arm: ẋ = f(x, u) and its energy.
#[derive(Debug, Clone)]
pub struct ArmModel {
    pub links: Vec<LinkBody>,
    pub joints: Vec<JointBody>,
    /// Number of generalised coordinates.
    pub ndof: usize,
    /// g along −y (0 horizontal).
    pub gravity: f64,
    /// Payload mass at the last tip, kg.
    pub payload: f64,
    /// Constant rotational-inertia part of M (row-major ndof²).
    pub m_rot: Vec<f64>,
    /// Stiffness K and modal damping D on z (row-major ndof², zero on the joint rows).
    pub k: Vec<f64>,
    pub d: Vec<f64>,
    /// Coulomb/Stribeck friction on, and its smoothing velocity.
    pub friction: bool,
    pub friction_smoothing: f64,
    /// Natural frequencies (rad/s) of each clamped link's basis with its reference tip body.
    pub link_omega: Vec<Vec<f64>>,
    /// Second-order kinematics of the bent link (foreshortening, quartic bending energy, the elbow
    /// torque's direction), or the seed's first-order ones (those terms zero).
    pub second_order: bool,
    /// Rotor 2 of a 2DOF arm (None for 1DOF or without rotor inertia), see `rotor`.
    pub rotor2: Option<Rotor2>,
    /// The links' inertia integrals (floating-frame form of M, convective and gravity terms), built from
    /// `links`, `m_rot` and the joint layout by [`ArmModel::new`].
    pub inertia: FloatingFrame,
}

impl ArmModel {
    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }
    /// Number of states, 2·ndof.
    pub fn n_states(&self) -> usize {
        2 * self.ndof
    }
    /// The same arm without any dissipation: no modal damping, no loop or viscous damping, no friction
    /// (for energy-conservation checks).
    pub fn conservative(&self) -> ArmModel {
        let mut a = self.clone();
        a.d.iter_mut().for_each(|v| *v = 0.0);
        for j in &mut a.joints {
            // Without limits: a saturated drive would brake by its back-EMF.
            j.actuator = j.actuator.unlimited();
            j.actuator.damping = 0.0;
        }
        a.friction = false;
        a
    }
    /// Names of the generalised coordinates z.
    pub fn coordinate_names(&self) -> Vec<String> {
        let mut v: Vec<String> = (1..=self.n_joints())
            .map(|j| format!("theta_b{j}"))
            .collect();
        for (j, l) in self.links.iter().enumerate() {
            v.extend(l.basis.names(j + 1));
        }
        v
    }
    /// Names of the states x = [z; ż].
    pub fn state_names(&self) -> Vec<String> {
        let z = self.coordinate_names();
        let dz: Vec<String> = z.iter().map(|s| format!("d{s}")).collect();
        z.into_iter().chain(dz).collect()
    }
}
