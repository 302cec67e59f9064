//! Reference signals for the joints, their spec grammar, and the shaper that enforces the
//! artifact's joint range (less the guards' margin, [`crate::guard`]) and rate limit.
//!
//! # Spec grammar
//!
//! ```text
//! spec     := "table:" PATH                 CSV: time, then one column per joint
//!           | joint ( "|" joint )*          one spec per joint; missing joints hold
//! joint    := "seq:" segment ( ";" segment )*
//!           | segment
//! segment  := shape [ "@" T0 ]             start time in s (default 0; required after the
//!                                          first segment of a seq, strictly increasing)
//! shape    := "hold"                        keep the value it starts from
//!           | "step:" TARGET               jump to TARGET rad
//!           | "ramp:" RATE [ "," TARGET ]  RATE rad/s; with TARGET, at |RATE| towards it, then stop
//!           | "sine:" AMP "," HZ           start + AMP·sin(2π·HZ·(t − T0))
//!           | "square:" AMP "," HZ         start + AMP, then start − AMP, each half a period
//!           | "move:" TARGET [ "," VMAX [ "," AMAX ] ]
//!                                          minimum-jerk move; VMAX defaults to the artifact's
//!                                          rate limit, AMAX to none (or the context's)
//!           | "r2r:" TARGET "," DURATION [ "," SMOOTH ]
//!                                          rest-to-rest move that lasts DURATION s, its first
//!                                          SMOOTH (3, 4 or 5; default 3, the septic
//!                                          [`shape::R2R`]) derivatives at rest at both ends;
//!                                          refused if it would exceed the rate or acceleration
//!                                          limit
//!           | "chirp:" AMP "," F0 "," F1 "," DURATION
//!                                          excitation: linear sweep F0 → F1 Hz, ±AMP rad,
//!                                          tapered in and out, then the start value
//!           | "prbs:" AMP "," BIT [ "," ORDER ]
//!                                          excitation: start ± AMP by a maximum-length
//!                                          sequence (ORDER 4 to 11, default 7), BIT s a bit
//!           | "multisine:" AMP "," F0 "," F1 "," PERIOD [ "," N ]
//!                                          excitation: N (default 20, ≤ 64) Schroeder-phased
//!                                          harmonics of 1/PERIOD, log-spaced over F0 … F1 Hz,
//!                                          peak AMP rad
//!           | "triangle:" AMP "," RATE     excitation: ramps at RATE rad/s between ±AMP (slow
//!                                          ones for friction)
//! ```
//!
//! An excitation ([`excitation`]) is refused before it runs when its peak rate exceeds the
//! joint's rate limit or its peak acceleration the rig's `safety.accel_max`, naming the limit and
//! the amplitude that fits, and by the runner when start ± AMP leaves the reference range.
//!
//! Angles are absolute (rad); the shaper clamps them to the joint range less a margin (10 % of
//! the span by default: ±2.0 rad on a ±2.5 rad joint), so `step:2.49` moves to 2.0 rad. Each segment starts from the value the previous one has at its
//! start time; the first from the context's initial position (default 0). Before the first T0
//! the joint holds its initial position. Numbers must be finite with |x| ≤ 1e6.
//!
//! Examples: `step:0.5`, `step:0.5@1`, `ramp:0.2`, `ramp:0.2,0.5`, `sine:0.3,0.5`,
//! `square:0.3,0.2`, `move:0.5`, `move:0.5,0.4,2`, `seq:step:0.5@0;move:0@4`,
//! `r2r:0.5,0.5@0.5`, `move:0.5|seq:hold;step:-0.3@2` (2DOF), `table:ref.csv`,
//! `seq:chirp:0.2,0.2,2,10@0.5;prbs:0.02,0.02@11`.
//!
//! Besides r(t), [`Reference::sample_plan`] gives its derivatives r′ … r⁽ᴷ⁾, which the model
//! feedforward uses (exact for `move:`, `r2r:`, `ramp:` and `sine:`; the slope of a table's
//! segment; zero for `step:` and `square:`, whose jumps no input can follow).
//!
//! The minimum-jerk move s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ over distance D peaks at velocity 15D/(8T)
//! and acceleration 10D/(√3·T²); its duration is T = max(15D/(8·VMAX), √(10D/(√3·AMAX))).

pub mod excitation;
mod excitation_spec;
pub mod shape;
pub mod shaper;
pub mod spec;
pub mod table;

pub use shape::{Profile, Segment, Shape, min_jerk, min_jerk_duration, profile_derivative};
pub use shaper::ReferenceShaper;
pub use table::Table;

use crate::artifact::Artifact;
use crate::error::CtlError;

/// What a spec needs from outside: joints, where they start, their limits, a file reader.
#[derive(Debug, Clone)]
pub struct ReferenceContext {
    pub joints: usize,
    /// Position each joint starts from, rad (missing entries: 0).
    pub initial: Vec<f64>,
    /// Default velocity limit of a move, rad/s, per joint.
    pub rate_max: Vec<f64>,
    /// Default acceleration limit of a move, rad/s², per joint (None: velocity only).
    pub accel_max: Option<Vec<f64>>,
    /// Reads a `table:` file.
    pub read_file: fn(&str) -> std::io::Result<String>,
}

/// A `table:` file: a regular file of at most [`model::files::MAX_TABLE_BYTES`] (a FIFO or
/// `/dev/zero` is refused, not read).
fn read_to_string(path: &str) -> std::io::Result<String> {
    model::files::read_bounded_string(
        std::path::Path::new(path),
        model::files::MAX_TABLE_BYTES,
        "reference table",
    )
    .map_err(|e| std::io::Error::other(e.detail()))
}

impl ReferenceContext {
    /// Joints and rate limits of an artifact, starting at 0, tables read from disk.
    pub fn from_artifact(a: &Artifact) -> Self {
        ReferenceContext {
            joints: a.joint_angle_measurement.len(),
            initial: vec![0.0; a.joint_angle_measurement.len()],
            rate_max: a.limits.rate_max.clone(),
            accel_max: None,
            read_file: read_to_string,
        }
    }

    /// [`ReferenceContext::from_artifact`] on a rig: moves are limited to the rig's
    /// `safety.accel_max` too, and a move asking for more is refused naming it.
    pub fn for_rig(a: &Artifact, env: &model::config::Envelope) -> Self {
        ReferenceContext {
            accel_max: Some(env.accel_max.clone()),
            ..Self::from_artifact(a)
        }
    }
}

/// One joint's reference: segments sorted by start time.
#[derive(Debug, Clone, PartialEq)]
pub struct JointRef {
    pub initial: f64,
    pub segments: Vec<Segment>,
}

impl JointRef {
    pub fn value(&self, t: f64) -> f64 {
        let k = self.segments.partition_point(|s| s.t0 <= t);
        if k == 0 {
            self.initial
        } else {
            self.segments[k - 1].value(t)
        }
    }

    /// r′(t), r″(t), … into `out` (out[k − 1] is the k-th derivative).
    pub fn derivatives(&self, t: f64, out: &mut [f64]) {
        let k = self.segments.partition_point(|s| s.t0 <= t);
        match k {
            0 => out.fill(0.0),
            _ => self.segments[k - 1].derivatives(t, out),
        }
    }

    /// When the joint's reference stops changing (∞ if it never does).
    pub fn end_time(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.end_time())
    }
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Source {
    Joints(Vec<JointRef>),
    Table(Table),
}

/// A reference for all joints, sampled with [`Reference::sample`] (allocation-free).
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    pub(crate) source: Source,
}

impl Reference {
    /// Parse a spec (grammar in the module doc).
    pub fn parse(spec: &str, ctx: &ReferenceContext) -> Result<Reference, CtlError> {
        spec::parse(spec, ctx)
    }

    /// A table reference from CSV text.
    pub fn from_csv(text: &str, joints: usize) -> Result<Reference, CtlError> {
        Ok(Reference {
            source: Source::Table(Table::parse_csv(text, joints)?),
        })
    }

    pub fn joints(&self) -> usize {
        match &self.source {
            Source::Joints(j) => j.len(),
            Source::Table(t) => t.joints,
        }
    }

    /// The per-joint segments (None for a table).
    pub fn joint_refs(&self) -> Option<&[JointRef]> {
        match &self.source {
            Source::Joints(j) => Some(j),
            Source::Table(_) => None,
        }
    }

    /// r(t), one value per joint, into `out` (extra entries of `out` are left alone).
    pub fn sample(&self, t: f64, out: &mut [f64]) {
        match &self.source {
            Source::Joints(js) => {
                for (o, j) in out.iter_mut().zip(js) {
                    *o = j.value(t);
                }
            }
            Source::Table(tab) => tab.sample(t, out),
        }
    }

    /// r(t) into `pos` (one value per joint) and its derivatives into `derivs` (`k` orders,
    /// order by order: all joints' r′, then all r″, …; `derivs.len()` = k · joints).
    /// Allocation-free.
    pub fn sample_plan(&self, t: f64, pos: &mut [f64], derivs: &mut [f64]) {
        self.sample(t, pos);
        let nj = self.joints();
        derivs.fill(0.0);
        if nj == 0 {
            return;
        }
        let orders = derivs.len() / nj;
        match &self.source {
            Source::Joints(js) => {
                // One joint's orders are strided by nj: gather them through a small buffer.
                let mut buf = [0.0; crate::validate::MAX_FF_ORDER];
                let k = orders.min(buf.len());
                for (j, jr) in js.iter().enumerate() {
                    jr.derivatives(t, &mut buf[..k]);
                    for (o, &v) in buf[..k].iter().enumerate() {
                        derivs[o * nj + j] = v;
                    }
                }
            }
            Source::Table(tab) => {
                if orders > 0 {
                    tab.slope(t, &mut derivs[..nj]);
                }
            }
        }
    }

    /// When the reference stops changing (the last table time, ∞ for periodic shapes).
    pub fn end_time(&self) -> f64 {
        match &self.source {
            Source::Joints(js) => js.iter().map(JointRef::end_time).fold(0.0, f64::max),
            Source::Table(t) => t.times.last().copied().unwrap_or(0.0),
        }
    }
}
