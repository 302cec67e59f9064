//! Validation of commands received on `flexarm/<rig>/command`, before any reaches the loop.
//!
//! A command is accepted only if its kind is known, every argument is finite, the arguments it
//! uses are inside the limits of the running controller and the ones it does not use are 0.
//! Anything else is answered with an [`EventKind::CommandRejected`] event and dropped.
//!
//! [`EventKind::CommandRejected`]: super::EventKind::CommandRejected

use super::sample::{Command, CommandKind, MAX_J, N_ARGS};
use std::fmt;

/// The ranges commands must respect, from the controller artifact and its guards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandLimits {
    /// Joints of the controller (reference arguments used).
    pub n_j: usize,
    /// Reference range per joint, rad: the joint range less the guards' reference margin, the
    /// range the shaper clamps to, so that an accepted reference never drives the joint into
    /// its fault limit.
    pub joint_min: [f64; MAX_J],
    pub joint_max: [f64; MAX_J],
    /// Payload override range, kg (the schedule's payload grid).
    pub payload_min: f64,
    pub payload_max: f64,
}

impl CommandLimits {
    /// [`CommandLimits::new`] with the default guards ([`ctl::GuardLimits::defaults_for`]), those
    /// [`ctl::Runner`] starts with.
    pub fn from_artifact(a: &ctl::Artifact) -> Self {
        Self::new(a, &ctl::GuardLimits::defaults_for(a))
    }

    /// Reference range from `limits` less `guards.reference_margin` (pass the guards the
    /// runner runs with), payload range from the payload axis (empty range, so every override
    /// rejected, when the schedule has no payload axis).
    pub fn new(a: &ctl::Artifact, guards: &ctl::GuardLimits) -> Self {
        let n_j = a.limits.joint_min.len().min(MAX_J);
        let mut joint_min = [0.0; MAX_J];
        let mut joint_max = [0.0; MAX_J];
        let shaper = ctl::ReferenceShaper::with_margin(
            &a.limits.joint_min,
            &a.limits.joint_max,
            &guards.reference_margin,
            &a.limits.rate_max,
            a.ts,
        );
        let (lo, hi) = shaper.range();
        joint_min[..n_j].copy_from_slice(&lo[..n_j]);
        joint_max[..n_j].copy_from_slice(&hi[..n_j]);
        let (payload_min, payload_max) = a
            .payload_range()
            .unwrap_or((f64::INFINITY, f64::NEG_INFINITY));
        CommandLimits {
            n_j,
            joint_min,
            joint_max,
            payload_min,
            payload_max,
        }
    }
}

/// Why a command was rejected. `Copy`, formatted into the event's fixed reason text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rejection {
    UnknownKind(u32),
    NotFinite {
        arg: usize,
        value: f64,
    },
    ReferenceRange {
        joint: usize,
        value: f64,
        min: f64,
        max: f64,
    },
    PayloadRange {
        value: f64,
        min: f64,
        max: f64,
    },
    /// An argument the kind does not use is not 0.
    UnusedArg {
        kind: CommandKind,
        arg: usize,
        value: f64,
    },
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Rejection::UnknownKind(k) => write!(f, "unknown command kind {k}"),
            Rejection::NotFinite { arg, value } => write!(f, "arg {arg} is not finite ({value})"),
            Rejection::ReferenceRange {
                joint,
                value,
                min,
                max,
            } => {
                // The shaped range: the joint range less the guards' reference margin.
                write!(
                    f,
                    "reference joint {joint}: {value} rad outside shaped range [{min}, {max}]"
                )
            }
            Rejection::PayloadRange { value, min, max } => {
                write!(f, "payload {value} kg outside [{min}, {max}]")
            }
            Rejection::UnusedArg { kind, arg, value } => {
                write!(
                    f,
                    "{} uses no arg {arg}, got {value} (must be 0)",
                    kind.name()
                )
            }
        }
    }
}

/// Checks `c` against `limits`; returns its kind when it may be forwarded to the loop.
pub fn validate(c: &Command, limits: &CommandLimits) -> Result<CommandKind, Rejection> {
    let kind = CommandKind::from_code(c.kind).ok_or(Rejection::UnknownKind(c.kind))?;
    if let Some((arg, &value)) = c.args.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Rejection::NotFinite { arg, value });
    }
    let used = match kind {
        CommandKind::Start | CommandKind::Stop | CommandKind::PayloadRelease => 0,
        CommandKind::Reference => {
            for j in 0..limits.n_j {
                let (value, min, max) = (c.args[j], limits.joint_min[j], limits.joint_max[j]);
                if !(min..=max).contains(&value) {
                    return Err(Rejection::ReferenceRange {
                        joint: j,
                        value,
                        min,
                        max,
                    });
                }
            }
            limits.n_j
        }
        CommandKind::PayloadOverride => {
            let (value, min, max) = (c.args[0], limits.payload_min, limits.payload_max);
            if !(min..=max).contains(&value) {
                return Err(Rejection::PayloadRange { value, min, max });
            }
            1
        }
    };
    if let Some(arg) = (used..N_ARGS).find(|&i| c.args[i] != 0.0) {
        return Err(Rejection::UnusedArg {
            kind,
            arg,
            value: c.args[arg],
        });
    }
    Ok(kind)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIM: CommandLimits = CommandLimits {
        n_j: 2,
        joint_min: [-1.5, -2.0],
        joint_max: [1.5, 2.0],
        payload_min: 0.0,
        payload_max: 0.5,
    };

    #[test]
    fn accepts_in_range_commands() {
        let ok = [
            Command::new(CommandKind::Start, 1, [0.0; 4]),
            Command::new(CommandKind::Stop, 2, [0.0; 4]),
            Command::new(CommandKind::Reference, 3, [1.5, -2.0, 0.0, 0.0]),
            Command::new(CommandKind::PayloadOverride, 4, [0.25, 0.0, 0.0, 0.0]),
            Command::new(CommandKind::PayloadRelease, 5, [0.0; 4]),
        ];
        for c in ok {
            assert_eq!(validate(&c, &LIM), Ok(c.kind().unwrap()));
        }
    }

    #[test]
    fn rejects_each_defect_with_its_reason() {
        let cases = [
            (
                Command {
                    kind: 99,
                    id: 0,
                    args: [0.0; 4],
                },
                "unknown command kind 99",
            ),
            (
                Command::new(CommandKind::Reference, 0, [f64::NAN, 0.0, 0.0, 0.0]),
                "arg 0 is not finite",
            ),
            (
                Command::new(CommandKind::Stop, 0, [0.0, 0.0, 0.0, f64::INFINITY]),
                "arg 3 is not finite",
            ),
            (
                Command::new(CommandKind::Reference, 0, [0.0, 2.5, 0.0, 0.0]),
                "reference joint 1: 2.5 rad",
            ),
            (
                Command::new(CommandKind::PayloadOverride, 0, [0.6, 0.0, 0.0, 0.0]),
                "payload 0.6 kg outside",
            ),
            (
                Command::new(CommandKind::PayloadOverride, 0, [-0.1, 0.0, 0.0, 0.0]),
                "payload -0.1 kg",
            ),
            (
                Command::new(CommandKind::Reference, 0, [0.0, 0.0, 1.0, 0.0]),
                "reference uses no arg 2",
            ),
            (
                Command::new(CommandKind::Start, 0, [1.0, 0.0, 0.0, 0.0]),
                "start uses no arg 0",
            ),
        ];
        for (c, msg) in cases {
            let r = validate(&c, &LIM).unwrap_err();
            assert!(r.to_string().contains(msg), "{c:?}: {r}");
        }
    }

    #[test]
    fn payload_override_without_payload_axis_is_rejected() {
        let lim = CommandLimits {
            payload_min: f64::INFINITY,
            payload_max: f64::NEG_INFINITY,
            ..LIM
        };
        let c = Command::new(CommandKind::PayloadOverride, 0, [0.0; 4]);
        assert!(matches!(
            validate(&c, &lim),
            Err(Rejection::PayloadRange { .. })
        ));
    }
}
