//! The design file (`configs/design-*.toml`): a raw serde mirror of the TOML, then the validated
//! [`Design`] that can only hold sensible values.
//!
//! ```toml
//! ts = 0.001                  # sampling period, s: 1e-5 ..= 1 (what rtd runs)
//! integral = true             # integral action of §19.5 on/off
//! [weights]                   # scalars, or one value per joint (r: per input)
//! q_p = 1.0e4
//! q_v = [10.0, 5.0]
//! q_i = 2.0e4
//! r = 1.0
//! [noise]
//! q_w = 50.0                  # Q_w = q_w·I on the velocity half, or a full n×n matrix
//! r_v = [1e-6, 1e-4]          # optional: overrides the rig's sensor noise (required with --model)
//! [estimator]
//! disturbance_model = true    # estimate a constant disturbance at each input (offset-free)
//! q_d = 1.0e-6                # its random-walk intensity, V² per sample (scalar or per input)
//! [[schedule.axes]]
//! var = "theta_b2"            # theta_b1, theta_b2 or payload
//! grid = [-2.0, -1.0, 0.0, 1.0, 2.0]   # or: min = -2.0, max = 2.0, points = 5
//!                             # ≤ 1000 points an axis, ≤ 1024 in all
//! [limits]
//! u_max = 10.0                # V (u_min defaults to −u_max); joint_min/max, rate_max, y_min/y_max
//! [goals]                     # read by `design evaluate`
//! settling_time_s = 1.5
//! ```

use super::SynthError;
use ctl::validate::{MAX_GRID_POINTS, TS_MAX, TS_MIN};
use ctl::{Axis, AxisVar};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawNum {
    Scalar(f64),
    List(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawQw {
    Scalar(f64),
    Matrix(Vec<Vec<f64>>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDesign {
    ts: Option<f64>,
    integral: Option<bool>,
    weights: RawWeights,
    noise: Option<RawNoise>,
    estimator: Option<RawEstimator>,
    payload_estimation: Option<super::payload::RawPayloadEstimation>,
    schedule: Option<RawSchedule>,
    limits: Option<RawLimits>,
    /// Read by `design evaluate`; not interpreted here.
    #[allow(dead_code)]
    goals: Option<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWeights {
    q_p: RawNum,
    q_v: RawNum,
    q_i: Option<RawNum>,
    r: RawNum,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNoise {
    q_w: Option<RawQw>,
    r_v: Option<RawNum>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEstimator {
    disturbance_model: Option<bool>,
    q_d: Option<RawNum>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSchedule {
    axes: Vec<RawAxis>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    var: String,
    grid: Option<Vec<f64>>,
    min: Option<f64>,
    max: Option<f64>,
    points: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    u_min: Option<RawNum>,
    u_max: Option<RawNum>,
    joint_min: Option<RawNum>,
    joint_max: Option<RawNum>,
    rate_max: Option<RawNum>,
    y_min: Option<Vec<f64>>,
    y_max: Option<Vec<f64>>,
}

/// A number given once for all joints (inputs, sensors), or once for each.
#[derive(Debug, Clone, PartialEq)]
pub enum PerItem {
    Scalar(f64),
    List(Vec<f64>),
}

impl PerItem {
    fn from_raw(r: RawNum) -> Self {
        match r {
            RawNum::Scalar(v) => PerItem::Scalar(v),
            RawNum::List(v) => PerItem::List(v),
        }
    }
    fn values(&self) -> &[f64] {
        match self {
            PerItem::Scalar(v) => std::slice::from_ref(v),
            PerItem::List(v) => v,
        }
    }
    /// The values for `len` items; `field` and `path` name it in the error.
    pub fn resolve(
        &self,
        len: usize,
        path: &str,
        field: &str,
        what: &str,
    ) -> Result<Vec<f64>, SynthError> {
        match self {
            PerItem::Scalar(v) => Ok(vec![*v; len]),
            PerItem::List(v) if v.len() == len => Ok(v.clone()),
            PerItem::List(v) => Err(SynthError::field(
                path,
                field,
                format!("{v:?}"),
                format!("a scalar or {len} values (one per {what})"),
            )),
        }
    }
}

/// Process noise: Q_w = q_w·I on the velocity half of the state (G = [0; I]), or a full
/// n×n covariance on the whole state (G = I).
#[derive(Debug, Clone, PartialEq)]
pub enum ProcessNoise {
    Velocity(f64),
    Full(Vec<Vec<f64>>),
}

/// The validated design file.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Where it came from, for messages, and its text, for the provenance digest.
    pub path: String,
    pub text: String,
    pub ts: f64,
    pub integral: bool,
    pub q_p: PerItem,
    pub q_v: PerItem,
    pub q_i: PerItem,
    pub r: PerItem,
    pub q_w: ProcessNoise,
    /// Measurement noise variances (std², in each measurement's unit), if the file overrides them.
    pub r_v: Option<PerItem>,
    /// Input-disturbance states in the estimator ([`crate::lti::disturbance`]): offset-free
    /// tracking under constant input/torque disturbances and model mismatch.
    pub disturbance_model: bool,
    /// Random-walk intensity of each input disturbance, V² per sample.
    pub q_d: PerItem,
    /// The online payload estimator (`[payload_estimation]`, [`super::payload`]).
    pub payload_estimation: super::payload::EstimationSettings,
    /// Schedule axes; `None` takes the rig's default.
    pub axes: Option<Vec<Axis>>,
    pub limits: LimitSpec,
}

/// Limits the design file may give; the rest default from the rig.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LimitSpec {
    pub u_min: Option<PerItem>,
    pub u_max: Option<PerItem>,
    pub joint_min: Option<PerItem>,
    pub joint_max: Option<PerItem>,
    pub rate_max: Option<PerItem>,
    pub y_min: Option<Vec<f64>>,
    pub y_max: Option<Vec<f64>>,
}

/// Default sampling period, s.
pub const DEFAULT_TS: f64 = 1e-3;
/// Default process-noise intensity on the velocities, (rad/s)² per sample.
pub const DEFAULT_Q_W: f64 = 1.0;
/// Default random-walk intensity of an input disturbance, V² per sample.
pub const DEFAULT_Q_D: f64 = 1.0e-6;
/// Most points of one schedule axis, by `grid = [...]` or `min`/`max`/`points` (each is an LQG
/// synthesis); all axes together are bounded by [`ctl::validate::MAX_GRID_POINTS`].
pub const MAX_AXIS_POINTS: usize = 1000;

impl Design {
    /// Reads and validates a design file.
    pub fn load(path: &Path) -> Result<Design, SynthError> {
        let text =
            model::files::read_bounded_string(path, model::files::MAX_CONFIG_BYTES, "design file")
                .map_err(|e| SynthError::Io {
                    path: path.display().to_string(),
                    message: e.detail(),
                })?;
        Design::parse(&text, &path.display().to_string())
    }

    /// Validates the text of a design file; `path` is used in messages.
    pub fn parse(text: &str, path: &str) -> Result<Design, SynthError> {
        let raw: RawDesign = toml::from_str(text).map_err(|e| SynthError::Parse {
            path: path.to_string(),
            message: model::files::toml_error(&e, text),
        })?;
        let ts = raw.ts.unwrap_or(DEFAULT_TS);
        // The artifact's bound (what rtd runs), so that design never writes what rtd refuses.
        if !(ts.is_finite() && (TS_MIN..=TS_MAX).contains(&ts)) {
            return Err(SynthError::field(
                path,
                "ts",
                format!("{ts:?}"),
                format!("a sampling period in [{TS_MIN}, {TS_MAX}] s"),
            ));
        }
        let w = raw.weights;
        let nonneg = |p: PerItem, field: &str| -> Result<PerItem, SynthError> {
            check_each(&p, path, field, |v| v >= 0.0, "finite weights ≥ 0")?;
            Ok(p)
        };
        let q_p = nonneg(PerItem::from_raw(w.q_p), "weights.q_p")?;
        let q_v = nonneg(PerItem::from_raw(w.q_v), "weights.q_v")?;
        let q_i = nonneg(
            PerItem::from_raw(w.q_i.unwrap_or(RawNum::Scalar(0.0))),
            "weights.q_i",
        )?;
        let r = PerItem::from_raw(w.r);
        check_each(&r, path, "weights.r", |v| v > 0.0, "finite weights > 0")?;
        let integral = raw.integral.unwrap_or(true);
        if integral && q_i.values().iter().all(|&v| v == 0.0) {
            return Err(SynthError::field(
                path,
                "weights.q_i",
                format!("{:?}", q_i.values()),
                "a weight > 0 when integral = true (or set integral = false)",
            ));
        }
        let noise = raw.noise.unwrap_or(RawNoise {
            q_w: None,
            r_v: None,
        });
        let q_w = match noise.q_w {
            None => ProcessNoise::Velocity(DEFAULT_Q_W),
            Some(RawQw::Scalar(v)) if v.is_finite() && v > 0.0 => ProcessNoise::Velocity(v),
            Some(RawQw::Scalar(v)) => {
                return Err(SynthError::field(
                    path,
                    "noise.q_w",
                    v,
                    "a finite intensity > 0",
                ));
            }
            Some(RawQw::Matrix(m)) => {
                let n = m.len();
                let square = m.iter().all(|row| row.len() == n);
                let finite = m.iter().flatten().all(|v| v.is_finite());
                let sym = (0..n).all(|i| (0..n).all(|j| !square || m[i][j] == m[j][i]));
                if n == 0 || !square || !finite || !sym {
                    return Err(SynthError::field(
                        path,
                        "noise.q_w",
                        format!("{m:?}"),
                        "a scalar or a finite symmetric n×n matrix",
                    ));
                }
                ProcessNoise::Full(m)
            }
        };
        let r_v = match noise.r_v {
            None => None,
            Some(raw) => {
                let p = PerItem::from_raw(raw);
                check_each(&p, path, "noise.r_v", |v| v > 0.0, "finite variances > 0")?;
                Some(p)
            }
        };
        let est = raw.estimator.unwrap_or(RawEstimator {
            disturbance_model: None,
            q_d: None,
        });
        let disturbance_model = est.disturbance_model.unwrap_or(true);
        let q_d = PerItem::from_raw(est.q_d.unwrap_or(RawNum::Scalar(DEFAULT_Q_D)));
        check_each(
            &q_d,
            path,
            "estimator.q_d",
            |v| v > 0.0,
            "finite intensities > 0, V² per sample",
        )?;
        let payload_estimation = raw.payload_estimation.unwrap_or_default().validate(path)?;
        let axes = match raw.schedule {
            None => None,
            Some(s) => Some(parse_axes(s.axes, path)?),
        };
        let limits = match raw.limits {
            None => LimitSpec::default(),
            Some(l) => parse_limits(l, path)?,
        };
        Ok(Design {
            path: path.to_string(),
            text: text.to_string(),
            ts,
            integral,
            q_p,
            q_v,
            q_i,
            r,
            q_w,
            r_v,
            disturbance_model,
            q_d,
            payload_estimation,
            axes,
            limits,
        })
    }
}

fn check_each(
    p: &PerItem,
    path: &str,
    field: &str,
    ok: impl Fn(f64) -> bool,
    expected: &str,
) -> Result<(), SynthError> {
    let vals = p.values();
    if vals.is_empty() {
        return Err(SynthError::field(path, field, "[]", expected));
    }
    for (k, &v) in vals.iter().enumerate() {
        if !(v.is_finite() && ok(v)) {
            let name = if vals.len() == 1 {
                field.to_string()
            } else {
                format!("{field}[{k}]")
            };
            return Err(SynthError::field(path, name, v, expected));
        }
    }
    Ok(())
}

/// The axis variable named in a design file.
pub fn axis_var(name: &str) -> Option<AxisVar> {
    match name {
        "theta_b1" => Some(AxisVar::Theta1),
        "theta_b2" => Some(AxisVar::Theta2),
        "payload" => Some(AxisVar::Payload),
        _ => None,
    }
}

fn parse_axes(raw: Vec<RawAxis>, path: &str) -> Result<Vec<Axis>, SynthError> {
    if raw.is_empty() || raw.len() > 3 {
        return Err(SynthError::field(
            path,
            "schedule.axes",
            format!("{} axes", raw.len()),
            "1 to 3 axes",
        ));
    }
    let mut axes: Vec<Axis> = Vec::new();
    for (i, a) in raw.into_iter().enumerate() {
        let field = format!("schedule.axes[{i}]");
        let var = axis_var(&a.var).ok_or_else(|| {
            SynthError::field(
                path,
                format!("{field}.var"),
                &a.var,
                "theta_b1, theta_b2 or payload",
            )
        })?;
        if axes.iter().any(|o| o.var == var) {
            return Err(SynthError::field(
                path,
                format!("{field}.var"),
                &a.var,
                "each axis once",
            ));
        }
        let grid = match (a.grid, a.min, a.max, a.points) {
            (Some(g), None, None, None) if g.len() <= MAX_AXIS_POINTS => g,
            (Some(g), None, None, None) => {
                return Err(SynthError::field(
                    path,
                    format!("{field}.grid"),
                    format!("{} values", g.len()),
                    format!("at most {MAX_AXIS_POINTS} grid values"),
                ));
            }
            (None, Some(lo), Some(hi), Some(n)) => {
                // The bound on points keeps `points = 1e15` from allocating the grid before
                // anything else is checked (a `design_config` fuzz-check input; RELIABILITY.md).
                if !(lo.is_finite()
                    && hi.is_finite()
                    && lo < hi
                    && (2..=MAX_AXIS_POINTS).contains(&n))
                {
                    return Err(SynthError::field(
                        path,
                        field.clone(),
                        format!("min = {lo}, max = {hi}, points = {n}"),
                        format!("finite min < max and 2 ≤ points ≤ {MAX_AXIS_POINTS}"),
                    ));
                }
                (0..n)
                    .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
                    .collect()
            }
            _ => {
                return Err(SynthError::field(
                    path,
                    field,
                    "an incomplete grid",
                    "either grid = [...] or all of min, max, points",
                ));
            }
        };
        if grid.is_empty()
            || grid.iter().any(|v| !v.is_finite())
            || grid.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(SynthError::field(
                path,
                format!("{field}.grid"),
                format!("{grid:?}"),
                "finite, strictly increasing, not empty",
            ));
        }
        if var == AxisVar::Payload && grid[0] < 0.0 {
            return Err(SynthError::field(
                path,
                format!("{field}.grid"),
                format!("{grid:?}"),
                "payloads ≥ 0 kg",
            ));
        }
        axes.push(Axis { var, grid });
    }
    // Each grid point is an LQG synthesis (and the certificate checks the midpoints too): the
    // product is bounded, with checked arithmetic, before anything is synthesised.
    if ctl::validate::grid_points(axes.iter().map(|a| a.grid.len())).is_none() {
        let shape: Vec<String> = axes.iter().map(|a| a.grid.len().to_string()).collect();
        return Err(SynthError::field(
            path,
            "schedule.axes",
            format!("a {} grid", shape.join(" × ")),
            format!("at most {MAX_GRID_POINTS} grid points in all"),
        ));
    }
    Ok(axes)
}

fn parse_limits(l: RawLimits, path: &str) -> Result<LimitSpec, SynthError> {
    let finite = |p: Option<RawNum>,
                  field: &str,
                  ok: fn(f64) -> bool,
                  exp: &str|
     -> Result<Option<PerItem>, SynthError> {
        match p {
            None => Ok(None),
            Some(raw) => {
                let p = PerItem::from_raw(raw);
                check_each(&p, path, field, ok, exp)?;
                Ok(Some(p))
            }
        }
    };
    let any = |_: f64| true;
    let spec = LimitSpec {
        u_min: finite(l.u_min, "limits.u_min", any, "finite volts")?,
        u_max: finite(l.u_max, "limits.u_max", |v| v > 0.0, "finite volts > 0")?,
        joint_min: finite(l.joint_min, "limits.joint_min", any, "finite angles, rad")?,
        joint_max: finite(l.joint_max, "limits.joint_max", any, "finite angles, rad")?,
        rate_max: finite(
            l.rate_max,
            "limits.rate_max",
            |v| v > 0.0,
            "finite rates > 0, rad/s",
        )?,
        y_min: l.y_min,
        y_max: l.y_max,
    };
    for (field, v) in [("limits.y_min", &spec.y_min), ("limits.y_max", &spec.y_max)] {
        if let Some(v) = v
            && v.iter().any(|x| !x.is_finite())
        {
            return Err(SynthError::field(
                path,
                field,
                format!("{v:?}"),
                "finite values",
            ));
        }
    }
    Ok(spec)
}
