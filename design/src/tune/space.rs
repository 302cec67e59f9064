//! The search space: the design file's weights (`[weights] q_p, q_v, q_i, r`, one coordinate per
//! value, so per-joint lists are tuned joint by joint) and the process noise (`[noise] q_w`), in
//! log₁₀. A candidate is a point x of that space; its design file is the input file with those
//! values replaced ([`Space::text`]), rounded to 4 significant digits so that what is judged is
//! exactly what is written.
//!
//! Not tuned, with a note: a weight that is 0 (a log search cannot leave it), `q_i` without
//! integral action, a full `q_w` matrix.

use super::TuneError;
use super::edit::set_value;
use crate::synth::{Design, PerItem, ProcessNoise};

/// Decades the search may move each coordinate away from its start, either way.
pub const MAX_DECADES: f64 = 4.0;

/// One tuned number of the design file.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// `weights` or `noise`.
    pub table: &'static str,
    pub key: &'static str,
    /// The entry of a per-joint (per-input) list; `None` for a scalar.
    pub index: Option<usize>,
    /// log₁₀ of the starting value.
    pub start: f64,
}

impl Param {
    /// `q_p`, `q_p[1]`: how tables and reports name it.
    pub fn name(&self) -> String {
        match self.index {
            None => self.key.to_string(),
            Some(i) => format!("{}[{i}]", self.key),
        }
    }
}

/// The tuned numbers of one design file.
#[derive(Debug, Clone)]
pub struct Space {
    pub params: Vec<Param>,
    /// The input file's text and path (for messages).
    text: String,
    path: String,
    /// Every (table, key) with its full list of values (untuned entries keep theirs), and
    /// whether the file wrote it as a scalar.
    groups: Vec<Group>,
    /// What is not tuned and why.
    pub notes: Vec<String>,
}

#[derive(Debug, Clone)]
struct Group {
    table: &'static str,
    key: &'static str,
    values: Vec<f64>,
    scalar: bool,
}

/// A value as written: 4 significant digits, a TOML float.
pub fn format_value(v: f64) -> String {
    format!("{v:.3e}")
}

/// The value of log₁₀ weight `x` as written and read back.
pub fn rounded(x: f64) -> f64 {
    format_value(10f64.powf(x)).parse().unwrap_or(f64::NAN)
}

impl Space {
    /// The space of `design` (the text it was parsed from is the one edited).
    pub fn of(design: &Design) -> Result<Space, TuneError> {
        let mut groups = Vec::new();
        let mut notes = Vec::new();
        let mut per_item = |key: &'static str, p: &PerItem, tuned: bool| {
            let (values, scalar) = match p {
                PerItem::Scalar(v) => (vec![*v], true),
                PerItem::List(v) => (v.clone(), false),
            };
            if !tuned {
                notes.push(format!("{key} not tuned: integral = false"));
            }
            groups.push((
                Group {
                    table: "weights",
                    key,
                    values,
                    scalar,
                },
                tuned,
            ));
        };
        per_item("q_p", &design.q_p, true);
        per_item("q_v", &design.q_v, true);
        per_item("q_i", &design.q_i, design.integral);
        per_item("r", &design.r, true);
        match &design.q_w {
            ProcessNoise::Velocity(v) => groups.push((
                Group {
                    table: "noise",
                    key: "q_w",
                    values: vec![*v],
                    scalar: true,
                },
                true,
            )),
            ProcessNoise::Full(_) => {
                notes.push("q_w not tuned: a full matrix (only a scalar q_w is)".into())
            }
        }
        let mut params = Vec::new();
        for (g, tuned) in &groups {
            if !tuned {
                continue;
            }
            for (i, &v) in g.values.iter().enumerate() {
                let index = (!g.scalar).then_some(i);
                let p = Param {
                    table: g.table,
                    key: g.key,
                    index,
                    start: v.log10(),
                };
                if v > 0.0 {
                    params.push(p);
                } else {
                    notes.push(format!(
                        "{} not tuned: it is 0 (a log-spaced search cannot leave 0)",
                        p.name()
                    ));
                }
            }
        }
        if params.is_empty() {
            return Err(TuneError::NothingToTune {
                path: design.path.clone(),
            });
        }
        Ok(Space {
            params,
            text: design.text.clone(),
            path: design.path.clone(),
            groups: groups.into_iter().map(|(g, _)| g).collect(),
            notes,
        })
    }

    /// The starting point (the input file's values).
    pub fn start(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.start).collect()
    }

    /// `x` moved into the search box ([`MAX_DECADES`] around the start).
    pub fn clamp(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(&self.params)
            .map(|(v, p)| v.clamp(p.start - MAX_DECADES, p.start + MAX_DECADES))
            .collect()
    }

    /// The values written for `x`.
    pub fn values(&self, x: &[f64]) -> Vec<f64> {
        x.iter().map(|&v| rounded(v)).collect()
    }

    /// The design file of candidate `x`: the input text with the tuned values replaced, and
    /// checked by parsing it back (the file a user gets is the one that was judged).
    pub fn text(&self, x: &[f64]) -> Result<(String, Design), TuneError> {
        let values = self.values(x);
        let mut text = self.text.clone();
        for g in &self.groups {
            let mut vals = g.values.clone();
            for (p, v) in self.params.iter().zip(&values) {
                if p.table == g.table && p.key == g.key {
                    vals[p.index.unwrap_or(0)] = *v;
                }
            }
            if vals == g.values {
                continue;
            }
            let written = if g.scalar {
                format_value(vals[0])
            } else {
                let items: Vec<String> = vals.iter().map(|v| format_value(*v)).collect();
                format!("[{}]", items.join(", "))
            };
            text = set_value(&text, g.table, g.key, &written);
        }
        let design = Design::parse(&text, &self.path).map_err(|e| TuneError::Edit {
            path: self.path.clone(),
            what: format!("the edited file does not parse: {e}"),
        })?;
        let back = self.read(&design);
        if back != values {
            return Err(TuneError::Edit {
                path: self.path.clone(),
                what: format!(
                    "wrote {values:?} but read back {back:?}: tune edits `key = value` lines of \
                     [weights] and [noise] tables, and this file spells them otherwise"
                ),
            });
        }
        Ok((text, design))
    }

    /// The tuned values as `design` holds them (NaN where it has none).
    fn read(&self, design: &Design) -> Vec<f64> {
        self.params
            .iter()
            .map(|p| {
                let item = match p.key {
                    "q_p" => &design.q_p,
                    "q_v" => &design.q_v,
                    "q_i" => &design.q_i,
                    "r" => &design.r,
                    _ => {
                        return match design.q_w {
                            ProcessNoise::Velocity(v) => v,
                            ProcessNoise::Full(_) => f64::NAN,
                        };
                    }
                };
                match (item, p.index) {
                    (PerItem::Scalar(v), None) => *v,
                    (PerItem::List(v), Some(i)) => v.get(i).copied().unwrap_or(f64::NAN),
                    _ => f64::NAN,
                }
            })
            .collect()
    }
}
