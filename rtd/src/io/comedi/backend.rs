//! [`ComediBackend`]: the rig's signals on one or more Comedi cards. Per cycle and card, one
//! `comedi_do_insnlist` reads every input and one writes every output plus the heartbeat; the
//! lists and their data are built at start-up, so the loop allocates nothing.

use std::path::{Path, PathBuf};

use super::check::{self, OpenCard};
use super::config::IoConfig;
use super::convert::{InputChannel, OutputChannel};
use super::device::{Device, Errno};
use super::error::ComediError;
use super::insn::{Insn, InsnList, Op};
use super::safety::{self, SafeWrite};
use crate::io::{Backend, IoFault};

struct Card {
    device: Device,
    reads: InsnList,
    writes: InsnList,
    /// 0 V on every DAC of this card, computed at start-up.
    safe: InsnList,
}

struct InputSlot {
    card: usize,
    insn: usize,
    ch: InputChannel,
}

struct OutputSlot {
    card: usize,
    insn: usize,
    ch: OutputChannel,
}

struct Heartbeat {
    card: usize,
    insn: usize,
    level: bool,
}

/// The Comedi backend. Dropping it writes the safe output and closes the cards.
pub struct ComediBackend {
    cards: Vec<Card>,
    inputs: Vec<InputSlot>,
    outputs: Vec<OutputSlot>,
    heartbeat: Option<Heartbeat>,
    input_names: Vec<String>,
    output_names: Vec<String>,
    notes: Vec<String>,
    safety_id: u64,
}

fn fault(e: Errno, otherwise: IoFault) -> IoFault {
    if e.is_vanished() {
        IoFault::Vanished
    } else {
        otherwise
    }
}

/// Opens the cards of `io` (signals without their own `device` use `dev`), checks every signal
/// against them, configures the heartbeat line, and writes the safe output once. A mismatch is
/// refused before anything is written to the card.
pub fn open(dev: &Path, io: &IoConfig) -> Result<ComediBackend, ComediError> {
    let mut opened: Vec<(PathBuf, OpenCard)> = Vec::new();
    let mut card_of = |path: PathBuf| -> Result<usize, ComediError> {
        if let Some(i) = opened.iter().position(|(p, _)| *p == path) {
            return Ok(i);
        }
        let card = OpenCard::open(&path)?;
        opened.push((path, card));
        Ok(opened.len() - 1)
    };
    // Resolve every signal's card first (opening is not writing).
    let in_cards: Vec<usize> = io
        .inputs
        .iter()
        .map(|s| card_of(check::device_of(&s.device, dev)))
        .collect::<Result<_, _>>()?;
    let out_cards: Vec<usize> = io
        .outputs
        .iter()
        .map(|s| card_of(check::device_of(&s.device, dev)))
        .collect::<Result<_, _>>()?;
    let hb_card = io
        .heartbeat
        .as_ref()
        .map(|h| card_of(check::device_of(&h.device, dev)))
        .transpose()?;

    let mut notes = Vec::new();
    let mut reads: Vec<Vec<Insn>> = vec![Vec::new(); opened.len()];
    let mut writes: Vec<Vec<Insn>> = vec![Vec::new(); opened.len()];
    let mut inputs = Vec::with_capacity(io.inputs.len());
    for (sig, &c) in io.inputs.iter().zip(&in_cards) {
        let ch = check::input(&mut opened[c].1, sig, &mut notes)?;
        inputs.push(InputSlot {
            card: c,
            insn: reads[c].len(),
            ch,
        });
        reads[c].push(Insn {
            op: Op::Read,
            subdevice: sig.subdevice,
            channel: sig.channel,
            range: sig.range,
            aref: sig.aref.code(),
        });
    }
    let mut outputs = Vec::with_capacity(io.outputs.len());
    for (sig, &c) in io.outputs.iter().zip(&out_cards) {
        let ch = check::output(&mut opened[c].1, sig, &mut notes)?;
        outputs.push(OutputSlot {
            card: c,
            insn: writes[c].len(),
            ch,
        });
        writes[c].push(Insn {
            op: Op::Write,
            subdevice: sig.subdevice,
            channel: sig.channel,
            range: sig.range,
            aref: sig.aref.code(),
        });
    }
    let mut heartbeat = None;
    let mut hb_kind = None;
    if let (Some(line), Some(c)) = (&io.heartbeat, hb_card) {
        hb_kind = Some(check::heartbeat(&opened[c].1, line)?);
        heartbeat = Some(Heartbeat {
            card: c,
            insn: writes[c].len(),
            level: false,
        });
        // INSN_BITS addresses 32 lines from a base channel.
        writes[c].push(Insn {
            op: Op::Bits,
            subdevice: line.subdevice,
            channel: line.channel & !31,
            range: 0,
            aref: 0,
        });
    }
    // Every check passed: from here on the card may be written.
    if let (Some(line), Some(c), Some(super::device::SubdeviceKind::DigitalIo)) =
        (&io.heartbeat, hb_card, hb_kind)
    {
        opened[c]
            .1
            .device
            .dio_config_output(line.subdevice, line.channel)?;
    }
    let mut plans: Vec<(PathBuf, Vec<SafeWrite>)> = opened
        .iter()
        .map(|(p, _)| (p.clone(), Vec::new()))
        .collect();
    for (slot, sig) in outputs.iter().zip(&io.outputs) {
        plans[slot.card].1.push(SafeWrite {
            subdevice: sig.subdevice,
            channel: sig.channel,
            range: sig.range,
            aref: sig.aref.code(),
            code: slot.ch.safe_code(),
        });
    }
    let cards: Vec<Card> = opened
        .into_iter()
        .enumerate()
        .map(|(c, (_, card))| {
            let safe_spec: Vec<Insn> = writes[c]
                .iter()
                .copied()
                .filter(|i| i.op == Op::Write)
                .collect();
            let mut safe = InsnList::new(&safe_spec);
            for (i, w) in plans[c].1.iter().enumerate() {
                safe.set_word(i, 0, w.code);
            }
            Card {
                device: card.device,
                reads: InsnList::new(&reads[c]),
                writes: InsnList::new(&writes[c]),
                safe,
            }
        })
        .collect();
    let mut backend = ComediBackend {
        cards,
        inputs,
        outputs,
        heartbeat,
        input_names: io.inputs.iter().map(|s| s.name.clone()).collect(),
        output_names: io.outputs.iter().map(|s| s.name.clone()).collect(),
        notes,
        safety_id: safety::register(plans),
    };
    if let (Some(hb), Some(line)) = (&backend.heartbeat, &io.heartbeat) {
        let (c, i) = (hb.card, hb.insn);
        backend.cards[c]
            .writes
            .set_word(i, 0, 1 << (line.channel & 31));
    }
    for note in &backend.notes {
        tracing::warn!("{note}");
    }
    safety::install_panic_hook();
    if let Err(f) = backend.write_safe() {
        let device = backend
            .cards
            .first()
            .map(|c| c.device.path().to_path_buf())
            .unwrap_or_default();
        return Err(ComediError::Safe {
            device,
            message: f.to_string(),
        });
    }
    Ok(backend)
}

impl ComediBackend {
    /// Input names, in measurement order (check them against the controller's).
    pub fn input_names(&self) -> &[String] {
        &self.input_names
    }

    /// Output names, in actuator order.
    pub fn output_names(&self) -> &[String] {
        &self.output_names
    }

    /// Start-up remarks (e.g. a software-calibrated card without its calibration file).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// How each input converts ("software calibration" or "range table").
    pub fn input_conversions(&self) -> Vec<&'static str> {
        self.inputs.iter().map(|s| s.ch.to.describe()).collect()
    }

    /// How each output converts.
    pub fn output_conversions(&self) -> Vec<&'static str> {
        self.outputs.iter().map(|s| s.ch.from.describe()).collect()
    }
}

impl Backend for ComediBackend {
    fn n_measurements(&self) -> usize {
        self.inputs.len()
    }

    fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    fn read(&mut self, y: &mut [f64]) -> Result<(), IoFault> {
        if y.len() != self.inputs.len() {
            return Err(IoFault::Read);
        }
        for card in &mut self.cards {
            if card.reads.is_empty() {
                continue;
            }
            let done = card
                .device
                .execute(&mut card.reads)
                .map_err(|e| fault(e, IoFault::Read))?;
            if done < card.reads.len() {
                return Err(IoFault::Read);
            }
        }
        for (i, (slot, y)) in self.inputs.iter().zip(y.iter_mut()).enumerate() {
            let raw = self.cards[slot.card].reads.word(slot.insn, 0);
            *y = slot
                .ch
                .physical(raw)
                .ok_or(IoFault::Saturated { channel: i as u16 })?;
        }
        Ok(())
    }

    fn write(&mut self, u: &[f64]) -> Result<(), IoFault> {
        if u.len() != self.outputs.len() {
            return Err(IoFault::Write);
        }
        for (slot, &u) in self.outputs.iter().zip(u) {
            let code = slot.ch.code(u).ok_or(IoFault::Write)?;
            self.cards[slot.card].writes.set_word(slot.insn, 0, code);
        }
        let next = self.heartbeat.as_ref().map(|hb| !hb.level);
        if let (Some(hb), Some(level)) = (&self.heartbeat, next) {
            let mask = self.cards[hb.card].writes.word(hb.insn, 0);
            self.cards[hb.card]
                .writes
                .set_word(hb.insn, 1, if level { mask } else { 0 });
        }
        for card in &mut self.cards {
            if card.writes.is_empty() {
                continue;
            }
            let done = card
                .device
                .execute(&mut card.writes)
                .map_err(|e| fault(e, IoFault::Write))?;
            if done < card.writes.len() {
                return Err(IoFault::Write);
            }
        }
        if let (Some(hb), Some(level)) = (&mut self.heartbeat, next) {
            hb.level = level;
        }
        Ok(())
    }

    /// 0 V on every DAC: one list per card; if it fails, every channel alone, so that one bad
    /// channel does not leave the others driven. The heartbeat is left alone: it stops toggling,
    /// which is what opens an external watchdog.
    fn write_safe(&mut self) -> Result<(), IoFault> {
        let mut first = None;
        for card in &mut self.cards {
            if card.safe.is_empty() {
                continue;
            }
            if card.device.execute(&mut card.safe) == Ok(card.safe.len()) {
                continue;
            }
            for i in 0..card.safe.len() {
                match card.device.execute_one(&mut card.safe, i) {
                    Ok(1) => {}
                    Ok(_) => {
                        first.get_or_insert(IoFault::Write);
                    }
                    Err(e) => {
                        first.get_or_insert(fault(e, IoFault::Write));
                    }
                }
            }
        }
        first.map_or(Ok(()), Err)
    }
}

impl Drop for ComediBackend {
    fn drop(&mut self) {
        let _ = self.write_safe();
        safety::deregister(self.safety_id);
    }
}
