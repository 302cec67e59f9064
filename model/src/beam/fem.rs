//! The finite-element beam of §19.4.3 with cubic (Hermite) elements on a uniform mesh of n − 1 = `elements`
//! elements. Nodal basis: deflection w_k and slope w'_k at nodes k = 1..=elements (node 0 is clamped), a
//! well-conditioned equivalent of the seed's curvature basis (both span the same C¹ cubic splines).
//! Element matrices (consistent mass, bending stiffness), h = element length:
//! M_e = ρah/420·[156 22h 54 −13h; 22h 4h² 13h −3h²; 54 13h 156 −22h; −13h −3h² −22h 4h²],
//! K_e = EI/h³·[12 6h −12 6h; 6h 4h² −6h 2h²; −12 −6h 12 −6h; 6h 2h² −6h 4h²].

use super::modal::TipBody;
use crate::ModelError;
use crate::linalg::gen_sym_eig;
use nalgebra::DMatrix;

/// A uniform cubic-Hermite mesh of one clamped link.
#[derive(Debug, Clone, PartialEq)]
pub struct FemMesh {
    pub length: f64,
    pub elements: usize,
}

impl FemMesh {
    pub fn new(length: f64, elements: usize) -> FemMesh {
        FemMesh {
            length,
            elements: elements.max(1),
        }
    }

    /// Number of nodal degrees of freedom, 2·elements.
    pub fn n(&self) -> usize {
        2 * self.elements
    }

    /// Element length h.
    pub fn h(&self) -> f64 {
        self.length / self.elements as f64
    }

    /// [ψ_k, ψ_k', ψ_k'', ψ_k'''] of dof k (2(node−1) = deflection, 2(node−1)+1 = slope) at x.
    pub fn eval(&self, k: usize, x: f64) -> [f64; 4] {
        let h = self.h();
        let node = k / 2 + 1;
        let slope = k % 2 == 1;
        // The dof lives on elements node−1 (as right end) and node (as left end).
        let e = ((x / h).floor() as isize).clamp(0, self.elements as isize - 1) as usize;
        let xi = (x - e as f64 * h) / h;
        let local = if e + 1 == node {
            if slope { 3 } else { 2 }
        } else if e == node {
            if slope { 1 } else { 0 }
        } else {
            return [0.0; 4];
        };
        hermite(local, xi, h)
    }

    /// Frequencies (Hz) of the clamped link with a tip body, from the assembled element matrices.
    pub fn frequencies(&self, ei: f64, rho_a: f64, tip: TipBody) -> Result<Vec<f64>, ModelError> {
        let (m, k) = self.assemble(ei, rho_a, tip);
        let (lam, _) = gen_sym_eig(&m, &k)?;
        Ok(lam
            .iter()
            .map(|l| l.max(0.0).sqrt() / std::f64::consts::TAU)
            .collect())
    }

    /// Global mass and stiffness matrices (clamped node removed), tip body on the last node.
    pub fn assemble(&self, ei: f64, rho_a: f64, tip: TipBody) -> (DMatrix<f64>, DMatrix<f64>) {
        let h = self.h();
        let n = self.n();
        let me = [
            [156.0, 22.0 * h, 54.0, -13.0 * h],
            [22.0 * h, 4.0 * h * h, 13.0 * h, -3.0 * h * h],
            [54.0, 13.0 * h, 156.0, -22.0 * h],
            [-13.0 * h, -3.0 * h * h, -22.0 * h, 4.0 * h * h],
        ];
        let ke = [
            [12.0, 6.0 * h, -12.0, 6.0 * h],
            [6.0 * h, 4.0 * h * h, -6.0 * h, 2.0 * h * h],
            [-12.0, -6.0 * h, 12.0, -6.0 * h],
            [6.0 * h, 2.0 * h * h, -6.0 * h, 4.0 * h * h],
        ];
        let mut m = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        for e in 0..self.elements {
            // Global index of local dof a (node e: 0,1; node e+1: 2,3); node 0 is clamped.
            let g = |a: usize| -> Option<usize> {
                let node = e + a / 2;
                if node == 0 {
                    None
                } else {
                    Some(2 * (node - 1) + a % 2)
                }
            };
            for a in 0..4 {
                for b in 0..4 {
                    if let (Some(i), Some(j)) = (g(a), g(b)) {
                        m[(i, j)] += rho_a * h / 420.0 * me[a][b];
                        k[(i, j)] += ei / h.powi(3) * ke[a][b];
                    }
                }
            }
        }
        m[(n - 2, n - 2)] += tip.mass;
        m[(n - 1, n - 1)] += tip.inertia;
        m[(n - 2, n - 1)] += tip.static_moment;
        m[(n - 1, n - 2)] += tip.static_moment;
        (m, k)
    }
}

/// Hermite function `a` (0: w left, 1: w' left, 2: w right, 3: w' right) and its derivatives at ξ ∈ [0,1].
fn hermite(a: usize, xi: f64, h: f64) -> [f64; 4] {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    match a {
        0 => [
            1.0 - 3.0 * x2 + 2.0 * x3,
            (-6.0 * xi + 6.0 * x2) / h,
            (-6.0 + 12.0 * xi) / (h * h),
            12.0 / h.powi(3),
        ],
        1 => [
            h * (xi - 2.0 * x2 + x3),
            1.0 - 4.0 * xi + 3.0 * x2,
            (-4.0 + 6.0 * xi) / h,
            6.0 / (h * h),
        ],
        2 => [
            3.0 * x2 - 2.0 * x3,
            (6.0 * xi - 6.0 * x2) / h,
            (6.0 - 12.0 * xi) / (h * h),
            -12.0 / h.powi(3),
        ],
        _ => [
            h * (-x2 + x3),
            -2.0 * xi + 3.0 * x2,
            (-2.0 + 6.0 * xi) / h,
            6.0 / (h * h),
        ],
    }
}
