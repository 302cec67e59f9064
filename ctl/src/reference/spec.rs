//! The parser of reference spec strings (grammar in the module doc of [`super`]).

use super::shape::{Segment, Shape, profile_peaks, r2r_profile};
use super::table::Table;
use super::{JointRef, Reference, ReferenceContext, Source};
use crate::error::CtlError;

/// Largest magnitude accepted for any number in a spec (rad, rad/s, Hz, s).
pub const MAX_ABS: f64 = 1e6;

pub(super) struct P<'a> {
    spec: &'a str,
}

impl P<'_> {
    pub(super) fn err(&self, message: String) -> CtlError {
        // A spec comes from the command line or a command: quoted cut short.
        CtlError::Spec {
            spec: model::files::cut(self.spec, model::files::QUOTE_CHARS).into_owned(),
            message,
        }
    }

    pub(super) fn num(&self, what: &str, s: &str) -> Result<f64, CtlError> {
        let s = s.trim();
        let v: f64 = s.parse().map_err(|_| {
            let s = model::files::cut(s, model::files::QUOTE_CHARS);
            self.err(format!("{what}: {s:?} is not a number"))
        })?;
        if !v.is_finite() || v.abs() > MAX_ABS {
            return Err(self.err(format!(
                "{what}: {} is out of range (finite, |x| ≤ {MAX_ABS})",
                model::files::cut(s, model::files::QUOTE_CHARS)
            )));
        }
        Ok(v)
    }

    pub(super) fn positive(&self, what: &str, s: &str) -> Result<f64, CtlError> {
        let v = self.num(what, s)?;
        if v <= 0.0 {
            return Err(self.err(format!("{what}: {v} must be > 0")));
        }
        Ok(v)
    }

    /// `shape[@t0]` → (shape, optional t0).
    fn segment(
        &self,
        text: &str,
        vmax: f64,
        amax: Option<f64>,
    ) -> Result<(Shape, Option<f64>), CtlError> {
        let text = text.trim();
        let (body, t0) = match text.split_once('@') {
            Some((b, t)) => {
                let t0 = self.num("start time after '@'", t)?;
                if t0 < 0.0 {
                    return Err(self.err(format!("start time {t0} s must be ≥ 0")));
                }
                (b.trim(), Some(t0))
            }
            None => (text, None),
        };
        let (name, args) = match body.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a)),
            None => (body, None),
        };
        let args: Vec<&str> = args.map_or(Vec::new(), |a| a.split(',').collect());
        let want = |lo: usize, hi: usize, usage: &str| -> Result<(), CtlError> {
            if args.len() < lo || args.len() > hi {
                Err(self.err(format!(
                    "{name} takes {}, got {} argument(s) (usage: {usage})",
                    if lo == hi {
                        format!("{lo} argument(s)")
                    } else {
                        format!("{lo} to {hi} arguments")
                    },
                    args.len()
                )))
            } else {
                Ok(())
            }
        };
        let shape = match name {
            "hold" => {
                want(0, 0, "hold")?;
                Shape::Hold
            }
            "step" => {
                want(1, 1, "step:TARGET")?;
                Shape::Step {
                    target: self.num("step target", args[0])?,
                }
            }
            "ramp" => {
                want(1, 2, "ramp:RATE[,TARGET]")?;
                let rate = self.num("ramp rate", args[0])?;
                let target = args
                    .get(1)
                    .map(|a| self.num("ramp target", a))
                    .transpose()?;
                if target.is_some() && rate == 0.0 {
                    return Err(self.err("ramp rate must be non-zero to reach a target".into()));
                }
                Shape::Ramp { rate, target }
            }
            "sine" => {
                want(2, 2, "sine:AMPLITUDE,HZ")?;
                Shape::Sine {
                    amp: self.num("sine amplitude", args[0])?,
                    hz: self.positive("sine frequency", args[1])?,
                }
            }
            "square" => {
                want(2, 2, "square:AMPLITUDE,HZ")?;
                Shape::Square {
                    amp: self.num("square amplitude", args[0])?,
                    hz: self.positive("square frequency", args[1])?,
                }
            }
            "move" => {
                want(1, 3, "move:TARGET[,VMAX[,AMAX]]")?;
                let target = self.num("move target", args[0])?;
                let vmax = match args.get(1) {
                    Some(a) => self.positive("move velocity limit", a)?,
                    None => vmax,
                };
                let amax = match (args.get(2), amax) {
                    (Some(a), Some(limit)) => {
                        let a = self.positive("move acceleration limit", a)?;
                        if a > limit {
                            return Err(self.err(format!(
                                "move acceleration limit {a} rad/s² exceeds the rig's {limit} rad/s² (safety.accel_max)"
                            )));
                        }
                        Some(a)
                    }
                    (Some(a), None) => Some(self.positive("move acceleration limit", a)?),
                    (None, limit) => limit,
                };
                Shape::Move { target, vmax, amax }
            }
            "r2r" => {
                want(2, 3, "r2r:TARGET,DURATION[,SMOOTH]")?;
                let smooth = match args.get(2) {
                    None => 3,
                    Some(a) => match a.trim() {
                        "3" => 3,
                        "4" => 4,
                        "5" => 5,
                        other => {
                            return Err(self.err(format!(
                                "r2r smoothness {:?}: expected 3, 4 or 5 (derivatives at rest at both ends)",
                                model::files::cut(other, model::files::QUOTE_CHARS)
                            )));
                        }
                    },
                };
                Shape::R2r {
                    target: self.num("r2r target", args[0])?,
                    duration: self.positive("r2r duration", args[1])?,
                    smooth,
                }
            }
            "chirp" | "prbs" | "multisine" | "triangle" => {
                super::excitation_spec::parse(self, name, &args, vmax, amax)?
            }
            "" => return Err(self.err("empty segment".into())),
            "seq" | "table" => {
                return Err(self.err(format!(
                    "{name} is allowed only at the start of a joint spec (seq) or of the whole spec (table)"
                )));
            }
            other => {
                return Err(self.err(format!(
                    "unknown shape {:?} (expected hold, step, ramp, sine, square, move, r2r, chirp, prbs, \
                     multisine, triangle, seq or table)",
                    model::files::cut(other, model::files::QUOTE_CHARS)
                )));
            }
        };
        Ok((shape, t0))
    }

    /// A rest-to-rest move whose duration is given must fit the rate (and acceleration) limits:
    /// refused before it runs, naming the limit and the shortest duration that fits.
    fn check_plan(
        &self,
        seg: &Segment,
        j: usize,
        vmax: f64,
        amax: Option<f64>,
    ) -> Result<(), CtlError> {
        let Shape::R2r {
            target,
            duration,
            smooth,
        } = seg.shape
        else {
            return Ok(());
        };
        let (peak_v, peak_a) = profile_peaks(r2r_profile(smooth));
        let d = (target - seg.start).abs();
        let v = peak_v * d / duration;
        if v > vmax {
            return Err(self.err(format!(
                "r2r from {} to {target} rad in {duration} s peaks at {v:.3} rad/s, over joint {}'s \
                 rate limit rate_max = {vmax} rad/s (it needs at least {:.3} s)",
                seg.start,
                j + 1,
                peak_v * d / vmax
            )));
        }
        if let Some(amax) = amax {
            let a = peak_a * d / (duration * duration);
            if a > amax {
                return Err(self.err(format!(
                    "r2r from {} to {target} rad in {duration} s peaks at {a:.3} rad/s², over joint \
                     {}'s acceleration limit safety.accel_max = {amax} rad/s² (it needs at least {:.3} s)",
                    seg.start,
                    j + 1,
                    (peak_a * d / amax).sqrt()
                )));
            }
        }
        Ok(())
    }

    fn joint(&self, text: &str, j: usize, ctx: &ReferenceContext) -> Result<JointRef, CtlError> {
        let initial = ctx.initial.get(j).copied().unwrap_or(0.0);
        let vmax = ctx.rate_max.get(j).copied().unwrap_or(f64::NAN);
        if !(vmax.is_finite() && vmax > 0.0) {
            return Err(self.err(format!("no valid rate limit for joint {} ({vmax})", j + 1)));
        }
        let amax = ctx.accel_max.as_ref().and_then(|a| a.get(j).copied());
        let text = text.trim();
        let parts: Vec<&str> = match text.strip_prefix("seq:") {
            Some(rest) => rest.split(';').collect(),
            None => vec![text],
        };
        let mut segments: Vec<Segment> = Vec::with_capacity(parts.len());
        let mut value = initial;
        for (i, part) in parts.iter().enumerate() {
            let (shape, t0) = self.segment(part, vmax, amax).map_err(|e| match e {
                CtlError::Spec { spec, message } if parts.len() > 1 || ctx.joints > 1 => {
                    CtlError::Spec {
                        spec,
                        message: format!("joint {}, segment {}: {message}", j + 1, i + 1),
                    }
                }
                other => other,
            })?;
            let t0 = match (t0, segments.last()) {
                (Some(t), Some(prev)) if t <= prev.t0 => {
                    return Err(self.err(format!(
                        "joint {}, segment {} starts at {t} s, not after segment {} at {} s",
                        j + 1,
                        i + 1,
                        i,
                        prev.t0
                    )));
                }
                (Some(t), _) => t,
                (None, None) => 0.0,
                (None, Some(_)) => {
                    return Err(self.err(format!(
                        "joint {}, segment {} needs a start time (append @SECONDS)",
                        j + 1,
                        i + 1
                    )));
                }
            };
            if let Some(prev) = segments.last() {
                value = prev.value(t0);
            }
            let seg = Segment::new(shape, t0, value);
            self.check_plan(&seg, j, vmax, amax)?;
            segments.push(seg);
        }
        Ok(JointRef { initial, segments })
    }
}

/// Parse a spec for an artifact with `ctx.joints` joints.
pub fn parse(spec: &str, ctx: &ReferenceContext) -> Result<Reference, CtlError> {
    let p = P { spec };
    let text = spec.trim();
    if text.is_empty() {
        return Err(p.err("empty reference spec".into()));
    }
    if ctx.joints == 0 {
        return Err(p.err("the artifact has no joints".into()));
    }
    if let Some(path) = text.strip_prefix("table:") {
        let path = path.trim();
        if path.is_empty() {
            return Err(p.err("table needs a file: table:PATH.csv".into()));
        }
        let csv =
            (ctx.read_file)(path).map_err(|e| p.err(format!("cannot read table {path:?}: {e}")))?;
        let table = Table::parse_csv(&csv, ctx.joints)
            .map_err(|e| p.err(format!("table {path:?}: {e}")))?;
        return Ok(Reference {
            source: Source::Table(table),
        });
    }
    let specs: Vec<&str> = text.split('|').collect();
    if specs.len() > ctx.joints {
        return Err(p.err(format!(
            "{} joint specs joined with '|', but the artifact has {} joint(s)",
            specs.len(),
            ctx.joints
        )));
    }
    let mut joints = Vec::with_capacity(ctx.joints);
    for j in 0..ctx.joints {
        joints.push(p.joint(specs.get(j).copied().unwrap_or("hold"), j, ctx)?);
    }
    Ok(Reference {
        source: Source::Joints(joints),
    })
}
