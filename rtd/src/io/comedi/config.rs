//! The `[io]` section of a rig file: which card channel carries each signal and how its volts map
//! to SI units. Read in two stages: [`RawIo`] mirrors the TOML, [`IoConfig`] holds only checked
//! values. The `model` crate ignores this table.
//!
//! ```toml
//! [io]
//! device = "/dev/comedi0"          # default for every signal; `rtd --comedi DEV` replaces it
//!
//! [[io.inputs]]                    # in the controller's measurement order
//! name = "theta_b1"
//! subdevice = 0
//! channel = 0
//! range = 0                        # index into the channel's range table (see `rtd probe`)
//! aref = "ground"                  # ground | common | diff | other
//! scale = 0.5236                   # y = scale·v + offset (SI per volt)
//! offset = 0.0
//!
//! [[io.outputs]]                   # in the controller's input order
//! name = "u1"
//! subdevice = 1
//! channel = 0
//! range = 0
//! scale = 1.0                      # u = scale·v + offset, so the DAC gets v = (u − offset)/scale
//!
//! [io.heartbeat]                   # optional: a digital line toggled every cycle
//! subdevice = 2
//! channel = 0
//! ```

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::error::ComediError;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawIo {
    pub device: Option<PathBuf>,
    #[serde(default)]
    pub inputs: Vec<RawSignal>,
    #[serde(default)]
    pub outputs: Vec<RawSignal>,
    pub heartbeat: Option<RawLine>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSignal {
    pub name: String,
    pub device: Option<PathBuf>,
    pub subdevice: u32,
    pub channel: u32,
    #[serde(default)]
    pub range: u32,
    #[serde(default)]
    pub aref: Option<String>,
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLine {
    pub device: Option<PathBuf>,
    pub subdevice: u32,
    pub channel: u32,
}

/// The analog reference of a channel (comedi.h `AREF_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aref {
    Ground,
    Common,
    Diff,
    Other,
}

impl Aref {
    fn parse(s: &str) -> Option<Aref> {
        Some(match s {
            "ground" => Aref::Ground,
            "common" => Aref::Common,
            "diff" => Aref::Diff,
            "other" => Aref::Other,
            _ => return None,
        })
    }

    /// The `AREF_*` code.
    pub fn code(self) -> u32 {
        match self {
            Aref::Ground => comedi_sys::AREF_GROUND,
            Aref::Common => comedi_sys::AREF_COMMON,
            Aref::Diff => comedi_sys::AREF_DIFF,
            Aref::Other => comedi_sys::AREF_OTHER,
        }
    }

    /// The `SDF_*` subdevice flag saying the reference is supported.
    pub fn flag(self) -> u32 {
        match self {
            Aref::Ground => comedi_sys::SDF_GROUND,
            Aref::Common => comedi_sys::SDF_COMMON,
            Aref::Diff => comedi_sys::SDF_DIFF,
            Aref::Other => comedi_sys::SDF_OTHER,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Aref::Ground => "ground",
            Aref::Common => "common",
            Aref::Diff => "diff",
            Aref::Other => "other",
        }
    }
}

/// One analog signal, checked: a finite non-zero scale and a finite offset.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    pub name: String,
    /// `io.inputs[3]` or `io.outputs[0]`: where it came from, for messages.
    pub field: String,
    /// `None`: the section's (or the command line's) device.
    pub device: Option<PathBuf>,
    pub subdevice: u32,
    pub channel: u32,
    pub range: u32,
    pub aref: Aref,
    /// SI = scale·volts + offset.
    pub scale: f64,
    pub offset: f64,
}

/// The heartbeat line: a digital output toggled once per cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub device: Option<PathBuf>,
    pub subdevice: u32,
    pub channel: u32,
}

/// The validated `[io]` section.
#[derive(Debug, Clone, PartialEq)]
pub struct IoConfig {
    /// The file it came from (for messages).
    pub origin: PathBuf,
    pub device: Option<PathBuf>,
    pub inputs: Vec<Signal>,
    pub outputs: Vec<Signal>,
    pub heartbeat: Option<Line>,
}

#[derive(Deserialize)]
struct RigFile {
    io: Option<toml::Value>,
}

impl IoConfig {
    /// Parses the `[io]` table of a rig file (every other table is ignored); `origin` names the
    /// file in messages.
    pub fn from_rig_toml(text: &str, origin: &Path) -> Result<IoConfig, ComediError> {
        let err = |field: &str, message: String| ComediError::Config {
            origin: origin.to_path_buf(),
            field: field.into(),
            message,
        };
        let rig: RigFile =
            toml::from_str(text).map_err(|e| err("(toml)", model::files::toml_error(&e, text)))?;
        let io = rig.io.ok_or_else(|| {
            err(
                "io",
                "no [io] section: run `rtd probe` for a starting one".into(),
            )
        })?;
        let raw = RawIo::deserialize(io).map_err(|e| err("io", e.to_string()))?;
        IoConfig::from_raw(raw, origin)
    }

    /// Checks a raw section: at least one input and one output, unique names, finite scales and
    /// offsets, known references, and no card channel used twice.
    pub fn from_raw(raw: RawIo, origin: &Path) -> Result<IoConfig, ComediError> {
        let err = |field: String, message: String| ComediError::Config {
            origin: origin.to_path_buf(),
            field,
            message,
        };
        if raw.inputs.is_empty() {
            return Err(err(
                "io.inputs".into(),
                "no inputs: list every measurement".into(),
            ));
        }
        if raw.outputs.is_empty() {
            return Err(err(
                "io.outputs".into(),
                "no outputs: list every actuator".into(),
            ));
        }
        let mut names = HashSet::new();
        let mut channels = HashSet::new();
        let mut check = |list: &str, raws: Vec<RawSignal>| -> Result<Vec<Signal>, ComediError> {
            let mut out = Vec::with_capacity(raws.len());
            for (i, r) in raws.into_iter().enumerate() {
                let field = format!("{list}[{i}]");
                if r.name.trim().is_empty() {
                    return Err(err(format!("{field}.name"), "empty name".into()));
                }
                if !names.insert(r.name.clone()) {
                    return Err(err(
                        format!("{field}.name"),
                        format!("{:?} is used twice", r.name),
                    ));
                }
                if !r.scale.is_finite() || r.scale == 0.0 {
                    return Err(err(
                        format!("{field}.scale"),
                        format!("{} is not a finite non-zero number", r.scale),
                    ));
                }
                if !r.offset.is_finite() {
                    return Err(err(
                        format!("{field}.offset"),
                        format!("{} is not finite", r.offset),
                    ));
                }
                let aref = match r.aref.as_deref() {
                    None => Aref::Ground,
                    Some(s) => Aref::parse(s).ok_or_else(|| {
                        err(
                            format!("{field}.aref"),
                            format!("{s:?}: expected ground, common, diff or other"),
                        )
                    })?,
                };
                let key = (r.device.clone(), r.subdevice, r.channel);
                if !channels.insert(key) {
                    return Err(err(
                        field.clone(),
                        format!(
                            "subdevice {} channel {} is already used by another signal",
                            r.subdevice, r.channel
                        ),
                    ));
                }
                out.push(Signal {
                    name: r.name,
                    field,
                    device: r.device,
                    subdevice: r.subdevice,
                    channel: r.channel,
                    range: r.range,
                    aref,
                    scale: r.scale,
                    offset: r.offset,
                });
            }
            Ok(out)
        };
        let inputs = check("io.inputs", raw.inputs)?;
        let outputs = check("io.outputs", raw.outputs)?;
        let heartbeat = raw.heartbeat.map(|h| Line {
            device: h.device,
            subdevice: h.subdevice,
            channel: h.channel,
        });
        if let Some(h) = &heartbeat
            && channels.contains(&(h.device.clone(), h.subdevice, h.channel))
        {
            return Err(err(
                "io.heartbeat".into(),
                format!(
                    "subdevice {} channel {} is already used by a signal",
                    h.subdevice, h.channel
                ),
            ));
        }
        Ok(IoConfig {
            origin: origin.to_path_buf(),
            device: raw.device,
            inputs,
            outputs,
            heartbeat,
        })
    }

    /// Input names in measurement order.
    pub fn input_names(&self) -> Vec<&str> {
        self.inputs.iter().map(|s| s.name.as_str()).collect()
    }

    /// Output names in actuator order.
    pub fn output_names(&self) -> Vec<&str> {
        self.outputs.iter().map(|s| s.name.as_str()).collect()
    }
}
