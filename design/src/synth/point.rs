//! One grid point: the sampled plant and its LQG controller.

use crate::lti::disturbance::{
    augment_feedback, augment_input_disturbance, augment_noise, pad_cols, pad_rows,
};
use crate::lti::{
    ControllerMatrices, IntegralWeights, LtiError, c2d, closed_loop_matrix, dlqe, dlqr_integral,
    poles,
};
use nalgebra::{Complex, DMatrix, DVector};

/// The discrete plant at one operating point, with its equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantPoint {
    pub a_d: DMatrix<f64>,
    pub b_d: DMatrix<f64>,
    pub c_m: DMatrix<f64>,
    /// Controlled positions (tip angles) and their velocities, one row per joint each.
    pub c_p: DMatrix<f64>,
    pub c_v: DMatrix<f64>,
    pub x0: DVector<f64>,
    pub u0: DVector<f64>,
    pub y0: DVector<f64>,
}

impl PlantPoint {
    /// Zero-order-hold sampling of a continuous model at period `ts`.
    #[allow(clippy::too_many_arguments)]
    pub fn sampled(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c_m: DMatrix<f64>,
        c_p: DMatrix<f64>,
        c_v: DMatrix<f64>,
        x0: DVector<f64>,
        u0: DVector<f64>,
        y0: DVector<f64>,
        ts: f64,
    ) -> Result<PlantPoint, LtiError> {
        let (a_d, b_d) = c2d(a, b, ts)?;
        Ok(PlantPoint {
            a_d,
            b_d,
            c_m,
            c_p,
            c_v,
            x0,
            u0,
            y0,
        })
    }
}

/// What the design needs besides the plant: weights and noise, resolved to the dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub weights: IntegralWeights,
    pub integral: bool,
    /// Noise input matrix G (n×w) and its covariance Q_w (w×w).
    pub g: DMatrix<f64>,
    pub q_w: DMatrix<f64>,
    /// Measurement noise covariance (p×p).
    pub r_v: DMatrix<f64>,
    /// Random-walk intensities of the input disturbances (one per input), or `None` for an
    /// estimator without disturbance states.
    pub q_d: Option<Vec<f64>>,
    /// Sampling period, s (the feedforward's Taylor terms).
    pub ts: f64,
}

/// The designed controller at one grid point. `plant` is the true plant (n states); the
/// controller's state has n̂ = n + n_d entries, the last n_d the input disturbances.
#[derive(Debug, Clone)]
pub struct PointDesign {
    pub plant: PlantPoint,
    /// Disturbance states in the estimator: m with the disturbance model, else 0.
    pub n_d: usize,
    /// n̂×p.
    pub k_est: DMatrix<f64>,
    /// m×n̂: [K_c K_d] with K_d = I under the disturbance model.
    pub k_c: DMatrix<f64>,
    pub k_z: DMatrix<f64>,
    /// n̂×c (zero rows for the disturbances).
    pub n_x: DMatrix<f64>,
    pub n_u: DMatrix<f64>,
    /// The model feedforward's derivative terms, n̂×K·c (zero rows for the disturbances), m×K·c.
    pub ff_x: DMatrix<f64>,
    pub ff_u: DMatrix<f64>,
    /// Poles of the whole loop (plant, filter, feedback, integrator) at the point.
    pub poles: Vec<Complex<f64>>,
    pub rho: f64,
    /// Relative residuals of the LQR and Kalman Riccati solutions.
    pub lqr_residual: f64,
    pub kalman_residual: f64,
}

impl PointDesign {
    /// The controller's own model: the plant, augmented with the input-disturbance states
    /// ([A_d B_d; 0 I], [B_d; 0], [C_m 0], x0 extended with zeros) when n_d > 0.
    pub fn model(&self) -> PlantPoint {
        let p = &self.plant;
        if self.n_d == 0 {
            return p.clone();
        }
        let (a_d, b_d, c_m) = augment_input_disturbance(&p.a_d, &p.b_d, &p.c_m);
        let x0 = p.x0.clone().resize_vertically(p.x0.len() + self.n_d, 0.0);
        PlantPoint {
            a_d,
            b_d,
            c_m,
            c_p: pad_cols(&p.c_p, self.n_d),
            c_v: pad_cols(&p.c_v, self.n_d),
            x0,
            u0: p.u0.clone(),
            y0: p.y0.clone(),
        }
    }

    /// The matrices the runtime holds at this point.
    pub fn controller(&self) -> ControllerMatrices {
        let m = self.model();
        ControllerMatrices {
            a_d: m.a_d,
            b_d: m.b_d,
            c_m: m.c_m,
            c_p: m.c_p,
            k_est: self.k_est.clone(),
            k_c: self.k_c.clone(),
            k_z: self.k_z.clone(),
        }
    }
}

/// Which part of a point's design failed (for messages).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Failure {
    pub stage: &'static str,
    pub error: LtiError,
}

/// Designs LQR (+ integral) and the Kalman filter (on the disturbance-augmented model when
/// `s.q_d` is set) at one point, and the closed loop of the true plant under the controller.
pub fn design_point(plant: PlantPoint, s: &Settings) -> Result<PointDesign, Failure> {
    let lqr = dlqr_integral(
        &plant.a_d, &plant.b_d, &plant.c_p, &plant.c_v, &s.weights, s.integral,
    )
    .map_err(|error| Failure {
        stage: "LQR",
        error,
    })?;
    let m = plant.b_d.ncols();
    let (kf, n_d) = match &s.q_d {
        None => (
            dlqe(&plant.a_d, &s.g, &plant.c_m, &s.q_w, &s.r_v).map_err(|error| Failure {
                stage: "Kalman filter",
                error,
            })?,
            0,
        ),
        Some(q_d) => {
            let (a, _, c) = augment_input_disturbance(&plant.a_d, &plant.b_d, &plant.c_m);
            let q_d = DMatrix::from_diagonal(&DVector::from_column_slice(q_d));
            let (g, q) = augment_noise(&s.g, &s.q_w, &q_d);
            let kf = dlqe(&a, &g, &c, &q, &s.r_v).map_err(|error| Failure {
                stage: "Kalman filter with input-disturbance model (estimator.disturbance_model)",
                error,
            })?;
            (kf, m)
        }
    };
    let ff = feed_forward(&plant.a_d, &plant.b_d, &plant.c_p, s.ts).map_err(|error| Failure {
        stage: "reference feed-forward",
        error,
    })?;
    let k_z = if s.integral {
        lqr.k_z
    } else {
        DMatrix::zeros(m, 0)
    };
    let k_c = if n_d > 0 {
        augment_feedback(&lqr.k_c)
    } else {
        lqr.k_c
    };
    let mut d = PointDesign {
        plant,
        n_d,
        k_est: kf.k_est,
        k_c,
        k_z,
        n_x: pad_rows(&ff.n_x, n_d),
        n_u: ff.n_u,
        ff_x: pad_rows(&ff.ff_x, n_d),
        ff_u: ff.ff_u,
        poles: Vec::new(),
        rho: f64::NAN,
        lqr_residual: lqr.residual,
        kalman_residual: kf.residual,
    };
    let cl = closed_loop_matrix(&d.plant.a_d, &d.plant.b_d, &d.plant.c_m, &d.controller())
        .map_err(|error| Failure {
            stage: "closed loop",
            error,
        })?;
    d.poles = poles(&cl).map_err(|error| Failure {
        stage: "closed loop",
        error,
    })?;
    d.rho = d.poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
    Ok(d)
}

/// Derivatives of a planned reference in the model feedforward (r′ … r⁽⁵⁾): a `move:` is a
/// quintic, exact with 5; an `r2r:` is a septic whose sixth and seventh derivatives are small.
pub const FF_ORDER: usize = 5;

/// The model feedforward of [`ctl::verify::feedforward`]: the static map (N_x, N_u) and the
/// derivative terms [M_1 … M_K], [L_1 … L_K], K = [`FF_ORDER`], of the plant (a_d, b_d, c_p).
pub fn feed_forward(
    a_d: &DMatrix<f64>,
    b_d: &DMatrix<f64>,
    c_p: &DMatrix<f64>,
    ts: f64,
) -> Result<FeedForward, LtiError> {
    let terms = ctl::verify::feedforward::series(a_d, b_d, c_p, ts, FF_ORDER)
        .map_err(|what| LtiError::Singular { what })?;
    let (ff_x, ff_u) = ctl::verify::feedforward::stacked(&terms, 0);
    Ok(FeedForward {
        n_x: terms[0].0.clone(),
        n_u: terms[0].1.clone(),
        ff_x,
        ff_u,
    })
}

/// What [`feed_forward`] computes: n×c, m×c, n×K·c, m×K·c.
#[derive(Debug, Clone)]
pub struct FeedForward {
    pub n_x: DMatrix<f64>,
    pub n_u: DMatrix<f64>,
    pub ff_x: DMatrix<f64>,
    pub ff_u: DMatrix<f64>,
}
