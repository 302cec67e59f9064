//! Beam models of one flexible link: exact clamped-free modes (with a tip body) and cubic finite elements,
//! behind one [`Basis`] of shape functions ψ_k(x) so that the arm dynamics treat both alike:
//! w(x, t) = Σ_k ψ_k(x) q_k(t).

pub mod fem;
pub mod modal;
pub mod quad;

pub use fem::FemMesh;
pub use modal::{
    ClampedFree, TipBody, frequency_roots, frequency_roots_with_moment, tip_mass_frequency_equation,
};

/// The shape functions of one link.
#[derive(Debug, Clone, PartialEq)]
pub enum Basis {
    Modal(ClampedFree),
    Fem(FemMesh),
}

impl Basis {
    /// Number of shape functions (generalised coordinates of the link).
    pub fn n(&self) -> usize {
        match self {
            Basis::Modal(m) => m.n(),
            Basis::Fem(f) => f.n(),
        }
    }
    /// [ψ_k, ψ_k', ψ_k'', ψ_k'''] at x.
    pub fn eval(&self, k: usize, x: f64) -> [f64; 4] {
        match self {
            Basis::Modal(m) => m.eval(k, x),
            Basis::Fem(f) => f.eval(k, x),
        }
    }
    /// Quadrature points (x, weight) that integrate products of two shape functions exactly (FEM: one
    /// 4-point rule per element) or to ~1e-10 (modes: 2 + 2n segments for n modes).
    pub fn quadrature(&self, length: f64) -> Vec<(f64, f64)> {
        match self {
            Basis::Modal(m) => quad::composite_gauss4(length, 2 + 2 * m.n()),
            Basis::Fem(f) => quad::composite_gauss4(length, f.elements),
        }
    }
    /// G(x) = ∫₀ˣ ψ'ψ'ᵀ ds (row-major n×n): the axial foreshortening of the bent link at x is ½qᵀG(x)q.
    /// 4-point Gauss rules on the pieces of [0, x] between the element nodes (FEM: exact) or 64
    /// uniform segments of the link (modes: ~1e-14).
    pub fn slope_gram(&self, length: f64, x: f64) -> Vec<f64> {
        let n = self.n();
        let segments = match self {
            Basis::Modal(_) => 64,
            Basis::Fem(f) => f.elements,
        };
        let h = length / segments as f64;
        let mut g = vec![0.0; n * n];
        let mut d = vec![0.0; n];
        let mut a = 0.0;
        for s in 1..=segments {
            if a >= x {
                break;
            }
            let b = (s as f64 * h).min(x);
            for (xq, wq) in quad::composite_gauss4(b - a, 1) {
                for (k, dk) in d.iter_mut().enumerate() {
                    *dk = self.eval(k, a + xq)[1];
                }
                for r in 0..n {
                    for c in 0..n {
                        g[r * n + c] += wq * d[r] * d[c];
                    }
                }
            }
            a = b;
        }
        g
    }
    /// Names of the coordinates of link `j` (1-based): q{j}_{i} for modes, w{j}_{node}/s{j}_{node} for FEM.
    pub fn names(&self, j: usize) -> Vec<String> {
        match self {
            Basis::Modal(m) => (1..=m.n()).map(|i| format!("q{j}_{i}")).collect(),
            Basis::Fem(f) => (0..f.n())
                .map(|k| {
                    if k % 2 == 0 {
                        format!("w{j}_{}", k / 2 + 1)
                    } else {
                        format!("s{j}_{}", k / 2 + 1)
                    }
                })
                .collect(),
        }
    }
}
