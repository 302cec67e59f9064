//! Raw codes ↔ SI values of one channel: the card's conversion (software-calibration polynomial
//! or range table, chosen at start-up) followed by the sensor's affine map SI = scale·v + offset.

use super::device::{Polynomial, Range};

/// Raw code → volts at the terminal.
#[derive(Debug, Clone, Copy)]
pub enum ToVolts {
    /// `comedi_to_physical` with the calibration file's polynomial.
    Softcal(Polynomial),
    /// `comedi_to_phys` with the range table.
    Table(Range),
}

/// Volts at the terminal → raw code.
#[derive(Debug, Clone, Copy)]
pub enum FromVolts {
    /// `comedi_from_physical` with the calibration file's polynomial.
    Softcal(Polynomial),
    /// `comedi_from_phys` with the range table.
    Table(Range),
}

impl ToVolts {
    pub fn describe(&self) -> &'static str {
        match self {
            ToVolts::Softcal(_) => "software calibration",
            ToVolts::Table(_) => "range table",
        }
    }
}

impl FromVolts {
    pub fn describe(&self) -> &'static str {
        match self {
            FromVolts::Softcal(_) => "software calibration",
            FromVolts::Table(_) => "range table",
        }
    }
}

/// An analog input: y = scale·v(raw) + offset.
#[derive(Debug, Clone, Copy)]
pub struct InputChannel {
    pub to: ToVolts,
    pub maxdata: u32,
    pub scale: f64,
    pub offset: f64,
}

impl InputChannel {
    /// The SI value of a raw code; `None` for a code at a range limit (0 or maxdata), where the
    /// true value is unknown: the caller reports it, never clips it.
    pub fn physical(&self, raw: u32) -> Option<f64> {
        if raw == 0 || raw >= self.maxdata {
            return None;
        }
        let v = match &self.to {
            ToVolts::Softcal(p) => p.to_physical(raw),
            ToVolts::Table(r) => r.to_phys(raw, self.maxdata),
        };
        v.is_finite().then_some(self.scale * v + self.offset)
    }
}

/// An analog output: the DAC gets v = (u − offset)/scale, held inside its range.
#[derive(Debug, Clone, Copy)]
pub struct OutputChannel {
    pub from: FromVolts,
    pub range: Range,
    pub maxdata: u32,
    pub scale: f64,
    pub offset: f64,
}

impl OutputChannel {
    /// The raw code for an SI command `u`; `None` for a non-finite command. A command beyond the
    /// range is held at the range limit (the controller limits its output; the DAC cannot do more).
    pub fn code(&self, u: f64) -> Option<u32> {
        if !u.is_finite() {
            return None;
        }
        Some(self.code_of_volts((u - self.offset) / self.scale))
    }

    /// The raw code of `v` volts at the terminal, clamped to the range first: comedilib's
    /// `comedi_from_physical` does not clamp, and a value past the range end wraps below 0 to a
    /// code near 2³².
    pub fn code_of_volts(&self, v: f64) -> u32 {
        let v = v.clamp(self.range.min, self.range.max);
        match &self.from {
            FromVolts::Table(r) => r.from_phys(v, self.maxdata),
            FromVolts::Softcal(p) => {
                let code = p.from_physical(v);
                if code <= self.maxdata {
                    code
                } else if v < 0.5 * (self.range.min + self.range.max) {
                    0
                } else {
                    self.maxdata
                }
            }
        }
    }

    /// The code of 0 V at the terminal: the safe output.
    pub fn safe_code(&self) -> u32 {
        self.code_of_volts(0.0)
    }
}
