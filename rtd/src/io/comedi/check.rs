//! Start-up checks of the configuration against the card: every signal's subdevice type, channel,
//! range and reference must exist. Each refusal names the signal; nothing is written before all
//! signals pass. The card's calibration and range tables are read here, never in the loop.

use std::path::{Path, PathBuf};

use super::config::{Aref, Line, Signal};
use super::convert::{FromVolts, InputChannel, OutputChannel, ToVolts};
use super::device::{Calibration, Device, Direction, Range, SubdeviceKind};
use super::error::ComediError;

/// An opened card and its calibration file, read at most once.
pub struct OpenCard {
    pub device: Device,
    calibration: Option<Result<Calibration, String>>,
}

impl OpenCard {
    pub fn open(path: &Path) -> Result<OpenCard, ComediError> {
        Ok(OpenCard {
            device: Device::open(path)?,
            calibration: None,
        })
    }

    fn calibration(&mut self) -> &Result<Calibration, String> {
        let dev = &self.device;
        self.calibration.get_or_insert_with(|| dev.calibration())
    }
}

fn mismatch(card: &OpenCard, signal: &str, field: &str, message: String) -> ComediError {
    ComediError::Mismatch {
        signal: signal.into(),
        field: field.into(),
        device: card.device.path().to_path_buf(),
        message,
    }
}

fn article(kind: SubdeviceKind) -> String {
    let n = kind.name();
    let a = if n.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{a} {n}")
}

/// Subdevice exists and is of one of the wanted kinds; the channel exists.
fn subdevice_and_channel(
    card: &OpenCard,
    name: &str,
    field: &str,
    subdevice: u32,
    channel: u32,
    want: &[SubdeviceKind],
) -> Result<SubdeviceKind, ComediError> {
    let n = card.device.n_subdevices()?;
    if subdevice >= n {
        return Err(mismatch(
            card,
            name,
            field,
            format!("subdevice {subdevice} does not exist (the card has {n})"),
        ));
    }
    let kind = card.device.subdevice_kind(subdevice)?;
    if !want.contains(&kind) {
        let wanted: Vec<String> = want.iter().map(|k| article(*k)).collect();
        return Err(mismatch(
            card,
            name,
            field,
            format!(
                "subdevice {subdevice} is {}, expected {}",
                article(kind),
                wanted.join(" or ")
            ),
        ));
    }
    let channels = card.device.n_channels(subdevice)?;
    if channel >= channels {
        return Err(mismatch(
            card,
            name,
            field,
            format!("channel {channel} is beyond the {channels} channels of subdevice {subdevice}"),
        ));
    }
    Ok(kind)
}

pub fn describe_ranges(ranges: &[Range]) -> String {
    let list: Vec<String> = ranges
        .iter()
        .enumerate()
        .map(|(i, r)| format!("{i}: [{}, {}] {}", r.min, r.max, r.unit_name()))
        .collect();
    list.join(", ")
}

/// The range table of a channel.
pub fn ranges(dev: &Device, subdevice: u32, channel: u32) -> Result<Vec<Range>, ComediError> {
    (0..dev.n_ranges(subdevice, channel)?)
        .map(|r| dev.range(subdevice, channel, r))
        .collect()
}

struct Analog {
    range: Range,
    maxdata: u32,
    softcal: Option<super::device::Polynomial>,
}

fn analog(
    card: &mut OpenCard,
    sig: &Signal,
    want: SubdeviceKind,
    dir: Direction,
    notes: &mut Vec<String>,
) -> Result<Analog, ComediError> {
    let (s, c) = (sig.subdevice, sig.channel);
    subdevice_and_channel(card, &sig.name, &sig.field, s, c, &[want])?;
    let table = ranges(&card.device, s, c)?;
    let Some(&range) = table.get(sig.range as usize) else {
        return Err(mismatch(
            card,
            &sig.name,
            &sig.field,
            format!(
                "range {} does not exist on subdevice {s} channel {c} (it has {})",
                sig.range,
                describe_ranges(&table)
            ),
        ));
    };
    let flags = card.device.subdevice_flags(s)?;
    if flags & sig.aref.flag() == 0 {
        let ok: Vec<&str> = [Aref::Ground, Aref::Common, Aref::Diff, Aref::Other]
            .into_iter()
            .filter(|a| flags & a.flag() != 0)
            .map(Aref::name)
            .collect();
        return Err(mismatch(
            card,
            &sig.name,
            &sig.field,
            format!(
                "aref {} is not supported by subdevice {s} (it supports {})",
                sig.aref.name(),
                ok.join(", ")
            ),
        ));
    }
    let maxdata = card.device.maxdata(s, c)?;
    if maxdata < 2 {
        return Err(mismatch(
            card,
            &sig.name,
            &sig.field,
            format!("maxdata {maxdata}: not an analog channel"),
        ));
    }
    let mut softcal = None;
    if flags & comedi_sys::SDF_SOFT_CALIBRATED != 0 {
        let field = sig.field.clone();
        match card.calibration() {
            Ok(cal) => match cal.softcal(s, c, sig.range, dir) {
                Some(p) => softcal = Some(p),
                None => notes.push(format!(
                    "{field} ({}): {} has no polynomial for subdevice {s} channel {c} range {}; using the range table",
                    sig.name, cal.path, sig.range
                )),
            },
            Err(why) => notes.push(format!(
                "{field} ({}): the card is software-calibrated but {why}; using the uncalibrated range table",
                sig.name
            )),
        }
    }
    Ok(Analog {
        range,
        maxdata,
        softcal,
    })
}

pub fn input(
    card: &mut OpenCard,
    sig: &Signal,
    notes: &mut Vec<String>,
) -> Result<InputChannel, ComediError> {
    let a = analog(
        card,
        sig,
        SubdeviceKind::AnalogInput,
        Direction::ToPhysical,
        notes,
    )?;
    let to = a.softcal.map_or(ToVolts::Table(a.range), ToVolts::Softcal);
    Ok(InputChannel {
        to,
        maxdata: a.maxdata,
        scale: sig.scale,
        offset: sig.offset,
    })
}

pub fn output(
    card: &mut OpenCard,
    sig: &Signal,
    notes: &mut Vec<String>,
) -> Result<OutputChannel, ComediError> {
    let a = analog(
        card,
        sig,
        SubdeviceKind::AnalogOutput,
        Direction::FromPhysical,
        notes,
    )?;
    if a.range.min > 0.0 || a.range.max < 0.0 {
        return Err(mismatch(
            card,
            &sig.name,
            &sig.field,
            format!(
                "range {} [{}, {}] cannot output the safe 0 V",
                sig.range, a.range.min, a.range.max
            ),
        ));
    }
    let from = a
        .softcal
        .map_or(FromVolts::Table(a.range), FromVolts::Softcal);
    Ok(OutputChannel {
        from,
        range: a.range,
        maxdata: a.maxdata,
        scale: sig.scale,
        offset: sig.offset,
    })
}

/// The heartbeat must be a line of a digital output or digital I/O subdevice.
pub fn heartbeat(card: &OpenCard, line: &Line) -> Result<SubdeviceKind, ComediError> {
    subdevice_and_channel(
        card,
        "heartbeat",
        "io.heartbeat",
        line.subdevice,
        line.channel,
        &[SubdeviceKind::DigitalOutput, SubdeviceKind::DigitalIo],
    )
}

/// The device of a signal: its own, else the default.
pub fn device_of(own: &Option<PathBuf>, default: &Path) -> PathBuf {
    own.clone().unwrap_or_else(|| default.to_path_buf())
}
