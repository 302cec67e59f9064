//! Where the plant comes from: the rig model (`model::linearize` at each point) or a user's own
//! state-space model in JSON (`--model ss.json`, one grid point).
//!
//! ```json
//! {"continuous": true, "ts": 0.001,
//!  "a": [[0,1],[0,-2]], "b": [[0],[30]], "c_m": [[1,0],[0,1]],
//!  "c_p": [[1,0]], "c_v": [[0,1]], "states": ["theta", "omega"], "measurements": ["pot", "tacho"]}
//! ```
//!
//! Optional keys: `inputs` (names), `x0`, `u0`, `y0` (operating point, default 0),
//! `joint_angle_measurement` (default: the measurement row closest to each `c_p` row).
//! Measurements and inputs may be names or `{"name": …, "unit": …}`.
//!
//! This is also what `design linearize --json` writes, so that its output is a model `design
//! synth --model` reads: the controlled outputs may come as one `c_c` (positions, then
//! velocities: `c_p` over `c_v`) with their `controlled` names, and the keys that describe where
//! the model came from (`rig`, `digest`, `operating_point`, `static_load`) are accepted and not
//! used.

use super::SynthError;
use super::point::PlantPoint;
use ctl::Signal;
use nalgebra::{DMatrix, DVector};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawSignal {
    Name(String),
    Full { name: String, unit: String },
}

impl RawSignal {
    fn signal(self, unit: &str) -> Signal {
        match self {
            RawSignal::Name(name) => Signal {
                name,
                unit: unit.into(),
            },
            RawSignal::Full { name, unit } => Signal { name, unit },
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSs {
    continuous: bool,
    ts: Option<f64>,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    c_m: Vec<Vec<f64>>,
    c_p: Option<Vec<Vec<f64>>>,
    c_v: Option<Vec<Vec<f64>>>,
    c_c: Option<Vec<Vec<f64>>>,
    controlled: Option<Vec<RawSignal>>,
    states: Vec<String>,
    measurements: Vec<RawSignal>,
    inputs: Option<Vec<RawSignal>>,
    x0: Option<Vec<f64>>,
    u0: Option<Vec<f64>>,
    y0: Option<Vec<f64>>,
    joint_angle_measurement: Option<Vec<usize>>,
    // Provenance written by `design linearize --json`: accepted, not used.
    #[allow(dead_code)]
    rig: Option<serde_json::Value>,
    #[allow(dead_code)]
    digest: Option<serde_json::Value>,
    #[allow(dead_code)]
    operating_point: Option<serde_json::Value>,
    #[allow(dead_code)]
    static_load: Option<serde_json::Value>,
}

/// Rows of a matrix as the JSON gives them.
type Rows = Vec<Vec<f64>>;

/// The controlled outputs' rows: `c_p` and `c_v`, or one `c_c` split into its halves.
fn controlled_rows(path: &str, raw: &mut RawSs) -> Result<(Rows, Rows), SynthError> {
    match (raw.c_p.take(), raw.c_v.take(), raw.c_c.take()) {
        (Some(p), Some(v), None) => Ok((p, v)),
        (None, None, Some(mut cc)) => {
            if cc.len() % 2 != 0 {
                return Err(SynthError::field(
                    path,
                    "c_c",
                    format!("{} rows", cc.len()),
                    "an even number of rows: the positions, then their velocities",
                ));
            }
            if let Some(names) = &raw.controlled
                && names.len() != cc.len()
            {
                return Err(SynthError::field(
                    path,
                    "controlled",
                    format!("{} names", names.len()),
                    format!("{} (one per row of c_c)", cc.len()),
                ));
            }
            let v = cc.split_off(cc.len() / 2);
            Ok((cc, v))
        }
        _ => Err(SynthError::field(
            path,
            "c_p, c_v, c_c",
            "missing or given twice",
            "either c_p and c_v, or c_c (c_p over c_v)",
        )),
    }
}

/// A user's state-space model, validated.
#[derive(Debug, Clone)]
pub struct UserModel {
    pub name: String,
    pub continuous: bool,
    pub ts: Option<f64>,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c_m: DMatrix<f64>,
    pub c_p: DMatrix<f64>,
    pub c_v: DMatrix<f64>,
    pub x0: DVector<f64>,
    pub u0: DVector<f64>,
    pub y0: DVector<f64>,
    pub states: Vec<String>,
    pub inputs: Vec<Signal>,
    pub measurements: Vec<Signal>,
    pub joint_angle_measurement: Vec<usize>,
    /// The file text, for the provenance digest.
    pub text: String,
}

fn matrix(
    path: &str,
    field: &str,
    rows: &[Vec<f64>],
    r: usize,
    c: Option<usize>,
) -> Result<DMatrix<f64>, SynthError> {
    let cols = c.unwrap_or_else(|| rows.first().map_or(0, Vec::len));
    let shape_ok = rows.len() == r && rows.iter().all(|row| row.len() == cols);
    if !shape_ok {
        let got: Vec<usize> = rows.iter().map(Vec::len).collect();
        return Err(SynthError::field(
            path,
            field,
            format!("{} rows of lengths {got:?}", rows.len()),
            format!("{r}×{cols} (row-major nested arrays)"),
        ));
    }
    if let Some((i, j)) = (0..r)
        .flat_map(|i| (0..cols).map(move |j| (i, j)))
        .find(|&(i, j)| !rows[i][j].is_finite())
    {
        return Err(SynthError::field(
            path,
            format!("{field}[{i}][{j}]"),
            rows[i][j],
            "a finite number",
        ));
    }
    Ok(DMatrix::from_fn(r, cols, |i, j| rows[i][j]))
}

fn vector(
    path: &str,
    field: &str,
    v: Option<Vec<f64>>,
    len: usize,
) -> Result<DVector<f64>, SynthError> {
    match v {
        None => Ok(DVector::zeros(len)),
        Some(v) if v.len() == len && v.iter().all(|x| x.is_finite()) => Ok(DVector::from_vec(v)),
        Some(v) => Err(SynthError::field(
            path,
            field,
            format!("{v:?}"),
            format!("{len} finite values"),
        )),
    }
}

impl UserModel {
    /// Reads and validates `ss.json`.
    pub fn load(path: &std::path::Path) -> Result<UserModel, SynthError> {
        let p = path.display().to_string();
        let text = model::files::read_bounded_string(
            path,
            model::files::MAX_MODEL_BYTES,
            "state-space model",
        )
        .map_err(|e| SynthError::Io {
            path: p.clone(),
            message: e.detail(),
        })?;
        let name = path
            .file_stem()
            .map_or("model".into(), |s| s.to_string_lossy().into_owned());
        UserModel::parse(&text, &p, &name)
    }

    /// Validates the JSON text of a model; `path` names it in messages.
    pub fn parse(text: &str, path: &str, name: &str) -> Result<UserModel, SynthError> {
        // serde_json's message quotes a string value it did not expect: cut short.
        let mut raw: RawSs = serde_json::from_str(text).map_err(|e| SynthError::Parse {
            path: path.into(),
            message: model::files::cut(&e.to_string(), model::files::TOML_MESSAGE_CHARS)
                .into_owned(),
        })?;
        let n = raw.a.len();
        if n == 0 {
            return Err(SynthError::field(
                path,
                "a",
                "[]",
                "a non-empty square matrix",
            ));
        }
        let a = matrix(path, "a", &raw.a, n, Some(n))?;
        let b = matrix(path, "b", &raw.b, n, None)?;
        let m = b.ncols();
        if m == 0 {
            return Err(SynthError::field(
                path,
                "b",
                "no columns",
                "at least one input",
            ));
        }
        let p_meas = raw.c_m.len();
        let c_m = matrix(path, "c_m", &raw.c_m, p_meas, Some(n))?;
        if p_meas == 0 {
            return Err(SynthError::field(
                path,
                "c_m",
                "[]",
                "at least one measurement",
            ));
        }
        let (raw_c_p, raw_c_v) = controlled_rows(path, &mut raw)?;
        let c = raw_c_p.len();
        if c == 0 {
            return Err(SynthError::field(
                path,
                "c_p",
                "[]",
                "at least one controlled position",
            ));
        }
        let c_p = matrix(path, "c_p", &raw_c_p, c, Some(n))?;
        let c_v = matrix(path, "c_v", &raw_c_v, c, Some(n))?;
        if raw.states.len() != n {
            return Err(SynthError::field(
                path,
                "states",
                format!("{} names", raw.states.len()),
                format!("{n} names (one per state)"),
            ));
        }
        if raw.measurements.len() != p_meas {
            return Err(SynthError::field(
                path,
                "measurements",
                format!("{} names", raw.measurements.len()),
                format!("{p_meas} (one per row of c_m)"),
            ));
        }
        let ts = match (raw.continuous, raw.ts) {
            (_, Some(t)) if !(t.is_finite() && t > 0.0) => {
                return Err(SynthError::field(path, "ts", t, "a period > 0 s"));
            }
            (false, None) => {
                return Err(SynthError::field(
                    path,
                    "ts",
                    "missing",
                    "the sampling period of a discrete model",
                ));
            }
            (_, t) => t,
        };
        let inputs: Vec<Signal> = match raw.inputs {
            None => (1..=m)
                .map(|i| Signal {
                    name: format!("u{i}"),
                    unit: "V".into(),
                })
                .collect(),
            Some(v) if v.len() == m => v.into_iter().map(|s| s.signal("V")).collect(),
            Some(v) => {
                return Err(SynthError::field(
                    path,
                    "inputs",
                    format!("{} names", v.len()),
                    format!("{m} (one per column of b)"),
                ));
            }
        };
        let measurements: Vec<Signal> = raw
            .measurements
            .into_iter()
            .map(|s| s.signal("1"))
            .collect();
        let joint_angle_measurement = match raw.joint_angle_measurement {
            Some(v) if v.len() == c && v.iter().all(|&k| k < p_meas) => v,
            Some(v) => {
                return Err(SynthError::field(
                    path,
                    "joint_angle_measurement",
                    format!("{v:?}"),
                    format!("{c} indices below {p_meas}"),
                ));
            }
            None => (0..c)
                .map(|j| closest_row(&c_m, &c_p.row(j).transpose()))
                .collect(),
        };
        Ok(UserModel {
            name: name.into(),
            continuous: raw.continuous,
            ts,
            x0: vector(path, "x0", raw.x0, n)?,
            u0: vector(path, "u0", raw.u0, m)?,
            y0: match raw.y0 {
                None => {
                    let x0 = vector(path, "x0", None, n)?;
                    &c_m * x0
                }
                v => vector(path, "y0", v, p_meas)?,
            },
            a,
            b,
            c_m,
            c_p,
            c_v,
            states: raw.states,
            inputs,
            measurements,
            joint_angle_measurement,
            text: text.into(),
        })
    }

    /// The plant sampled at the design's period (a discrete model must already have it).
    pub fn plant(&self, ts: f64, path: &str) -> Result<PlantPoint, SynthError> {
        if self.continuous {
            PlantPoint::sampled(
                &self.a,
                &self.b,
                self.c_m.clone(),
                self.c_p.clone(),
                self.c_v.clone(),
                self.x0.clone(),
                self.u0.clone(),
                self.y0.clone(),
                ts,
            )
            .map_err(|e| SynthError::Numerics {
                at: "(single point)".into(),
                stage: "c2d",
                source: e,
            })
        } else {
            let own = self.ts.unwrap_or(ts);
            if (own - ts).abs() > 1e-12 * ts {
                return Err(SynthError::field(
                    path,
                    "ts",
                    own,
                    format!("the design's period {ts} s (a discrete model cannot be resampled)"),
                ));
            }
            Ok(PlantPoint {
                a_d: self.a.clone(),
                b_d: self.b.clone(),
                c_m: self.c_m.clone(),
                c_p: self.c_p.clone(),
                c_v: self.c_v.clone(),
                x0: self.x0.clone(),
                u0: self.u0.clone(),
                y0: self.y0.clone(),
            })
        }
    }
}

/// The row of `c` most nearly parallel to `v` (cosine similarity).
fn closest_row(c: &DMatrix<f64>, v: &DVector<f64>) -> usize {
    let vn = v.norm().max(f64::MIN_POSITIVE);
    (0..c.nrows())
        .map(|i| {
            let row = c.row(i).transpose();
            (
                i,
                row.dot(v).abs() / (row.norm().max(f64::MIN_POSITIVE) * vn),
            )
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0, |(i, _)| i)
}
