//! The simulated card: subdevices, the last value of every output, the input sources, the
//! fault schedule, and the execution of instruction lists.

use std::collections::HashMap;
use std::ffi::CString;

use crate::abi::{self, comedi_insn, comedi_range};
use crate::board::{Board, subdevice_type_code};
use crate::convert;
use crate::record::{InsnRecord, ListRecord, Record};

pub const EIO: i32 = libc::EIO;
pub const EINVAL: i32 = libc::EINVAL;
pub const ENODEV: i32 = libc::ENODEV;

pub struct State {
    pub board: Board,
    pub board_name: CString,
    pub driver_name: CString,
    /// Per subdevice, its range table; boxed so the pointers `comedi_get_range` returns stay put.
    pub ranges: Vec<Box<[comedi_range]>>,
    /// Last (code, range) written to each (subdevice, channel).
    outputs: HashMap<(u32, u32), (u32, u32)>,
    /// Digital lines, one word per subdevice.
    bits: HashMap<u32, u32>,
    /// Next script position of each analog input.
    cursor: HashMap<(u32, u32), usize>,
    calls: u64,
    read_lists: u64,
    pub vanished: bool,
    pub record: Record,
    plant: Option<crate::plant::Plant>,
    /// An output list wrote one of the plant's DACs: advance it after the list.
    drove: bool,
}

impl State {
    pub fn new(board: Board) -> Result<State, String> {
        board.validate()?;
        let name = |s: &str, what: &str| {
            CString::new(s).map_err(|_| format!("{what}: contains a NUL byte"))
        };
        let ranges = board
            .subdevices
            .iter()
            .map(|s| {
                s.ranges
                    .iter()
                    .map(|r| comedi_range {
                        min: r.min,
                        max: r.max,
                        unit: r.unit,
                    })
                    .collect::<Vec<_>>()
                    .into_boxed_slice()
            })
            .collect();
        let plant = board
            .plant
            .as_ref()
            .map(crate::plant::Plant::new)
            .transpose()?;
        Ok(State {
            plant,
            drove: false,
            board_name: name(&board.board, "board")?,
            driver_name: name(&board.driver, "driver")?,
            record: Record {
                board: board.board.clone(),
                ..Record::default()
            },
            board,
            ranges,
            outputs: HashMap::new(),
            bits: HashMap::new(),
            cursor: HashMap::new(),
            calls: 0,
            read_lists: 0,
            vanished: false,
        })
    }

    pub fn type_code(&self, subdev: u32) -> Option<i32> {
        self.board
            .subdevices
            .get(subdev as usize)
            .and_then(|s| subdevice_type_code(&s.kind))
    }

    pub fn flags(&self, subdev: u32) -> Option<i32> {
        let s = self.board.subdevices.get(subdev as usize)?;
        let mut f = 0;
        match s.kind.as_str() {
            "ai" | "di" => f |= abi::SDF_READABLE,
            "ao" | "do" => f |= abi::SDF_WRITABLE,
            "dio" => f |= abi::SDF_READABLE | abi::SDF_WRITABLE,
            _ => {}
        }
        if s.soft_calibrated {
            f |= abi::SDF_SOFT_CALIBRATED;
        }
        f |= s.aref_flags();
        Some(f)
    }

    /// Runs one instruction list with the kernel's semantics: instructions in order, the first
    /// failing one fails the whole call (−1 and an errno); otherwise the count completed.
    ///
    /// # Safety
    /// `insns` must hold `n` valid instructions whose `data` point at `n` words each.
    pub unsafe fn do_insnlist(&mut self, insns: &[comedi_insn]) -> Result<i32, i32> {
        self.calls += 1;
        let has_read = insns.iter().any(|i| i.insn == abi::INSN_READ);
        let faults = self.board.faults.clone();
        if self.vanished || faults.vanish_after.is_some_and(|n| self.calls > n) {
            self.vanished = true;
            // SAFETY: forwarded from the caller.
            unsafe { self.log(insns, insns.len(), -1) };
            return Err(ENODEV);
        }
        let k = if has_read {
            self.read_lists += 1;
            self.read_lists
        } else {
            0
        };
        if has_read && faults.read_error_at == Some(k) {
            // SAFETY: forwarded from the caller.
            unsafe { self.log(insns, 0, -1) };
            return Err(EIO);
        }
        if has_read && let Some(p) = self.plant.as_mut() {
            p.sample();
        }
        self.drove = false;
        let limit = if has_read && faults.short_read_at == Some(k) {
            insns.len().saturating_sub(1)
        } else {
            insns.len()
        };
        for insn in &insns[..limit] {
            // SAFETY: forwarded from the caller.
            if let Err(e) = unsafe { self.execute(insn) } {
                // SAFETY: forwarded from the caller.
                unsafe { self.log(insns, insns.len(), -1) };
                return Err(e);
            }
        }
        if has_read
            && faults.saturate_at == Some(k)
            && let Some(first) = insns[..limit].iter().find(|i| i.insn == abi::INSN_READ)
        {
            let maxdata = self
                .maxdata(first.subdev, abi::unpack(first.chanspec).0)
                .unwrap_or(1);
            // SAFETY: a read instruction with n ≥ 1 (checked in execute) and valid data.
            unsafe { *first.data = maxdata };
        }
        if self.drove
            && let Some(p) = self.plant.as_mut()
        {
            p.step();
        }
        // SAFETY: forwarded from the caller.
        unsafe { self.log(insns, insns.len(), limit as i32) };
        Ok(limit as i32)
    }

    pub fn maxdata(&self, subdev: u32, _chan: u32) -> Option<u32> {
        self.board
            .subdevices
            .get(subdev as usize)
            .map(|s| s.maxdata)
    }

    fn check(&self, insn: &comedi_insn) -> Result<(&crate::board::Subdevice, u32, u32), i32> {
        let s = self
            .board
            .subdevices
            .get(insn.subdev as usize)
            .ok_or(EINVAL)?;
        let (chan, range, aref) = abi::unpack(insn.chanspec);
        if chan >= s.channels {
            return Err(EINVAL);
        }
        if matches!(s.kind.as_str(), "ai" | "ao") && s.aref_flags() & (0x0010_0000 << aref) == 0 {
            return Err(EINVAL);
        }
        if insn.insn != abi::INSN_BITS && !s.ranges.is_empty() && range as usize >= s.ranges.len() {
            return Err(EINVAL);
        }
        Ok((s, chan, range))
    }

    /// # Safety
    /// `insn.data` must point at `insn.n` writable words.
    unsafe fn execute(&mut self, insn: &comedi_insn) -> Result<(), i32> {
        let (sub, chan, range) = self.check(insn)?;
        let kind = sub.kind.clone();
        let maxdata = sub.maxdata;
        if insn.n > 0 && insn.data.is_null() {
            return Err(EINVAL);
        }
        // SAFETY: the caller guarantees `n` words behind `data`.
        let data = unsafe { std::slice::from_raw_parts_mut(insn.data, insn.n as usize) };
        let key = (insn.subdev, chan);
        match (insn.insn, kind.as_str()) {
            (abi::INSN_READ, "ai") => {
                if data.is_empty() {
                    return Err(EINVAL);
                }
                for d in data.iter_mut() {
                    *d = self.sample(key, range, maxdata);
                }
            }
            (abi::INSN_READ, "di" | "dio") => {
                let word = self.bits.get(&insn.subdev).copied().unwrap_or(0);
                data.fill((word >> chan) & 1);
            }
            (abi::INSN_WRITE, "ao") => {
                for &d in data.iter() {
                    if d > maxdata {
                        return Err(EINVAL);
                    }
                    self.outputs.insert(key, (d, range));
                    let volts = self.output_volts(key);
                    if let Some(p) = self.plant.as_mut() {
                        self.drove |= p.drive(key, volts);
                    }
                }
            }
            (abi::INSN_WRITE, "do" | "dio") => {
                let word = self.bits.entry(insn.subdev).or_insert(0);
                for &d in data.iter() {
                    *word = (*word & !(1 << chan)) | (u32::from(d != 0) << chan);
                }
            }
            (abi::INSN_BITS, "di" | "do" | "dio") => {
                if data.len() != 2 {
                    return Err(EINVAL);
                }
                let word = self.bits.entry(insn.subdev).or_insert(0);
                let (mask, bits) = (data[0] << chan, data[1] << chan);
                *word = (*word & !mask) | (bits & mask);
                data[1] = *word >> chan;
            }
            _ => return Err(EINVAL),
        }
        Ok(())
    }

    /// The volts on an output terminal: its last code through its range (0 V before any write),
    /// the formula of comedi_to_phys without its NaN at the limits.
    fn output_volts(&self, key: (u32, u32)) -> f64 {
        let Some(&(code, r)) = self.outputs.get(&key) else {
            return 0.0;
        };
        let out = self
            .ranges
            .get(key.0 as usize)
            .and_then(|t| t.get(r as usize));
        let omax = self.maxdata(key.0, key.1).unwrap_or(1);
        out.map_or(0.0, |o| {
            f64::from(code) / f64::from(omax) * (o.max - o.min) + o.min
        })
    }

    /// The code an analog input reads now, in range `range` of its subdevice.
    fn sample(&mut self, key: (u32, u32), range: u32, maxdata: u32) -> u32 {
        let rng = self
            .ranges
            .get(key.0 as usize)
            .and_then(|r| r.get(range as usize))
            .copied();
        if let Some(v) = self.plant.as_ref().and_then(|p| p.volts(key)) {
            return convert::from_phys(v, rng.as_ref(), maxdata);
        }
        let Some(input) = self
            .board
            .inputs
            .iter()
            .find(|i| (i.subdevice, i.channel) == key)
            .cloned()
        else {
            return convert::from_phys(0.0, rng.as_ref(), maxdata);
        };
        let pos = self.cursor.entry(key).or_insert(0);
        let at = *pos;
        *pos += 1;
        if let Some(src) = input.loopback {
            let volts = self.output_volts((src.subdevice, src.channel));
            return convert::from_phys(volts, rng.as_ref(), maxdata);
        }
        if !input.codes.is_empty() {
            return input.codes[at.min(input.codes.len() - 1)];
        }
        if !input.volts.is_empty() {
            let v = input.volts[at.min(input.volts.len() - 1)];
            return convert::from_phys(v, rng.as_ref(), maxdata);
        }
        convert::from_phys(0.0, rng.as_ref(), maxdata)
    }

    /// # Safety
    /// As for [`State::do_insnlist`]; data of the first `with_data` instructions are copied.
    unsafe fn log(&mut self, insns: &[comedi_insn], with_data: usize, returned: i32) {
        let insns = insns
            .iter()
            .enumerate()
            .map(|(k, i)| {
                let (channel, range, aref) = abi::unpack(i.chanspec);
                let data = if k < with_data && !i.data.is_null() {
                    // SAFETY: the caller guarantees `n` words behind `data`.
                    unsafe { std::slice::from_raw_parts(i.data, i.n as usize) }.to_vec()
                } else {
                    Vec::new()
                };
                InsnRecord {
                    insn: match i.insn {
                        abi::INSN_READ => "read".into(),
                        abi::INSN_WRITE => "write".into(),
                        abi::INSN_BITS => "bits".into(),
                        abi::INSN_CONFIG => "config".into(),
                        other => other.to_string(),
                    },
                    subdevice: i.subdev,
                    channel,
                    range,
                    aref,
                    data,
                }
            })
            .collect();
        self.record.insnlists.push(ListRecord { returned, insns });
    }
}
