//! Building the arm from a validated rig.

use super::*;
use crate::ModelError;
use crate::beam::{ClampedFree, FemMesh};
use crate::config::{BeamModel, Kinematics, Rig};
use crate::linalg::gen_sym_eig;
use nalgebra::DMatrix;

impl ArmModel {
    /// The arm of `rig` at its nominal payload. Each link's shape functions are those of the clamped
    /// link carrying its reference tip body: for the last link the nominal payload; for link 1 of a 2DOF
    /// arm the elbow motor, hub 2 and link 2 locked straight with the payload (mass at the tip, inertia
    /// about it). The payload can then change (`payload` field) without changing the basis.
    pub fn new(rig: &Rig) -> Result<ArmModel, ModelError> {
        let second_order = rig.fidelity.kinematics == Kinematics::SecondOrder;
        let nj = rig.n_joints();
        let joints: Vec<JointBody> = rig
            .joints
            .iter()
            .map(|j| JointBody {
                actuator: Actuator::new(&j.motor, rig.fidelity.actuator),
                hub_inertia: j.hub.inertia,
            })
            .collect();

        let tips = crate::modes::tip_bodies(rig, rig.payload);

        let mut links = Vec::with_capacity(nj);
        let mut offset = nj;
        let mut link_omega = Vec::new();
        for (j, link) in rig.links.iter().enumerate() {
            let b = &link.beam;
            let basis = match rig.fidelity.beam {
                BeamModel::Modal => {
                    Basis::Modal(ClampedFree::new(b, tips[j], rig.fidelity.modes_per_link)?)
                }
                BeamModel::Fem { elements } => Basis::Fem(FemMesh::new(b.length, elements)),
            };
            let n = basis.n();
            let mut points: Vec<(f64, f64)> = basis
                .quadrature(b.length)
                .into_iter()
                .map(|(x, w)| (x, b.rho_a() * w))
                .collect();
            if nj == 2 && j == 0 {
                points.push((b.length, rig.joints[1].motor.mass));
            }
            let mut psi = Vec::with_capacity(points.len() * n);
            for &(x, _) in &points {
                for k in 0..n {
                    psi.push(basis.eval(k, x)[0]);
                }
            }
            // First-order kinematics: no shortening, G = 0 (every term it enters vanishes).
            let gram_at = |x: f64| -> Vec<f64> {
                if second_order {
                    basis.slope_gram(b.length, x)
                } else {
                    vec![0.0; n * n]
                }
            };
            let mut gram = Vec::with_capacity(points.len() * n * n);
            for &(x, _) in &points {
                gram.extend(gram_at(x));
            }
            let tip_gram = gram_at(b.length);
            let tip_psi: Vec<f64> = (0..n).map(|k| basis.eval(k, b.length)[0]).collect();
            let tip_slope: Vec<f64> = (0..n).map(|k| basis.eval(k, b.length)[1]).collect();
            // Link 1's points move with θ_b1 and q_1; link 2's with everything (θ_b1, θ_b2, q_1, q_2).
            let active: Vec<usize> = if j == 0 {
                std::iter::once(0).chain(offset..offset + n).collect()
            } else {
                (0..offset + n).collect()
            };
            links.push(LinkBody {
                length: b.length,
                half_thickness: 0.5 * b.thickness,
                basis,
                offset,
                points,
                psi,
                gram,
                curvature: Vec::new(),
                curvature_sym: Vec::new(),
                tip_psi,
                tip_slope,
                tip_gram,
                active,
            });
            offset += n;
        }
        let ndof = offset;

        // Rotational inertias: Σ J_r e_r e_rᵀ with constant rate rows e_r.
        let mut m_rot = vec![0.0; ndof * ndof];
        let mut add_rot = |e: &[f64], jr: f64| {
            for r in 0..ndof {
                for c in 0..ndof {
                    m_rot[r * ndof + c] += jr * e[r] * e[c];
                }
            }
        };
        let mut rotor = None;
        let mut e1 = vec![0.0; ndof];
        e1[0] = 1.0;
        add_rot(
            &e1,
            joints[0].hub_inertia + joints[0].actuator.rotor_inertia,
        );
        if nj == 2 {
            let l1 = &links[0];
            let mut beta1 = e1.clone();
            for (k, s) in l1.tip_slope.iter().enumerate() {
                beta1[l1.offset + k] = *s;
            }
            let mut alpha2 = beta1.clone();
            alpha2[1] = 1.0;
            let mut e2 = vec![0.0; ndof];
            e2[1] = 1.0;
            add_rot(&beta1, rig.joints[1].motor.housing_inertia);
            add_rot(&alpha2, joints[1].hub_inertia);
            // Rotor 2 spins at N θ̇_b2 relative to its housing, which turns with link 1's tip
            // tangent: T = ½J_m(β̇_1 + Nθ̇_b2)² = ½(N²J_m)(θ̇_b2 + β̇_1/N)² (the seed's J₂N₂φ'₁ᵢ(L₁)/μ₁).
            let gear = rig.joints[1].motor.gear_ratio;
            let rotor2: Vec<f64> = e2.iter().zip(&beta1).map(|(e, b)| e + b / gear).collect();
            add_rot(&rotor2, joints[1].actuator.rotor_inertia);
            if joints[1].actuator.rotor_inertia > 0.0 {
                rotor = Some(Rotor2 {
                    reflected: joints[1].actuator.rotor_inertia,
                    gear,
                    r0: rotor2,
                });
            }
        }

        // Stiffness (quadratic and quartic) and modal damping per link.
        let mut curvature = Vec::new();
        let mut k = vec![0.0; ndof * ndof];
        let mut d = vec![0.0; ndof * ndof];
        for (j, (l, link)) in links.iter().zip(&rig.links).enumerate() {
            let b = &link.beam;
            let n = l.basis.n();
            let mut kb = DMatrix::zeros(n, n);
            let mut mb = DMatrix::zeros(n, n);
            let nn = n * n;
            let mut c4 = vec![0.0; nn * nn];
            for (x, w) in l.basis.quadrature(b.length) {
                let e: Vec<[f64; 4]> = (0..n).map(|r| l.basis.eval(r, x)).collect();
                for ab in 0..nn {
                    let kab = b.ei() * w * e[ab / n][2] * e[ab % n][2];
                    for cd in 0..nn {
                        c4[ab * nn + cd] += kab * e[cd / n][1] * e[cd % n][1];
                    }
                }
                for r in 0..n {
                    for c in 0..n {
                        kb[(r, c)] += b.ei() * w * e[r][2] * e[c][2];
                        mb[(r, c)] += b.rho_a() * w * e[r][0] * e[c][0];
                    }
                }
            }
            for r in 0..n {
                for c in 0..n {
                    mb[(r, c)] += tips[j].mass * l.tip_psi[r] * l.tip_psi[c]
                        + tips[j].static_moment
                            * (l.tip_psi[r] * l.tip_slope[c] + l.tip_slope[r] * l.tip_psi[c])
                        + tips[j].inertia * l.tip_slope[r] * l.tip_slope[c];
                }
            }
            let mut c4s = c4.clone();
            for ab in 0..nn {
                for cd in 0..nn {
                    c4s[cd * nn + ab] += c4[ab * nn + cd];
                }
            }
            curvature.push((c4, c4s));
            let (lam, v) = gen_sym_eig(&mb, &kb)?;
            let omega: Vec<f64> = lam.iter().map(|x| x.max(0.0).sqrt()).collect();
            // D = M V diag(2ζω) Vᵀ M (V M-orthonormal): modal damping ζ_i on the clamped link's modes.
            let mv = &mb * &v;
            let diag = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
                n,
                omega.iter().enumerate().map(|(i, w)| 2.0 * b.zeta(i) * w),
            ));
            let db = &mv * diag * mv.transpose();
            for r in 0..n {
                for c in 0..n {
                    k[(l.offset + r) * ndof + l.offset + c] = kb[(r, c)];
                    d[(l.offset + r) * ndof + l.offset + c] = 0.5 * (db[(r, c)] + db[(c, r)]);
                }
            }
            link_omega.push(omega);
        }
        for (l, (c4, c4s)) in links.iter_mut().zip(curvature) {
            if second_order {
                l.curvature = c4;
                l.curvature_sym = c4s;
            } else {
                l.curvature = vec![0.0; c4.len()];
                l.curvature_sym = vec![0.0; c4s.len()];
            }
        }

        let mut j_alpha = vec![e1.clone()];
        if nj == 2 {
            let l1 = &links[0];
            let mut a2 = e1.clone();
            a2[1] = 1.0;
            for (k, s) in l1.tip_slope.iter().enumerate() {
                a2[l1.offset + k] = *s;
            }
            j_alpha.push(a2);
        }
        let inertia = FloatingFrame::new(&links, &j_alpha, &m_rot, ndof);

        Ok(ArmModel {
            links,
            joints,
            ndof,
            gravity: rig.gravity(),
            payload: rig.payload,
            m_rot,
            k,
            d,
            friction: rig.fidelity.friction,
            friction_smoothing: rig.fidelity.friction_smoothing,
            link_omega,
            second_order,
            rotor2: rotor,
            inertia,
        })
    }
}
