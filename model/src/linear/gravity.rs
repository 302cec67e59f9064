//! The gravity Hessian ∂²V_g/∂z² = g Σ m ∂²p_y/∂z², analytic (for the linearisation and the equilibrium).

use crate::arm::ArmModel;
use crate::arm::point::{Frame, add_hessian_y, eval_point};

impl ArmModel {
    /// ∂²V_g/∂z² at z (row-major ndof²). Zero in the horizontal mounting.
    pub fn gravity_hessian(&self, z: &[f64]) -> Vec<f64> {
        let n = self.ndof;
        let g = self.gravity;
        let mut h = vec![0.0; n * n];
        if g == 0.0 {
            return h;
        }
        let zd = vec![0.0; n];
        let zero = vec![0.0; n];
        let mut ja1 = vec![0.0; n];
        ja1[0] = 1.0;
        let l1 = &self.links[0];
        let n1 = l1.basis.n();
        let f1 = Frame {
            o: [0.0; 2],
            jo: [&zero, &zero],
            ao: [0.0; 2],
            cs: [z[0].cos(), z[0].sin()],
            alpha_dot: 0.0,
            j_alpha: &ja1,
        };
        for (i, &(xi, m)) in l1.points.iter().enumerate() {
            add_hessian_y(
                &f1,
                None,
                xi,
                &l1.psi[i * n1..(i + 1) * n1],
                &l1.gram[i * n1 * n1..(i + 1) * n1 * n1],
                l1.offset,
                z,
                g * m,
                &mut h,
            );
        }
        if self.links.len() == 1 {
            add_hessian_y(
                &f1,
                None,
                l1.length,
                &l1.tip_psi,
                &l1.tip_gram,
                l1.offset,
                z,
                g * self.payload,
                &mut h,
            );
            return h;
        }
        // Link 1's tip: the origin of link 2, with its Jacobian and Hessian.
        let (mut jox, mut joy) = (vec![0.0; n], vec![0.0; n]);
        let (o2, _) = eval_point(
            &f1,
            l1.length,
            &l1.tip_psi,
            &l1.tip_gram,
            l1.offset,
            z,
            &zd,
            &mut jox,
            &mut joy,
        );
        let mut h_o = vec![0.0; n * n];
        add_hessian_y(
            &f1,
            None,
            l1.length,
            &l1.tip_psi,
            &l1.tip_gram,
            l1.offset,
            z,
            1.0,
            &mut h_o,
        );
        let l2 = &self.links[1];
        let n2 = l2.basis.n();
        let mut ja2 = ja1.clone();
        ja2[1] = 1.0;
        let mut alpha = z[0] + z[1];
        for (k, s) in l1.tip_slope.iter().enumerate() {
            ja2[l1.offset + k] = *s;
            alpha += s * z[l1.offset + k];
        }
        let f2 = Frame {
            o: o2,
            jo: [&jox, &joy],
            ao: [0.0; 2],
            cs: [alpha.cos(), alpha.sin()],
            alpha_dot: 0.0,
            j_alpha: &ja2,
        };
        for (i, &(xi, m)) in l2.points.iter().enumerate() {
            add_hessian_y(
                &f2,
                Some(&h_o),
                xi,
                &l2.psi[i * n2..(i + 1) * n2],
                &l2.gram[i * n2 * n2..(i + 1) * n2 * n2],
                l2.offset,
                z,
                g * m,
                &mut h,
            );
        }
        add_hessian_y(
            &f2,
            Some(&h_o),
            l2.length,
            &l2.tip_psi,
            &l2.tip_gram,
            l2.offset,
            z,
            g * self.payload,
            &mut h,
        );
        h
    }

    /// The full symmetric mass matrix M(z) (row-major ndof²).
    pub fn mass_matrix(&self, z: &[f64]) -> Vec<f64> {
        let n = self.ndof;
        let mut ws = crate::arm::Workspace::new(self);
        let zd = vec![0.0; n];
        self.assemble(z, &zd, &mut ws);
        let mut m = ws.m.clone();
        for r in 0..n {
            for c in r + 1..n {
                m[r * n + c] = m[c * n + r];
            }
        }
        m
    }

    /// ∂V_g/∂z at z (the generalised gravity force is its negative).
    pub fn gravity_gradient(&self, z: &[f64]) -> Vec<f64> {
        let mut ws = crate::arm::Workspace::new(self);
        let zd = vec![0.0; self.ndof];
        self.assemble(z, &zd, &mut ws);
        ws.grav.clone()
    }
}
