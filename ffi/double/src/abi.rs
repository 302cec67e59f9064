//! The C structs of comedi.h / comedilib.h that cross the ABI, written out by hand: the double
//! must not link the real libcomedi (through `comedi-sys`) because it replaces it.

/// `comedi_insn` (comedi.h).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct comedi_insn {
    pub insn: u32,
    pub n: u32,
    pub data: *mut u32,
    pub subdev: u32,
    pub chanspec: u32,
    pub unused: [u32; 3],
}

/// `comedi_insnlist` (comedi.h).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct comedi_insnlist {
    pub n_insns: u32,
    pub insns: *mut comedi_insn,
}

/// `comedi_range` (comedilib.h).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct comedi_range {
    pub min: f64,
    pub max: f64,
    pub unit: u32,
}

/// `comedi_polynomial_t` (comedilib.h): Σ coefficients[k]·(x − expansion_origin)ᵏ, k ≤ order.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct comedi_polynomial_t {
    pub coefficients: [f64; 4],
    pub expansion_origin: f64,
    pub order: u32,
}

pub const INSN_READ: u32 = 0x0400_0000;
pub const INSN_WRITE: u32 = 0x0800_0001;
pub const INSN_BITS: u32 = 0x0C00_0002;
pub const INSN_CONFIG: u32 = 0x0C00_0003;
pub const SDF_SOFT_CALIBRATED: i32 = 0x2000;
pub const SDF_READABLE: i32 = 0x0001_0000;
pub const SDF_WRITABLE: i32 = 0x0002_0000;

/// `CR_CHAN`, `CR_RANGE`, `CR_AREF` of a channel specifier.
pub fn unpack(chanspec: u32) -> (u32, u32, u32) {
    (
        chanspec & 0xffff,
        (chanspec >> 16) & 0xff,
        (chanspec >> 24) & 0x3,
    )
}
