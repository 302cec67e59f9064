//! A C-ABI test double of libcomedi: the functions `rtd`'s Comedi backend calls, over a board
//! described in a TOML file, with a record of everything done to it and injected faults.
//!
//! Built as `libcomedi_double.so` with the soname `libcomedi.so.0`. To run an unmodified program
//! against it, put a link named `libcomedi.so.0` to it in a directory and put that directory on
//! `LD_LIBRARY_PATH`:
//!
//! ```sh
//! mkdir -p /tmp/dbl && ln -sf $PWD/target/debug/libcomedi_double.so /tmp/dbl/libcomedi.so.0
//! COMEDI_DOUBLE_BOARD=board.toml COMEDI_DOUBLE_RECORD=record.json \
//!     LD_LIBRARY_PATH=/tmp/dbl rtd probe /dev/comedi0
//! ```
//!
//! * `COMEDI_DOUBLE_BOARD`: the board file ([`board`] documents it); unset: [`Board::default_card`].
//! * `COMEDI_DOUBLE_RECORD`: where the JSON [`record::Record`] goes on every `comedi_close` and
//!   at exit.
//!
//! Device paths are not checked: every `comedi_open` opens the same simulated card, whose state
//! (last outputs, digital lines, fault counters) lives as long as the process.

#![allow(non_camel_case_types)]

pub mod abi;
pub mod board;
pub mod convert;
pub mod plant;
pub mod record;
pub mod state;

use std::ffi::{CStr, c_char, c_int, c_uint, c_void};
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::{Mutex, MutexGuard, Once};

use abi::{comedi_insn, comedi_insnlist, comedi_polynomial_t, comedi_range};
use board::{Board, Direction, Polynomial};
use state::{EINVAL, ENODEV, State};

static STATE: Mutex<Option<Result<State, String>>> = Mutex::new(None);
static ERRNO: AtomicI32 = AtomicI32::new(0);
static AT_EXIT: Once = Once::new();

/// The opaque `comedi_t` the double hands out.
struct Handle {
    magic: u64,
}

const MAGIC: u64 = 0x636f_6d65_6469_4442;

/// The opaque `comedi_calibration_t` the double hands out.
struct Calibration {
    polys: Vec<Polynomial>,
}

fn load() -> Result<State, String> {
    let board = match std::env::var_os("COMEDI_DOUBLE_BOARD") {
        None => Board::default_card(),
        Some(path) => {
            let p = path.to_string_lossy().into_owned();
            let text = std::fs::read_to_string(&path).map_err(|e| format!("{p}: {e}"))?;
            toml::from_str::<Board>(&text).map_err(|e| format!("{p}: {e}"))?
        }
    };
    State::new(board)
}

fn guard() -> MutexGuard<'static, Option<Result<State, String>>> {
    let mut g = STATE.lock().unwrap_or_else(|e| e.into_inner());
    if g.is_none() {
        *g = Some(load());
    }
    g
}

fn fail<T>(errno: i32, value: T) -> T {
    ERRNO.store(errno, Ordering::Relaxed);
    value
}

/// Runs `f` on the state if `it` is a live handle of a card that has not vanished.
fn with_device<T>(it: *mut c_void, err: T, f: impl FnOnce(&mut State) -> T) -> T {
    if it.is_null() || unsafe_handle_magic(it) != MAGIC {
        return fail(EINVAL, err);
    }
    let mut g = guard();
    match g.as_mut() {
        Some(Ok(s)) if !s.vanished => f(s),
        Some(Ok(_)) => fail(ENODEV, err),
        _ => fail(EINVAL, err),
    }
}

fn unsafe_handle_magic(it: *mut c_void) -> u64 {
    // SAFETY: non-null handles passed to the double are the ones comedi_open returned; a caller
    // that passes anything else breaks the comedilib contract as with the real library.
    unsafe { (*(it as *const Handle)).magic }
}

extern "C" fn dump_at_exit() {
    if let Ok(g) = STATE.try_lock()
        && let Some(Ok(s)) = g.as_ref()
    {
        s.record.dump();
    }
}

/// # Safety
/// `path` must be NULL or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn comedi_open(path: *const c_char) -> *mut c_void {
    AT_EXIT.call_once(|| {
        // SAFETY: registering a plain extern "C" function with no arguments.
        unsafe { libc::atexit(dump_at_exit) };
    });
    let mut g = guard();
    match g.as_mut() {
        Some(Ok(s)) if s.vanished => fail(ENODEV, std::ptr::null_mut()),
        Some(Ok(s))
            if !s.board.devices.is_empty() && {
                // SAFETY: NULL or a NUL-terminated string, per the contract.
                let p = if path.is_null() {
                    None
                } else {
                    Some(unsafe { CStr::from_ptr(path) })
                };
                !p.is_some_and(|p| s.board.devices.iter().any(|d| d.as_bytes() == p.to_bytes()))
            } =>
        {
            fail(ENODEV, std::ptr::null_mut())
        }
        Some(Ok(s)) => {
            s.record.opens += 1;
            Box::into_raw(Box::new(Handle { magic: MAGIC })).cast()
        }
        Some(Err(msg)) => {
            eprintln!("comedi-double: {msg}");
            fail(EINVAL, std::ptr::null_mut())
        }
        None => fail(EINVAL, std::ptr::null_mut()),
    }
}

/// # Safety
/// `it` must be a handle from `comedi_open`, not yet closed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn comedi_close(it: *mut c_void) -> c_int {
    if it.is_null() || unsafe_handle_magic(it) != MAGIC {
        return fail(EINVAL, -1);
    }
    // SAFETY: allocated by comedi_open; poisoned so that a second close is caught.
    unsafe {
        (*(it as *mut Handle)).magic = 0;
        drop(Box::from_raw(it as *mut Handle));
    }
    let mut g = guard();
    if let Some(Ok(s)) = g.as_mut() {
        s.record.closes += 1;
        s.record.dump();
    }
    0
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_errno() -> c_int {
    ERRNO.load(Ordering::Relaxed)
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_strerror(errnum: c_int) -> *const c_char {
    let s: &'static CStr = match errnum {
        libc::EIO => c"Input/output error",
        libc::EINVAL => c"Invalid argument",
        libc::ENODEV => c"No such device",
        libc::ENOENT => c"No such file or directory",
        _ => c"Unknown error",
    };
    s.as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_get_board_name(it: *mut c_void) -> *const c_char {
    with_device(it, std::ptr::null(), |s| s.board_name.as_ptr())
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_get_driver_name(it: *mut c_void) -> *const c_char {
    with_device(it, std::ptr::null(), |s| s.driver_name.as_ptr())
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_get_n_subdevices(it: *mut c_void) -> c_int {
    with_device(it, -1, |s| s.board.subdevices.len() as c_int)
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_get_subdevice_type(it: *mut c_void, subdev: c_uint) -> c_int {
    with_device(it, -1, |s| {
        s.type_code(subdev).unwrap_or_else(|| fail(EINVAL, -1))
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_get_subdevice_flags(it: *mut c_void, subdev: c_uint) -> c_int {
    with_device(it, -1, |s| {
        s.flags(subdev).unwrap_or_else(|| fail(EINVAL, -1))
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_get_n_channels(it: *mut c_void, subdev: c_uint) -> c_int {
    with_device(it, -1, |s| match s.board.subdevices.get(subdev as usize) {
        Some(sub) => sub.channels as c_int,
        None => fail(EINVAL, -1),
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_get_maxdata(it: *mut c_void, subdev: c_uint, chan: c_uint) -> c_uint {
    with_device(it, 0, |s| {
        s.maxdata(subdev, chan).unwrap_or_else(|| fail(EINVAL, 0))
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_get_n_ranges(it: *mut c_void, subdev: c_uint, chan: c_uint) -> c_int {
    with_device(it, -1, |s| match s.board.subdevices.get(subdev as usize) {
        Some(sub) if chan < sub.channels => sub.ranges.len() as c_int,
        _ => fail(EINVAL, -1),
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_get_range(
    it: *mut c_void,
    subdev: c_uint,
    chan: c_uint,
    range: c_uint,
) -> *mut comedi_range {
    with_device(it, std::ptr::null_mut(), |s| {
        let channels = s
            .board
            .subdevices
            .get(subdev as usize)
            .map_or(0, |sub| sub.channels);
        match s
            .ranges
            .get_mut(subdev as usize)
            .and_then(|t| t.get_mut(range as usize))
        {
            Some(r) if chan < channels => r as *mut comedi_range,
            _ => fail(EINVAL, std::ptr::null_mut()),
        }
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn comedi_dio_config(
    it: *mut c_void,
    subdev: c_uint,
    chan: c_uint,
    dir: c_uint,
) -> c_int {
    with_device(it, -1, |s| {
        let ok = s
            .board
            .subdevices
            .get(subdev as usize)
            .is_some_and(|sub| sub.kind == "dio" && chan < sub.channels);
        if !ok {
            return fail(EINVAL, -1);
        }
        s.record.dio_config.push(record::DioConfig {
            subdevice: subdev,
            channel: chan,
            direction: dir,
        });
        1
    })
}

/// # Safety
/// `il` must point at a valid instruction list whose instructions' `data` hold `n` words each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn comedi_do_insnlist(it: *mut c_void, il: *mut comedi_insnlist) -> c_int {
    if il.is_null() {
        return fail(EINVAL, -1);
    }
    // SAFETY: the caller passes a valid list.
    let list = unsafe { *il };
    if list.n_insns > 0 && list.insns.is_null() {
        return fail(EINVAL, -1);
    }
    let insns: &[comedi_insn] = if list.n_insns == 0 {
        &[]
    } else {
        // SAFETY: the caller passes n_insns valid instructions.
        unsafe { std::slice::from_raw_parts(list.insns, list.n_insns as usize) }
    };
    if it.is_null() || unsafe_handle_magic(it) != MAGIC {
        return fail(EINVAL, -1);
    }
    let mut g = guard();
    match g.as_mut() {
        // SAFETY: the instructions' data are the caller's, valid per the contract above.
        Some(Ok(s)) => match unsafe { s.do_insnlist(insns) } {
            Ok(n) => n,
            Err(e) => fail(e, -1),
        },
        _ => fail(EINVAL, -1),
    }
}

/// # Safety
/// `rng` must be NULL or point at a valid range.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn comedi_to_phys(
    data: c_uint,
    rng: *mut comedi_range,
    maxdata: c_uint,
) -> f64 {
    // SAFETY: NULL or valid, per the contract.
    convert::to_phys(data, unsafe { rng.as_ref() }, maxdata)
}

/// # Safety
/// `rng` must be NULL or point at a valid range.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn comedi_from_phys(
    data: f64,
    rng: *mut comedi_range,
    maxdata: c_uint,
) -> c_uint {
    // SAFETY: NULL or valid, per the contract.
    convert::from_phys(data, unsafe { rng.as_ref() }, maxdata)
}

/// # Safety
/// `p` must point at a valid polynomial.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn comedi_to_physical(data: c_uint, p: *const comedi_polynomial_t) -> f64 {
    // SAFETY: valid per the contract; NULL gives NaN rather than a crash.
    unsafe { p.as_ref() }.map_or(f64::NAN, |p| convert::poly(f64::from(data), p))
}

/// # Safety
/// `p` must point at a valid polynomial.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn comedi_from_physical(data: f64, p: *const comedi_polynomial_t) -> c_uint {
    // SAFETY: valid per the contract; NULL gives 0 rather than a crash.
    unsafe { p.as_ref() }.map_or(0, |p| convert::from_physical(data, p))
}

/// A malloc'd path (the caller frees it), as comedilib returns.
#[unsafe(no_mangle)]
pub extern "C" fn comedi_get_default_calibration_path(it: *mut c_void) -> *mut c_char {
    with_device(it, std::ptr::null_mut(), |_| {
        // SAFETY: strdup of a static NUL-terminated string.
        unsafe { libc::strdup(c"/var/lib/comedi/calibrations/comedi_double".as_ptr()) }
    })
}

/// # Safety
/// `path` must be a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn comedi_parse_calibration_file(_path: *const c_char) -> *mut c_void {
    let g = guard();
    match g.as_ref() {
        Some(Ok(s)) if !s.board.calibration.is_empty() => {
            let polys = s.board.calibration.clone();
            Box::into_raw(Box::new(Calibration { polys })).cast()
        }
        _ => fail(libc::ENOENT, std::ptr::null_mut()),
    }
}

/// # Safety
/// `cal` must be NULL or a value `comedi_parse_calibration_file` returned, not yet cleaned up.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn comedi_cleanup_calibration(cal: *mut c_void) {
    if !cal.is_null() {
        // SAFETY: allocated by comedi_parse_calibration_file.
        drop(unsafe { Box::from_raw(cal as *mut Calibration) });
    }
}

/// # Safety
/// `cal` must come from `comedi_parse_calibration_file`; `out` must be writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn comedi_get_softcal_converter(
    subdev: c_uint,
    chan: c_uint,
    range: c_uint,
    direction: c_uint,
    cal: *const c_void,
    out: *mut comedi_polynomial_t,
) -> c_int {
    if cal.is_null() || out.is_null() {
        return fail(EINVAL, -1);
    }
    let want = if direction == 0 {
        Direction::ToPhysical
    } else {
        Direction::FromPhysical
    };
    // SAFETY: a Calibration from comedi_parse_calibration_file.
    let cal = unsafe { &*(cal as *const Calibration) };
    let Some(p) = cal.polys.iter().find(|p| {
        (p.subdevice, p.channel, p.range) == (subdev, chan, range) && p.direction == want
    }) else {
        return fail(EINVAL, -1);
    };
    let mut poly = comedi_polynomial_t {
        expansion_origin: p.expansion_origin,
        order: (p.coefficients.len() - 1) as u32,
        ..Default::default()
    };
    poly.coefficients[..p.coefficients.len()].copy_from_slice(&p.coefficients);
    // SAFETY: writable per the contract.
    unsafe { *out = poly };
    0
}
