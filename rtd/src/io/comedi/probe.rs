//! `rtd probe`: what a card offers, like `comedi_board_info`, and a starting `[io]` section.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::check::{describe_ranges, ranges};
use super::config::Aref;
use super::device::{Device, Range, SubdeviceKind};
use super::error::ComediError;

#[derive(Debug, Clone, Serialize)]
pub struct BoardInfo {
    pub device: PathBuf,
    pub driver: String,
    pub board: String,
    pub subdevices: Vec<SubdeviceInfo>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SubdeviceInfo {
    pub index: u32,
    pub kind: String,
    pub channels: u32,
    /// Of channel 0 (comedilib can make it channel-specific).
    pub maxdata: u32,
    /// Of channel 0.
    pub ranges: Vec<RangeInfo>,
    pub arefs: Vec<String>,
    pub soft_calibrated: bool,
    /// Calibration: "hardware or none", "software: <file>", or why the file is missing.
    pub calibration: String,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct RangeInfo {
    pub min: f64,
    pub max: f64,
    pub unit: &'static str,
}

impl From<Range> for RangeInfo {
    fn from(r: Range) -> RangeInfo {
        RangeInfo {
            min: r.min,
            max: r.max,
            unit: r.unit_name(),
        }
    }
}

fn analog(kind: SubdeviceKind) -> bool {
    matches!(
        kind,
        SubdeviceKind::AnalogInput | SubdeviceKind::AnalogOutput
    )
}

/// Reads the board's description (opening the card, writing nothing).
pub fn probe_board(dev: &Path) -> Result<BoardInfo, ComediError> {
    let d = Device::open(dev)?;
    let mut calibration: Option<Result<String, String>> = None;
    let mut subdevices = Vec::new();
    for s in 0..d.n_subdevices()? {
        let kind = d.subdevice_kind(s)?;
        let channels = d.n_channels(s).unwrap_or(0);
        let flags = d.subdevice_flags(s).unwrap_or(0);
        let (maxdata, table) = if channels > 0 && kind != SubdeviceKind::Unused {
            (
                d.maxdata(s, 0).unwrap_or(0),
                ranges(&d, s, 0).unwrap_or_default(),
            )
        } else {
            (0, Vec::new())
        };
        let soft = flags & comedi_sys::SDF_SOFT_CALIBRATED != 0;
        let cal = if soft {
            let c = calibration.get_or_insert_with(|| d.calibration().map(|c| c.path.clone()));
            match c {
                Ok(path) => format!("software: {path}"),
                Err(why) => format!("software, but {why}"),
            }
        } else {
            "hardware or none".to_string()
        };
        let arefs = [Aref::Ground, Aref::Common, Aref::Diff, Aref::Other]
            .into_iter()
            .filter(|a| analog(kind) && flags & a.flag() != 0)
            .map(|a| a.name().to_string())
            .collect();
        subdevices.push(SubdeviceInfo {
            index: s,
            kind: kind.name().to_string(),
            channels,
            maxdata,
            ranges: table.into_iter().map(RangeInfo::from).collect(),
            arefs,
            soft_calibrated: soft,
            calibration: cal,
        });
    }
    Ok(BoardInfo {
        device: dev.to_path_buf(),
        driver: d.driver_name(),
        board: d.board_name(),
        subdevices,
    })
}

/// The range to start with: the widest one holding 0 V.
fn start_range(ranges: &[RangeInfo]) -> usize {
    let mut best = 0;
    for (i, r) in ranges.iter().enumerate() {
        let b = &ranges[best];
        let holds = |r: &RangeInfo| r.min <= 0.0 && r.max >= 0.0;
        if (holds(r) && !holds(b)) || (holds(r) == holds(b) && r.max - r.min > b.max - b.min) {
            best = i;
        }
    }
    best
}

/// A starting `[io]` section: four inputs on the first analog-input subdevice (the 1DOF rig's
/// potentiometer, tachometer and two strain gauges), one output per analog-output channel up to
/// two, and the heartbeat on the first digital output line. Names and scales are placeholders.
pub fn starting_io_section(b: &BoardInfo) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "[io]\ndevice = {:?}", b.device.to_string_lossy());
    let find = |k: SubdeviceKind| {
        b.subdevices
            .iter()
            .find(|x| x.kind == k.name() && x.channels > 0)
    };
    let names = ["pot1", "tacho1", "sg1_1", "sg1_2"];
    if let Some(ai) = find(SubdeviceKind::AnalogInput) {
        let r = start_range(&ai.ranges);
        let aref = ai.arefs.first().map_or("ground", String::as_str);
        for (c, name) in names.iter().enumerate().take(ai.channels as usize) {
            let _ = writeln!(
                s,
                "\n[[io.inputs]]\nname = {name:?}  # rename to the controller's measurement\nsubdevice = {}\nchannel = {c}\nrange = {r}  # {} to {} {}\naref = {aref:?}\nscale = 1.0  # SI per volt: calibrate the sensor\noffset = 0.0",
                ai.index,
                ai.ranges.get(r).map_or(0.0, |x| x.min),
                ai.ranges.get(r).map_or(0.0, |x| x.max),
                ai.ranges.get(r).map_or("", |x| x.unit)
            );
        }
    } else {
        let _ = writeln!(s, "# no analog input subdevice on this card");
    }
    if let Some(ao) = find(SubdeviceKind::AnalogOutput) {
        let r = start_range(&ao.ranges);
        let aref = ao.arefs.first().map_or("ground", String::as_str);
        for c in 0..ao.channels.min(2) {
            let _ = writeln!(
                s,
                "\n[[io.outputs]]\nname = \"u{}\"  # rename to the controller's actuator\nsubdevice = {}\nchannel = {c}\nrange = {r}\naref = {aref:?}\nscale = 1.0  # amplifier volts per DAC volt\noffset = 0.0",
                c + 1,
                ao.index
            );
        }
    } else {
        let _ = writeln!(s, "# no analog output subdevice on this card");
    }
    let line = find(SubdeviceKind::DigitalOutput).or_else(|| find(SubdeviceKind::DigitalIo));
    match line {
        Some(d) => {
            let _ = writeln!(
                s,
                "\n[io.heartbeat]  # toggled every cycle: wire it to the watchdog relay\nsubdevice = {}\nchannel = 0",
                d.index
            );
        }
        None => {
            let _ = writeln!(
                s,
                "\n# no digital output for a heartbeat: see docs/comedi.md"
            );
        }
    }
    s
}

/// The listing `rtd probe` prints: the board, each subdevice, and a starting `[io]` section.
pub fn render(b: &BoardInfo) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "device: {}\ndriver: {}\nboard: {}\nsubdevices: {}",
        b.device.display(),
        b.driver,
        b.board,
        b.subdevices.len()
    );
    for d in &b.subdevices {
        let _ = writeln!(
            s,
            "  subdevice {}: {}, {} channels, maxdata {}",
            d.index, d.kind, d.channels, d.maxdata
        );
        if !d.ranges.is_empty() {
            let table: Vec<Range> = d
                .ranges
                .iter()
                .map(|r| Range {
                    min: r.min,
                    max: r.max,
                    unit: unit_code(r.unit),
                })
                .collect();
            let _ = writeln!(s, "    ranges: {}", describe_ranges(&table));
        }
        if !d.arefs.is_empty() {
            let _ = writeln!(s, "    aref: {}", d.arefs.join(", "));
        }
        let _ = writeln!(s, "    calibration: {}", d.calibration);
    }
    let _ = writeln!(
        s,
        "\n# A starting I/O section for the rig file (see docs/comedi.md):\n"
    );
    s.push_str(&starting_io_section(b));
    s
}

fn unit_code(unit: &str) -> u32 {
    match unit {
        "V" => comedi_sys::UNIT_volt,
        "mA" => comedi_sys::UNIT_mA,
        _ => comedi_sys::UNIT_none,
    }
}

/// [`probe_board`] then [`render`].
pub fn probe(dev: &Path) -> Result<String, ComediError> {
    probe_board(dev).map(|b| render(&b))
}
