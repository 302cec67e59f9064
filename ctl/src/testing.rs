//! Hand-built artifacts of given dimensions, for tests here and in other crates.
//!
//! The defaults make a valid, stable, do-nothing controller: a_d = 0.5·I, b_d = 0.1, c_m and
//! c_c pick states, all gains, feed-forward and the operating point zero, ρ = 0.5 everywhere,
//! wide limits. Customise each point with [`ArtifactBuilder::point`]; the closure sees the point's
//! axis values.

use crate::artifact::{
    Artifact, Axis, AxisVar, GridPoint, Limits, Mat, PayloadEstimation, Provenance, Signal,
};

type PointFn = Box<dyn Fn(&[f64], &mut GridPoint)>;

/// Builder of a valid [`Artifact`] with n states, m inputs, p measurements and c joints.
pub struct ArtifactBuilder {
    n: usize,
    m: usize,
    p: usize,
    c: usize,
    ts: f64,
    integral: bool,
    axes: Vec<Axis>,
    point_fns: Vec<PointFn>,
    limits: Option<Limits>,
    payload_estimator: Option<PayloadEstimation>,
}

impl ArtifactBuilder {
    pub fn new(n: usize, m: usize, p: usize, c: usize) -> Self {
        ArtifactBuilder {
            n,
            m,
            p,
            c,
            ts: 0.01,
            integral: true,
            axes: Vec::new(),
            point_fns: Vec::new(),
            limits: None,
            payload_estimator: None,
        }
    }

    /// Give the artifact a payload estimator (see [`payload_estimation`]).
    pub fn payload_estimator(mut self, p: PayloadEstimation) -> Self {
        self.payload_estimator = Some(p);
        self
    }

    pub fn ts(mut self, ts: f64) -> Self {
        self.ts = ts;
        self
    }

    pub fn integral(mut self, on: bool) -> Self {
        self.integral = on;
        self
    }

    /// Add a schedule axis (in order; points are row-major, the last axis fastest).
    pub fn axis(mut self, var: AxisVar, grid: &[f64]) -> Self {
        self.axes.push(Axis {
            var,
            grid: grid.to_vec(),
        });
        self
    }

    /// Customise every point; closures run in the order added.
    pub fn point(mut self, f: impl Fn(&[f64], &mut GridPoint) + 'static) -> Self {
        self.point_fns.push(Box::new(f));
        self
    }

    pub fn limits(mut self, l: Limits) -> Self {
        self.limits = Some(l);
        self
    }

    /// The default limits for these dimensions: ±10 V, ±π rad, 1 rad/s, measurements ±100.
    pub fn default_limits(&self) -> Limits {
        let pi = std::f64::consts::PI;
        Limits {
            u_min: vec![-10.0; self.m],
            u_max: vec![10.0; self.m],
            joint_min: vec![-pi; self.c],
            joint_max: vec![pi; self.c],
            rate_max: vec![1.0; self.c],
            y_min: vec![-100.0; self.p],
            y_max: vec![100.0; self.p],
        }
    }

    fn default_point(&self, at: Vec<f64>) -> GridPoint {
        let (n, m, p, c) = (self.n, self.m, self.p, self.c);
        let cz = if self.integral { c } else { 0 };
        let mut c_m = Mat::zeros(p, n);
        for k in 0..p {
            c_m.set(k, k % n, 1.0);
        }
        let mut c_c = Mat::zeros(2 * c, n);
        for j in 0..c {
            c_c.set(j, j % n, 1.0);
            c_c.set(c + j, (c + j) % n, 1.0);
        }
        GridPoint {
            at,
            a_d: Mat::scaled_identity(n, 0.5),
            b_d: Mat {
                rows: n,
                cols: m,
                data: vec![0.1; n * m],
            },
            c_m,
            c_c,
            k_est: Mat::zeros(n, p),
            k_c: Mat::zeros(m, n),
            k_z: Mat::zeros(m, cz),
            x0: vec![0.0; n],
            u0: vec![0.0; m],
            y0: vec![0.0; p],
            n_x: Mat::zeros(n, c),
            n_u: Mat::zeros(m, c),
            ff_x: Mat::zeros(n, 0),
            ff_u: Mat::zeros(m, 0),
            rho: 0.5,
        }
    }

    /// The artifact; `worst_rho` is the largest point ρ.
    pub fn build(&self) -> Artifact {
        let count: usize = self.axes.iter().map(|a| a.grid.len()).product();
        let mut points = Vec::with_capacity(count);
        for i in 0..count {
            let mut at = vec![0.0; self.axes.len()];
            let mut rem = i;
            for k in (0..self.axes.len()).rev() {
                let g = &self.axes[k].grid;
                at[k] = g[rem % g.len()];
                rem /= g.len();
            }
            let mut pt = self.default_point(at.clone());
            for f in &self.point_fns {
                f(&at, &mut pt);
            }
            points.push(pt);
        }
        let worst_rho = points.iter().map(|p| p.rho).fold(0.0, f64::max);
        let sig = |name: String, unit: &str| Signal {
            name,
            unit: unit.to_string(),
        };
        Artifact {
            provenance: Provenance {
                rig: "test".to_string(),
                config_digest: "0".repeat(16),
                rig_digest: String::new(),
                tool_version: "testing".to_string(),
            },
            ts: self.ts,
            states: (0..self.n).map(|i| format!("x{i}")).collect(),
            inputs: (0..self.m).map(|i| sig(format!("u{i}"), "V")).collect(),
            measurements: (0..self.p).map(|i| sig(format!("y{i}"), "rad")).collect(),
            controlled: (0..self.c)
                .map(|j| sig(format!("theta_t{}", j + 1), "rad"))
                .chain((0..self.c).map(|j| sig(format!("omega_t{}", j + 1), "rad/s")))
                .collect(),
            joint_angle_measurement: (0..self.c)
                .map(|j| j.min(self.p.saturating_sub(1)))
                .collect(),
            disturbance_states: 0,
            integral: self.integral,
            axes: self.axes.clone(),
            points,
            limits: self.limits.clone().unwrap_or_else(|| self.default_limits()),
            worst_rho,
            payload_estimator: self.payload_estimator.clone(),
        }
    }
}

/// Payload-estimator parameters for hand-built artifacts: strain measurement `strain`, joint-rate
/// measurements `rates`, the mode's ω² (decreasing) at the payloads of `table_payload` (one row,
/// independent of θ_b2), a 1 s
/// memory at period `ts`, starting at the first payload of the table.
pub fn payload_estimation(
    strain: usize,
    rates: &[usize],
    table_payload: &[f64],
    table_omega2: &[f64],
    ts: f64,
) -> PayloadEstimation {
    let omega_ref = (table_omega2[0] * table_omega2[table_omega2.len() - 1])
        .sqrt()
        .sqrt();
    let range = table_payload[table_payload.len() - 1] - table_payload[0];
    PayloadEstimation {
        strain,
        rates: rates.to_vec(),
        base_strains: Vec::new(),
        filter_bandwidth: 2.0 * table_omega2[0].sqrt(),
        omega_ref,
        strain_ref: 1.0,
        rate_ref: 1.0,
        table_omega2: table_omega2.to_vec(),
        table_payload: table_payload.to_vec(),
        table_theta: Vec::new(),
        theta_measurement: 0,
        table_tilt_sin: Vec::new(),
        table_tilt_cos: Vec::new(),
        forgetting: 1.0 - ts,
        p0: 1e4,
        excitation_min: 0.01,
        sigma_ok: 0.02 * range,
        conf_min: 0.5,
        rate_max: range,
        start: table_payload[0],
    }
}

/// Makes a hand-built artifact one that `rtd` may run on `rig`: the rig's name, physics digest,
/// signal names and joint-angle channels, and every limit narrowed into the rig's envelope
/// (dimensions must already match the rig's).
pub fn fit_to_rig(a: &mut Artifact, rig: &model::config::Rig) {
    a.provenance.rig = rig.name.clone();
    a.provenance.rig_digest = rig.physics_digest();
    let sig = |s: model::Signal| Signal {
        name: s.name,
        unit: s.unit,
    };
    a.measurements = model::sensors::measurement_signals(rig)
        .into_iter()
        .map(sig)
        .collect();
    a.inputs = model::sensors::input_signals(rig)
        .into_iter()
        .map(sig)
        .collect();
    a.joint_angle_measurement = (0..rig.n_joints()).collect();
    let e = rig.envelope();
    let l = &mut a.limits;
    let narrow = |v: &mut Vec<f64>, bound: &[f64], upper: bool| {
        for (x, b) in v.iter_mut().zip(bound) {
            *x = if upper { x.min(*b) } else { x.max(*b) };
        }
    };
    narrow(&mut l.u_min, &e.u_min, false);
    narrow(&mut l.u_max, &e.u_max, true);
    narrow(&mut l.joint_min, &e.joint_min, false);
    narrow(&mut l.joint_max, &e.joint_max, true);
    narrow(&mut l.rate_max, &e.rate_max, true);
    narrow(&mut l.y_min, &e.y_min, false);
    narrow(&mut l.y_max, &e.y_max, true);
}

/// Declares the closed-loop spectral radii that `crate::verify::recertify` computes from the
/// artifact's own matrices (for hand-built controllers whose gains were edited; the builder
/// declares ρ = 0.5). Leaves an artifact whose recomputation fails as it is.
pub fn declare_true_rho(a: &mut Artifact) {
    let np = a.states.len() - a.disturbance_states;
    let c = a.controlled.len() / 2;
    for p in &mut a.points {
        if let Some(rho) = crate::verify::certificate::point_rho(p, np, c) {
            p.rho = rho;
        }
    }
    a.worst_rho = a.points.iter().map(|p| p.rho).fold(0.0, f64::max);
    if let Ok(r) = crate::verify::recertify(a) {
        a.worst_rho = r.grid_rho.max(r.midpoint_rho);
    }
}
