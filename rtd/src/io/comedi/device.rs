//! The safe wrapper over `comedi-sys`: an open card, its queries, its calibration, and the
//! conversion polynomials. Every raw pointer of comedilib stays inside this module and
//! [`super::insn`]; the backend above sees plain values.

use std::ffi::{CStr, CString};
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

use comedi_sys as sys;

use super::error::ComediError;
use super::insn::InsnList;

/// comedi.h `enum comedi_subdevice_type`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SubdeviceKind {
    Unused,
    AnalogInput,
    AnalogOutput,
    DigitalInput,
    DigitalOutput,
    DigitalIo,
    Counter,
    Timer,
    Memory,
    Calibration,
    Processor,
    Serial,
    Pwm,
}

impl SubdeviceKind {
    fn from_code(code: u32) -> Option<SubdeviceKind> {
        use sys::comedi_subdevice_type as t;
        Some(match code {
            t::COMEDI_SUBD_UNUSED => SubdeviceKind::Unused,
            t::COMEDI_SUBD_AI => SubdeviceKind::AnalogInput,
            t::COMEDI_SUBD_AO => SubdeviceKind::AnalogOutput,
            t::COMEDI_SUBD_DI => SubdeviceKind::DigitalInput,
            t::COMEDI_SUBD_DO => SubdeviceKind::DigitalOutput,
            t::COMEDI_SUBD_DIO => SubdeviceKind::DigitalIo,
            t::COMEDI_SUBD_COUNTER => SubdeviceKind::Counter,
            t::COMEDI_SUBD_TIMER => SubdeviceKind::Timer,
            t::COMEDI_SUBD_MEMORY => SubdeviceKind::Memory,
            t::COMEDI_SUBD_CALIB => SubdeviceKind::Calibration,
            t::COMEDI_SUBD_PROC => SubdeviceKind::Processor,
            t::COMEDI_SUBD_SERIAL => SubdeviceKind::Serial,
            t::COMEDI_SUBD_PWM => SubdeviceKind::Pwm,
            _ => return None,
        })
    }

    /// The short name `comedi_board_info` uses.
    pub fn name(self) -> &'static str {
        match self {
            SubdeviceKind::Unused => "unused",
            SubdeviceKind::AnalogInput => "analog input",
            SubdeviceKind::AnalogOutput => "analog output",
            SubdeviceKind::DigitalInput => "digital input",
            SubdeviceKind::DigitalOutput => "digital output",
            SubdeviceKind::DigitalIo => "digital I/O",
            SubdeviceKind::Counter => "counter",
            SubdeviceKind::Timer => "timer",
            SubdeviceKind::Memory => "memory",
            SubdeviceKind::Calibration => "calibration",
            SubdeviceKind::Processor => "processor",
            SubdeviceKind::Serial => "serial I/O",
            SubdeviceKind::Pwm => "pwm",
        }
    }
}

/// One entry of a channel's range table (`comedi_range`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    /// `UNIT_volt`, `UNIT_mA` or `UNIT_none`.
    pub unit: u32,
}

impl Range {
    pub fn unit_name(&self) -> &'static str {
        match self.unit {
            sys::UNIT_volt => "V",
            sys::UNIT_mA => "mA",
            _ => "",
        }
    }

    fn raw(&self) -> sys::comedi_range {
        sys::comedi_range {
            min: self.min,
            max: self.max,
            unit: self.unit,
        }
    }

    /// `comedi_to_phys`: v = min + (max − min)·raw/maxdata (NaN at 0 and maxdata).
    pub fn to_phys(&self, raw: u32, maxdata: u32) -> f64 {
        let mut r = self.raw();
        // SAFETY: a valid range on the stack; comedilib only reads it.
        unsafe { sys::comedi_to_phys(raw, &mut r, maxdata) }
    }

    /// `comedi_from_phys`: raw = ⌊(v − min)/(max − min)·maxdata + ½⌋, clamped to [0, maxdata].
    pub fn from_phys(&self, v: f64, maxdata: u32) -> u32 {
        let mut r = self.raw();
        // SAFETY: a valid range on the stack; comedilib only reads it.
        unsafe { sys::comedi_from_phys(v, &mut r, maxdata) }
    }
}

/// A software-calibration polynomial Σₖ cₖ·(x − x₀)ᵏ (`comedi_polynomial_t`).
#[derive(Debug, Clone, Copy)]
pub struct Polynomial(sys::comedi_polynomial_t);

impl Polynomial {
    /// `comedi_to_physical` of a raw code.
    pub fn to_physical(&self, raw: u32) -> f64 {
        // SAFETY: a valid polynomial owned by self.
        unsafe { sys::comedi_to_physical(raw, &self.0) }
    }

    /// `comedi_from_physical` of a value (NOT clamped by comedilib: clamp `v` to the range and the
    /// result to maxdata first).
    pub fn from_physical(&self, v: f64) -> u32 {
        // SAFETY: a valid polynomial owned by self.
        unsafe { sys::comedi_from_physical(v, &self.0) }
    }

    /// Coefficients c₀..c_order and the expansion origin x₀.
    pub fn coefficients(&self) -> (&[f64], f64) {
        let n = (self.0.order as usize + 1).min(self.0.coefficients.len());
        (&self.0.coefficients[..n], self.0.expansion_origin)
    }
}

/// Which way a calibration polynomial converts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    ToPhysical,
    FromPhysical,
}

/// A parsed calibration file (`comedi_calibration_t`), freed on drop.
pub struct Calibration {
    ptr: NonNull<sys::comedi_calibration_t>,
    pub path: String,
}

impl Calibration {
    /// The software-calibration polynomial of a channel and range, if the file has one.
    pub fn softcal(
        &self,
        subdevice: u32,
        channel: u32,
        range: u32,
        dir: Direction,
    ) -> Option<Polynomial> {
        let dir = match dir {
            Direction::ToPhysical => sys::comedi_conversion_direction::COMEDI_TO_PHYSICAL,
            Direction::FromPhysical => sys::comedi_conversion_direction::COMEDI_FROM_PHYSICAL,
        };
        let mut p = sys::comedi_polynomial_t::default();
        // SAFETY: a live calibration and a writable polynomial on the stack.
        let rc = unsafe {
            sys::comedi_get_softcal_converter(
                subdevice,
                channel,
                range,
                dir,
                self.ptr.as_ptr(),
                &mut p,
            )
        };
        (rc == 0).then_some(Polynomial(p))
    }
}

impl Drop for Calibration {
    fn drop(&mut self) {
        // SAFETY: returned by comedi_parse_calibration_file, freed once.
        unsafe { sys::comedi_cleanup_calibration(self.ptr.as_ptr()) };
    }
}

/// A comedilib error number (`comedi_errno`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Errno(pub i32);

impl Errno {
    fn last() -> Errno {
        // SAFETY: no arguments; reads comedilib's error state.
        Errno(unsafe { sys::comedi_errno() })
    }

    /// The device is gone (unplugged, driver detached).
    pub fn is_vanished(self) -> bool {
        self.0 == libc::ENODEV || self.0 == libc::ENXIO
    }

    /// `comedi_strerror` (allocates: not for the loop).
    pub fn message(self) -> String {
        // SAFETY: comedi_strerror returns a static string or NULL.
        let p = unsafe { sys::comedi_strerror(self.0) };
        if p.is_null() {
            format!("error {}", self.0)
        } else {
            // SAFETY: a NUL-terminated static string.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    }
}

/// An open card (`comedi_t`), closed on drop.
pub struct Device {
    ptr: NonNull<sys::comedi_t>,
    path: PathBuf,
}

// SAFETY: a comedi_t is a file descriptor plus cached tables; comedilib has no thread affinity.
// The backend owns each Device and uses it from one thread at a time.
unsafe impl Send for Device {}

impl Device {
    pub fn open(path: &Path) -> Result<Device, ComediError> {
        let open_err = |message: String| ComediError::Open {
            device: path.to_path_buf(),
            message,
        };
        let c = CString::new(path.as_os_str().as_bytes())
            .map_err(|_| open_err("the path contains a NUL byte".into()))?;
        // SAFETY: a valid NUL-terminated path.
        let ptr = unsafe { sys::comedi_open(c.as_ptr()) };
        match NonNull::new(ptr) {
            Some(ptr) => Ok(Device {
                ptr,
                path: path.to_path_buf(),
            }),
            None => Err(open_err(Errno::last().message())),
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn query_err(&self, what: String) -> ComediError {
        ComediError::Query {
            device: self.path.clone(),
            what,
            message: Errno::last().message(),
        }
    }

    fn string(&self, p: *const std::ffi::c_char) -> String {
        if p.is_null() {
            String::from("?")
        } else {
            // SAFETY: comedilib returns strings owned by the handle, NUL-terminated.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    }

    pub fn board_name(&self) -> String {
        // SAFETY: a live handle.
        self.string(unsafe { sys::comedi_get_board_name(self.ptr.as_ptr()) })
    }

    pub fn driver_name(&self) -> String {
        // SAFETY: a live handle.
        self.string(unsafe { sys::comedi_get_driver_name(self.ptr.as_ptr()) })
    }

    fn count(&self, rc: i32, what: impl FnOnce() -> String) -> Result<u32, ComediError> {
        u32::try_from(rc).map_err(|_| self.query_err(what()))
    }

    pub fn n_subdevices(&self) -> Result<u32, ComediError> {
        // SAFETY: a live handle.
        let rc = unsafe { sys::comedi_get_n_subdevices(self.ptr.as_ptr()) };
        self.count(rc, || "comedi_get_n_subdevices".into())
    }

    pub fn subdevice_kind(&self, subdevice: u32) -> Result<SubdeviceKind, ComediError> {
        // SAFETY: a live handle; comedilib checks the index.
        let rc = unsafe { sys::comedi_get_subdevice_type(self.ptr.as_ptr(), subdevice) };
        let what = || format!("comedi_get_subdevice_type({subdevice})");
        let code = self.count(rc, what)?;
        SubdeviceKind::from_code(code).ok_or_else(|| ComediError::Query {
            device: self.path.clone(),
            what: what(),
            message: format!("unknown subdevice type {code}"),
        })
    }

    /// The `SDF_*` flags of a subdevice.
    pub fn subdevice_flags(&self, subdevice: u32) -> Result<u32, ComediError> {
        // SAFETY: a live handle; comedilib checks the index.
        let rc = unsafe { sys::comedi_get_subdevice_flags(self.ptr.as_ptr(), subdevice) };
        if rc == -1 {
            return Err(self.query_err(format!("comedi_get_subdevice_flags({subdevice})")));
        }
        Ok(rc as u32)
    }

    pub fn n_channels(&self, subdevice: u32) -> Result<u32, ComediError> {
        // SAFETY: a live handle; comedilib checks the index.
        let rc = unsafe { sys::comedi_get_n_channels(self.ptr.as_ptr(), subdevice) };
        self.count(rc, || format!("comedi_get_n_channels({subdevice})"))
    }

    pub fn maxdata(&self, subdevice: u32, channel: u32) -> Result<u32, ComediError> {
        // SAFETY: a live handle; comedilib checks the indices.
        let m = unsafe { sys::comedi_get_maxdata(self.ptr.as_ptr(), subdevice, channel) };
        if m == 0 {
            return Err(self.query_err(format!("comedi_get_maxdata({subdevice}, {channel})")));
        }
        Ok(m)
    }

    pub fn n_ranges(&self, subdevice: u32, channel: u32) -> Result<u32, ComediError> {
        // SAFETY: a live handle; comedilib checks the indices.
        let rc = unsafe { sys::comedi_get_n_ranges(self.ptr.as_ptr(), subdevice, channel) };
        self.count(rc, || {
            format!("comedi_get_n_ranges({subdevice}, {channel})")
        })
    }

    pub fn range(&self, subdevice: u32, channel: u32, range: u32) -> Result<Range, ComediError> {
        // SAFETY: a live handle; comedilib checks the indices and returns NULL on error.
        let p = unsafe { sys::comedi_get_range(self.ptr.as_ptr(), subdevice, channel, range) };
        // SAFETY: non-null pointers point at the handle's range table.
        match unsafe { p.as_ref() } {
            Some(r) => Ok(Range {
                min: r.min,
                max: r.max,
                unit: r.unit,
            }),
            None => {
                Err(self.query_err(format!("comedi_get_range({subdevice}, {channel}, {range})")))
            }
        }
    }

    /// Configures a line of a digital I/O subdevice as an output.
    pub fn dio_config_output(&self, subdevice: u32, channel: u32) -> Result<(), ComediError> {
        let out = sys::comedi_io_direction::COMEDI_OUTPUT;
        // SAFETY: a live handle; comedilib checks the indices.
        let rc = unsafe { sys::comedi_dio_config(self.ptr.as_ptr(), subdevice, channel, out) };
        if rc < 0 {
            return Err(
                self.query_err(format!("comedi_dio_config({subdevice}, {channel}, output)"))
            );
        }
        Ok(())
    }

    /// The card's default calibration file, parsed; `Err` carries why there is none.
    pub fn calibration(&self) -> Result<Calibration, String> {
        // SAFETY: a live handle; the result is malloc'd or NULL.
        let p = unsafe { sys::comedi_get_default_calibration_path(self.ptr.as_ptr()) };
        if p.is_null() {
            return Err("no default calibration path".into());
        }
        // SAFETY: a NUL-terminated malloc'd string, copied then freed once.
        let path = unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
        // SAFETY: the string is valid until freed just below.
        let cal = unsafe { sys::comedi_parse_calibration_file(p) };
        // SAFETY: malloc'd by comedilib; nothing refers to it any more.
        unsafe { libc::free(p.cast()) };
        match NonNull::new(cal) {
            Some(ptr) => Ok(Calibration { ptr, path }),
            None => Err(format!(
                "cannot read {path}: {} (run comedi_soft_calibrate)",
                Errno::last().message()
            )),
        }
    }

    /// Runs a whole instruction list: `Ok(completed)` or the errno. No allocation.
    pub fn execute(&self, list: &mut InsnList) -> Result<usize, Errno> {
        let mut il = list.as_raw();
        self.run(&mut il)
    }

    /// Runs instruction `i` of a list alone. No allocation.
    pub fn execute_one(&self, list: &mut InsnList, i: usize) -> Result<usize, Errno> {
        let mut il = list.as_raw_one(i);
        self.run(&mut il)
    }

    fn run(&self, il: &mut sys::comedi_insnlist) -> Result<usize, Errno> {
        // SAFETY: a live handle and a list whose instructions point at their own data words.
        let rc = unsafe { sys::comedi_do_insnlist(self.ptr.as_ptr(), il) };
        usize::try_from(rc).map_err(|_| Errno::last())
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: opened by comedi_open, closed once.
        unsafe { sys::comedi_close(self.ptr.as_ptr()) };
    }
}
