//! The double converts exactly as the real comedilib does: its `comedi_to_phys`,
//! `comedi_from_phys`, `comedi_to_physical` and `comedi_from_physical` are compared with the real
//! library's (which this test binary is linked against) over ranges, codes and polynomials.
//! This is what makes the hand-computed values of comedi_backend.rs hold on a real card too.
#![cfg(feature = "comedi")]

mod comedi_common;

use std::ffi::{CString, c_void};

use comedi_sys as sys;

type ToPhys = unsafe extern "C" fn(u32, *mut sys::comedi_range, u32) -> f64;
type FromPhys = unsafe extern "C" fn(f64, *mut sys::comedi_range, u32) -> u32;
type ToPhysical = unsafe extern "C" fn(u32, *const sys::comedi_polynomial_t) -> f64;
type FromPhysical = unsafe extern "C" fn(f64, *const sys::comedi_polynomial_t) -> u32;

fn symbol(lib: *mut c_void, name: &str) -> *mut c_void {
    let c = CString::new(name).unwrap();
    // SAFETY: a live handle from dlopen and a NUL-terminated name.
    let p = unsafe { libc::dlsym(lib, c.as_ptr()) };
    assert!(!p.is_null(), "{name} missing from the double");
    p
}

fn same(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b
}

#[test]
fn the_double_converts_bit_for_bit_like_comedilib() {
    let path = CString::new(comedi_common::double_library().to_string_lossy().as_bytes()).unwrap();
    // SAFETY: loading a shared library; RTLD_LOCAL keeps its symbols out of the global scope,
    // so the linked real libcomedi stays the one `sys::*` calls.
    let lib = unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
    assert!(!lib.is_null(), "dlopen of the double failed");
    // SAFETY: the symbols have these C signatures (comedilib.h).
    let (to_phys, from_phys, to_physical, from_physical) = unsafe {
        (
            std::mem::transmute::<*mut c_void, ToPhys>(symbol(lib, "comedi_to_phys")),
            std::mem::transmute::<*mut c_void, FromPhys>(symbol(lib, "comedi_from_phys")),
            std::mem::transmute::<*mut c_void, ToPhysical>(symbol(lib, "comedi_to_physical")),
            std::mem::transmute::<*mut c_void, FromPhysical>(symbol(lib, "comedi_from_physical")),
        )
    };
    assert_ne!(
        to_phys as *const () as usize,
        sys::comedi_to_phys as *const () as usize,
        "comparing the library with itself"
    );
    let ranges = [
        (-10.0, 10.0),
        (-5.0, 5.0),
        (0.0, 10.0),
        (0.0, 5.0),
        (-0.05, 0.05),
        (4.0, 20.0),
    ];
    let mut checked = 0;
    for (min, max) in ranges {
        for maxdata in [1u32, 255, 4095, 65535, 16_777_215] {
            let mut r = sys::comedi_range {
                min,
                max,
                unit: sys::UNIT_volt,
            };
            let mut r2 = r;
            for k in 0..=64u64 {
                let code = ((u64::from(maxdata) * k) / 64) as u32;
                // SAFETY: valid ranges on the stack.
                let (a, b) = unsafe {
                    (
                        sys::comedi_to_phys(code, &mut r, maxdata),
                        to_phys(code, &mut r2, maxdata),
                    )
                };
                assert!(
                    same(a, b),
                    "to_phys({code}, [{min}, {max}], {maxdata}): {a} vs {b}"
                );
                // Values across and beyond the range, including exact half-code ties.
                let v = min - 0.25 * (max - min) + 1.5 * (max - min) * k as f64 / 64.0;
                let tie = min + (max - min) * (f64::from(code) + 0.5) / f64::from(maxdata.max(1));
                for v in [v, tie] {
                    // SAFETY: as above.
                    let (a, b) = unsafe {
                        (
                            sys::comedi_from_phys(v, &mut r, maxdata),
                            from_phys(v, &mut r2, maxdata),
                        )
                    };
                    assert_eq!(a, b, "from_phys({v}, [{min}, {max}], {maxdata})");
                }
                checked += 3;
            }
        }
    }
    let polys = [
        ([1.0, 2.0, 0.0, 0.0], 0.5, 1),
        ([-10.0, 3.0e-4, 1.0e-10, 0.0], 32768.0, 2),
        ([32700.0, 3276.8, -1.5, 0.25], 0.0, 3),
        ([2.0, 0.0, 0.0, 0.0], 0.0, 0),
    ];
    for (c, origin, order) in polys {
        let p = sys::comedi_polynomial_t {
            coefficients: c,
            expansion_origin: origin,
            order,
        };
        for k in 0..=200u32 {
            let code = k * 327;
            let v = -12.0 + 0.12 * f64::from(k);
            // SAFETY: a valid polynomial on the stack.
            unsafe {
                let (a, b) = (sys::comedi_to_physical(code, &p), to_physical(code, &p));
                assert!(same(a, b), "to_physical({code}): {a} vs {b}");
                // Stay where the C cast is defined (0 ≤ value < 2³²): beyond it comedilib's result
                // is whatever the CPU's conversion gives, which the backend never relies on.
                let value = sys::comedi_to_physical(
                    0,
                    &sys::comedi_polynomial_t {
                        coefficients: c,
                        expansion_origin: origin - v,
                        order,
                    },
                );
                if (0.0..4.0e9).contains(&value) {
                    assert_eq!(
                        sys::comedi_from_physical(v, &p),
                        from_physical(v, &p),
                        "from_physical({v})"
                    );
                }
            }
            checked += 2;
        }
    }
    assert!(checked > 2000);
}
