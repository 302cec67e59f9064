//! A preallocated instruction list: the `comedi_insn` array and the data words its instructions
//! point at, built once at start-up and reused every cycle without allocation.

use std::ptr::NonNull;

use comedi_sys as sys;

/// What an instruction does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// One sample of an analog or digital input.
    Read,
    /// One sample to an analog or digital output.
    Write,
    /// `INSN_BITS` on a digital subdevice: data[0] = mask, data[1] = bits (relative to `channel`,
    /// the base channel, a multiple of 32).
    Bits,
}

/// One instruction of a list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Insn {
    pub op: Op,
    pub subdevice: u32,
    pub channel: u32,
    pub range: u32,
    pub aref: u32,
}

/// Words of data per instruction: reads and writes use one, bits two.
const WORDS: usize = 2;

pub struct InsnList {
    insns: Box<[sys::comedi_insn]>,
    /// `WORDS` per instruction, owned here, reached only through the instructions' pointers.
    data: NonNull<[sys::lsampl_t]>,
}

// SAFETY: the pointers refer only to this list's own heap data, which moves with it.
unsafe impl Send for InsnList {}

impl InsnList {
    pub fn new(spec: &[Insn]) -> InsnList {
        let words: Box<[sys::lsampl_t]> = vec![0; spec.len() * WORDS].into_boxed_slice();
        let data = NonNull::from(Box::leak(words));
        let base = data.as_ptr() as *mut sys::lsampl_t;
        let insns = spec
            .iter()
            .enumerate()
            .map(|(i, s)| sys::comedi_insn {
                insn: match s.op {
                    Op::Read => sys::INSN_READ,
                    Op::Write => sys::INSN_WRITE,
                    Op::Bits => sys::INSN_BITS,
                },
                n: if s.op == Op::Bits { 2 } else { 1 },
                // SAFETY: i·WORDS < len of the allocation.
                data: unsafe { base.add(i * WORDS) },
                subdev: s.subdevice,
                chanspec: sys::cr_pack(s.channel, s.range, s.aref),
                unused: [0; 3],
            })
            .collect();
        InsnList { insns, data }
    }

    pub fn len(&self) -> usize {
        self.insns.len()
    }

    pub fn is_empty(&self) -> bool {
        self.insns.is_empty()
    }

    /// Word `k` of instruction `i` (panics on a bad index: indices are fixed at start-up).
    pub fn word(&self, i: usize, k: usize) -> u32 {
        assert!(k < WORDS);
        // SAFETY: the instruction's pointer refers to WORDS words of self.data.
        unsafe { *self.insns[i].data.add(k) }
    }

    pub fn set_word(&mut self, i: usize, k: usize, v: u32) {
        assert!(k < WORDS);
        // SAFETY: as in `word`; &mut self excludes other access.
        unsafe { *self.insns[i].data.add(k) = v };
    }

    pub(super) fn as_raw(&mut self) -> sys::comedi_insnlist {
        sys::comedi_insnlist {
            n_insns: self.insns.len() as u32,
            insns: self.insns.as_mut_ptr(),
        }
    }

    pub(super) fn as_raw_one(&mut self, i: usize) -> sys::comedi_insnlist {
        sys::comedi_insnlist {
            n_insns: 1,
            insns: &mut self.insns[i],
        }
    }
}

impl Drop for InsnList {
    fn drop(&mut self) {
        // SAFETY: leaked from a Box in `new`, freed once.
        drop(unsafe { Box::from_raw(self.data.as_ptr()) });
    }
}
