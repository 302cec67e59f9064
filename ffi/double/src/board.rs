//! The board the double pretends to be, read from the TOML file named by `COMEDI_DOUBLE_BOARD`.
//!
//! ```toml
//! board = "flexarm-double"
//! driver = "comedi_double"
//! devices = ["/dev/comedi0"]       # paths that open (default: any)
//! [[subdevices]]
//! type = "ai"                      # unused ai ao di do dio counter timer memory calib proc serial pwm
//! channels = 16
//! maxdata = 65535
//! ranges = [{ min = -10.0, max = 10.0 }, { min = 0.0, max = 5.0 }]
//! soft_calibrated = false          # true: SDF_SOFT_CALIBRATED, polynomials from [[calibration]]
//! [[calibration]]
//! subdevice = 0
//! channel = 0
//! range = 0
//! direction = "to_physical"        # or "from_physical"
//! coefficients = [-10.0, 0.00030518]
//! expansion_origin = 0.0
//! [[inputs]]                       # what an analog input reads; unlisted channels read 0 V
//! subdevice = 0
//! channel = 0
//! loopback = { subdevice = 1, channel = 0 }   # or volts = [..] or codes = [..] (last one held)
//! [faults]
//! read_error_at = 3                # the 3rd list holding a read fails (-1, EIO)
//! short_read_at = 3                # ... completes one instruction fewer
//! saturate_at = 3                  # ... its first read returns maxdata
//! vanish_after = 10                # after 10 lists every call fails with ENODEV
//! [plant]                          # optional: model's simulated rig drives the inputs
//! rig = "configs/rig1dof-horizontal.toml"   # its [io] section is the channel map
//! dt = 0.001                       # plant time per output list (the loop period)
//! seed = 1
//! ```

use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Board {
    #[serde(default = "default_board")]
    pub board: String,
    #[serde(default = "default_driver")]
    pub driver: String,
    /// Device paths that open; empty: every path opens the card.
    #[serde(default)]
    pub devices: Vec<String>,
    #[serde(default)]
    pub subdevices: Vec<Subdevice>,
    #[serde(default)]
    pub calibration: Vec<Polynomial>,
    #[serde(default)]
    pub inputs: Vec<Input>,
    #[serde(default)]
    pub faults: Faults,
    /// The simulated rig behind the card ([`crate::plant`]).
    #[serde(default)]
    pub plant: Option<crate::plant::PlantConfig>,
}

fn default_board() -> String {
    "flexarm-double".into()
}

fn default_driver() -> String {
    "comedi_double".into()
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Subdevice {
    #[serde(rename = "type")]
    pub kind: String,
    pub channels: u32,
    #[serde(default = "default_maxdata")]
    pub maxdata: u32,
    #[serde(default)]
    pub ranges: Vec<Range>,
    #[serde(default)]
    pub soft_calibrated: bool,
    /// Analog references the subdevice accepts ("ground", "common", "diff", "other"); unset:
    /// ground, common and diff for "ai", ground for the others.
    #[serde(default)]
    pub arefs: Option<Vec<String>>,
}

impl Subdevice {
    /// The SDF_GROUND.. SDF_OTHER flags of the accepted references.
    pub fn aref_flags(&self) -> i32 {
        let default: &[&str] = if self.kind == "ai" {
            &["ground", "common", "diff"]
        } else {
            &["ground"]
        };
        let names: Vec<&str> = match &self.arefs {
            Some(v) => v.iter().map(String::as_str).collect(),
            None => default.to_vec(),
        };
        names
            .iter()
            .map(|n| match *n {
                "ground" => 0x0010_0000,
                "common" => 0x0020_0000,
                "diff" => 0x0040_0000,
                "other" => 0x0080_0000,
                _ => 0,
            })
            .fold(0, |a, b| a | b)
    }
}

fn default_maxdata() -> u32 {
    1
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    /// comedi.h units: 0 volt, 1 mA, 2 none.
    #[serde(default)]
    pub unit: u32,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Polynomial {
    pub subdevice: u32,
    pub channel: u32,
    pub range: u32,
    pub direction: Direction,
    pub coefficients: Vec<f64>,
    #[serde(default)]
    pub expansion_origin: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    ToPhysical,
    FromPhysical,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Input {
    pub subdevice: u32,
    pub channel: u32,
    #[serde(default)]
    pub loopback: Option<Channel>,
    #[serde(default)]
    pub volts: Vec<f64>,
    #[serde(default)]
    pub codes: Vec<u32>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    pub subdevice: u32,
    pub channel: u32,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Faults {
    pub read_error_at: Option<u64>,
    pub short_read_at: Option<u64>,
    pub saturate_at: Option<u64>,
    pub vanish_after: Option<u64>,
}

/// comedi.h `enum comedi_subdevice_type` code of a type name.
pub fn subdevice_type_code(kind: &str) -> Option<i32> {
    const NAMES: [&str; 13] = [
        "unused", "ai", "ao", "di", "do", "dio", "counter", "timer", "memory", "calib", "proc",
        "serial", "pwm",
    ];
    NAMES.iter().position(|n| *n == kind).map(|i| i as i32)
}

impl Board {
    /// A 16-bit card with 16 AI (±10 V, ±5 V, 0..10 V), 2 AO (±10 V) and 8 DIO, no calibration.
    pub fn default_card() -> Board {
        let bipolar = Range {
            min: -10.0,
            max: 10.0,
            unit: 0,
        };
        Board {
            board: default_board(),
            driver: default_driver(),
            devices: Vec::new(),
            subdevices: vec![
                Subdevice {
                    kind: "ai".into(),
                    channels: 16,
                    maxdata: 65535,
                    ranges: vec![
                        bipolar,
                        Range {
                            min: -5.0,
                            max: 5.0,
                            unit: 0,
                        },
                        Range {
                            min: 0.0,
                            max: 10.0,
                            unit: 0,
                        },
                    ],
                    soft_calibrated: false,
                    arefs: None,
                },
                Subdevice {
                    kind: "ao".into(),
                    channels: 2,
                    maxdata: 65535,
                    ranges: vec![bipolar],
                    soft_calibrated: false,
                    arefs: None,
                },
                Subdevice {
                    kind: "dio".into(),
                    channels: 8,
                    maxdata: 1,
                    ranges: vec![Range {
                        min: 0.0,
                        max: 5.0,
                        unit: 0,
                    }],
                    soft_calibrated: false,
                    arefs: None,
                },
            ],
            calibration: Vec::new(),
            inputs: Vec::new(),
            faults: Faults::default(),
            plant: None,
        }
    }

    /// Checks what the C functions rely on; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        for (i, s) in self.subdevices.iter().enumerate() {
            if subdevice_type_code(&s.kind).is_none() {
                return Err(format!("subdevices[{i}].type: unknown type {:?}", s.kind));
            }
            for a in s.arefs.iter().flatten() {
                if !["ground", "common", "diff", "other"].contains(&a.as_str()) {
                    return Err(format!("subdevices[{i}].arefs: unknown reference {a:?}"));
                }
            }
            if s.maxdata == 0 {
                return Err(format!("subdevices[{i}].maxdata: must be > 0"));
            }
        }
        for (i, p) in self.calibration.iter().enumerate() {
            if p.coefficients.is_empty() || p.coefficients.len() > 4 {
                return Err(format!("calibration[{i}].coefficients: need 1 to 4"));
            }
        }
        Ok(())
    }
}
