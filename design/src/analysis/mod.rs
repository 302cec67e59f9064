//! Analysis views of the continuous plant at an operating point: transmission zeros
//! ([`zeros`]), the open-loop frequency response ([`response`]), mode shapes ([`shapes`]) and
//! reduced-order models ([`reduce`]). Everything works on the linearisation
//! ẋ = A x + B u, y = C x (+ D u) of `model::linearize`, or on any [`Ss`] built by hand.
//!
//! ```
//! use design::analysis::{Ss, zeros::zeros};
//! use nalgebra::DMatrix;
//! // G(s) = (s − 1)/((s + 1)(s + 2)): one zero at s = 1 (non-minimum phase).
//! let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
//! let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
//! let c = DMatrix::from_row_slice(1, 2, &[-1.0, 1.0]);
//! let z = zeros(&Ss::new(a, b, c, None).unwrap()).unwrap();
//! assert!((z[0].re - 1.0).abs() < 1e-12 && z.len() == 1);
//! ```

pub mod beam_zero;
pub mod plant;
pub mod reduce;
pub mod response;
pub mod shapes;
pub mod spectral;
pub mod zeros;

pub use plant::{OperatingPointArgs, OutputSet, Plant, PlantArgs};

use crate::lti::LtiError;
use nalgebra::DMatrix;

/// What can go wrong in an analysis.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The rig file or the operating point.
    #[error(transparent)]
    Model(#[from] model::ModelError),
    /// A signal name that the plant does not have.
    #[error("{what} `{name}`: unknown; the plant has {known}")]
    UnknownSignal {
        what: &'static str,
        name: String,
        known: String,
    },
    /// A command-line value outside what is accepted.
    #[error("{what} = {value}: expected {expected}")]
    Value {
        what: &'static str,
        value: String,
        expected: String,
    },
    /// Matrices that do not fit together or are not finite.
    #[error(transparent)]
    Lti(#[from] LtiError),
    /// A numerical procedure that did not converge.
    #[error("numerics: {0}")]
    Numeric(String),
    /// Writing a figure.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// Reading a controller artifact.
    #[error("{path}: {message}")]
    Artifact { path: String, message: String },
}

/// The eigenvalues of A after Osborne's balancing ([`zeros::osborne`]): a stiff FEM model's
/// ‖A‖ ≈ 1e11 costs the unbalanced eigenvalues six digits (ε·‖A‖), balancing gives them back.
pub fn poles(a: &DMatrix<f64>) -> Result<Vec<nalgebra::Complex<f64>>, LtiError> {
    let t = zeros::osborne(a);
    let n = a.nrows();
    crate::lti::poles(&DMatrix::from_fn(n, n, |i, j| a[(i, j)] * t[j] / t[i]))
}

/// A continuous state-space model ẋ = A x + B u, y = C x + D u.
#[derive(Debug, Clone, PartialEq)]
pub struct Ss {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
}

impl Ss {
    /// Checks the dimensions and finiteness; `d = None` is D = 0.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: Option<DMatrix<f64>>,
    ) -> Result<Ss, LtiError> {
        let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
        let d = d.unwrap_or_else(|| DMatrix::zeros(p, m));
        crate::lti::check(&a, "A", n, n)?;
        crate::lti::check(&b, "B", n, m)?;
        crate::lti::check(&c, "C", p, n)?;
        crate::lti::check(&d, "D", p, m)?;
        Ok(Ss { a, b, c, d })
    }
    pub fn states(&self) -> usize {
        self.a.nrows()
    }
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }
    /// The channel from input `i` to output `o`.
    pub fn channel(&self, i: usize, o: usize) -> Ss {
        Ss {
            a: self.a.clone(),
            b: self.b.columns(i, 1).into_owned(),
            c: self.c.rows(o, 1).into_owned(),
            d: DMatrix::from_element(1, 1, self.d[(o, i)]),
        }
    }
}
