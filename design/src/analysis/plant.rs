//! The plant an analysis command looks at: a rig linearised at an operating point, optionally at
//! another model size than the rig file's (`--modes`, `--elements`), and its named signals.

use super::{AnalysisError, Ss};
use clap::Args;
use model::config::BeamModel;
use model::{LinearModel, ModelError, OperatingPoint, Rig};
use std::path::PathBuf;

/// A rig and the operating point to linearise it at, on the command line (`design linearize` and
/// the analysis commands).
#[derive(Debug, Clone, Args)]
pub struct OperatingPointArgs {
    /// The rig description.
    pub rig: PathBuf,
    /// Shoulder joint angle θ_b1, rad.
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub theta1: f64,
    /// Elbow joint angle θ_b2, rad (2DOF rigs only).
    #[arg(long, value_name = "RAD", allow_negative_numbers = true)]
    pub theta2: Option<f64>,
    /// Payload, kg (default: the rig's nominal payload).
    #[arg(long, value_name = "KG")]
    pub payload: Option<f64>,
}

impl OperatingPointArgs {
    /// The operating point of `rig` these arguments name (θ_b2 only for a 2DOF rig).
    pub fn operating_point(&self, rig: &Rig) -> Result<OperatingPoint, ModelError> {
        let mut theta = vec![self.theta1];
        match (rig.n_joints(), self.theta2) {
            (2, t2) => theta.push(t2.unwrap_or(0.0)),
            (_, Some(t2)) => {
                return Err(ModelError::OperatingPoint {
                    what: "--theta2".into(),
                    value: t2.to_string(),
                    expected: format!("no elbow angle: {} has one joint", rig.name),
                });
            }
            _ => {}
        }
        Ok(OperatingPoint {
            theta,
            payload: self.payload.unwrap_or(rig.payload),
        })
    }
}

/// The operating point and model size on the command line.
#[derive(Debug, Clone, Args)]
pub struct PlantArgs {
    #[command(flatten)]
    pub at: OperatingPointArgs,
    /// Clamped-free modes per link (1..5), instead of the rig file's fidelity.
    #[arg(long, value_name = "N", conflicts_with = "elements")]
    pub modes: Option<usize>,
    /// A FEM beam of N elements per link (1..200) instead of the rig file's beam model.
    #[arg(long, value_name = "N")]
    pub elements: Option<usize>,
}

/// Which outputs of the plant an analysis uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputSet {
    /// The controlled tip angles (C_c's position rows, as many as inputs: a square plant).
    Tips,
    /// The measurements (C_m: pots, tachos, strain gauges).
    Measured,
}

/// A rig linearised at an operating point.
#[derive(Debug, Clone)]
pub struct Plant {
    pub rig: Rig,
    pub op: OperatingPoint,
    pub lin: LinearModel,
}

impl PlantArgs {
    /// Just a rig at its nominal operating point (θ = 0, nominal payload, its own fidelity).
    pub fn rig(path: impl Into<PathBuf>) -> PlantArgs {
        PlantArgs {
            at: OperatingPointArgs {
                rig: path.into(),
                theta1: 0.0,
                theta2: None,
                payload: None,
            },
            modes: None,
            elements: None,
        }
    }
}

impl Plant {
    /// Loads the rig, applies the model size and linearises.
    pub fn load(args: &PlantArgs) -> Result<Plant, AnalysisError> {
        let mut rig = model::load_rig(&args.at.rig)?;
        if let Some(n) = args.modes {
            if !(1..=5).contains(&n) {
                return Err(AnalysisError::Value {
                    what: "--modes",
                    value: n.to_string(),
                    expected: "1 to 5 modes per link".into(),
                });
            }
            rig.fidelity.modes_per_link = n;
            rig.fidelity.beam = BeamModel::Modal;
        }
        if let Some(e) = args.elements {
            if !(1..=200).contains(&e) {
                return Err(AnalysisError::Value {
                    what: "--elements",
                    value: e.to_string(),
                    expected: "1 to 200 elements per link".into(),
                });
            }
            rig.fidelity.beam = BeamModel::Fem { elements: e };
        }
        let op = args.at.operating_point(&rig)?;
        let lin = model::linearize(&rig, &op)?;
        Ok(Plant { rig, op, lin })
    }

    /// Names of the inputs.
    pub fn input_names(&self) -> Vec<String> {
        self.lin.inputs.iter().map(|s| s.name.clone()).collect()
    }

    /// Every output a channel can name: the measurements, then the controlled outputs.
    pub fn output_names(&self) -> Vec<String> {
        self.lin
            .measurements
            .iter()
            .chain(&self.lin.controlled)
            .map(|s| s.name.clone())
            .collect()
    }

    /// The unit of an output named by [`Plant::output_names`].
    pub fn output_unit(&self, name: &str) -> String {
        self.lin
            .measurements
            .iter()
            .chain(&self.lin.controlled)
            .find(|s| s.name == name)
            .map_or_else(String::new, |s| s.unit.clone())
    }

    /// The index of input `name`.
    pub fn input(&self, name: &str) -> Result<usize, AnalysisError> {
        let names = self.input_names();
        names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| AnalysisError::UnknownSignal {
                what: "input",
                name: name.into(),
                known: names.join(", "),
            })
    }

    /// The row of output `name` in [C_m; C_c].
    pub fn output(&self, name: &str) -> Result<usize, AnalysisError> {
        let names = self.output_names();
        names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| AnalysisError::UnknownSignal {
                what: "output",
                name: name.into(),
                known: names.join(", "),
            })
    }

    /// (A, B, [C_m; C_c]): every output of [`Plant::output_names`].
    pub fn ss(&self) -> Ss {
        let (p, c) = (self.lin.c_m.nrows(), self.lin.c_c.nrows());
        let n = self.lin.a.nrows();
        let mut cc = nalgebra::DMatrix::zeros(p + c, n);
        cc.rows_mut(0, p).copy_from(&self.lin.c_m);
        cc.rows_mut(p, c).copy_from(&self.lin.c_c);
        Ss {
            a: self.lin.a.clone(),
            b: self.lin.b.clone(),
            d: nalgebra::DMatrix::zeros(p + c, self.lin.b.ncols()),
            c: cc,
        }
    }

    /// The plant with the outputs of `set`, and their names.
    pub fn ss_of(&self, set: OutputSet) -> (Ss, Vec<String>) {
        let all = self.ss();
        let p = self.lin.c_m.nrows();
        let rows: Vec<usize> = match set {
            OutputSet::Measured => (0..p).collect(),
            OutputSet::Tips => (p..p + self.rig.n_joints()).collect(),
        };
        let names = self.output_names();
        let c = all.c.select_rows(rows.iter());
        let d = all.d.select_rows(rows.iter());
        (
            Ss {
                a: all.a,
                b: all.b,
                c,
                d,
            },
            rows.iter().map(|&r| names[r].clone()).collect(),
        )
    }

    /// A one-line description: rig, operating point, model size.
    pub fn describe(&self) -> String {
        let size = match self.rig.fidelity.beam {
            BeamModel::Modal => format!("{} mode(s) per link", self.rig.fidelity.modes_per_link),
            BeamModel::Fem { elements } => format!("FEM, {elements} element(s) per link"),
        };
        format!(
            "{} at θ = {:?} rad, payload {} kg, {size}, {} states",
            self.rig.name,
            self.op.theta,
            self.op.payload,
            self.lin.a.nrows()
        )
    }
}
