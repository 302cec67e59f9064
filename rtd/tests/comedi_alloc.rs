//! The Comedi backend's read, write and write_safe allocate nothing: a counting global allocator
//! of this test binary counts every allocation made while the flag is set, around 200 cycles
//! against the C-ABI test double (whose own allocations, e.g. its record, are made by the
//! double's allocator, not counted here).
#![cfg(feature = "comedi")]

mod comedi_common;

use std::path::Path;

use comedi_common::*;
use rtd::io::Backend;
use rtd::io::comedi::{IoConfig, open};

#[global_allocator]
static ALLOC: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn read_write_and_write_safe_allocate_nothing() {
    let extra =
        "[[inputs]]\nsubdevice = 0\nchannel = 7\nvolts = [1.0]\n[faults]\nsaturate_at = 150\n";
    let Some(_) = under_double("read_write_and_write_safe_allocate_nothing", &board(extra)) else {
        return;
    };
    let io = IoConfig::from_rig_toml(RIG_IO, Path::new("rig.toml")).expect("parses");
    let mut b = open(Path::new("/dev/comedi0"), &io).expect("open");
    let (mut y, mut faults) = ([0.0; 4], 0);
    counting_alloc::arm();
    for k in 0..200 {
        // Cycle 150 saturates: the fault path is allocation-free too.
        if b.read(&mut y).is_err() {
            faults += 1;
            let _ = b.write_safe();
            continue;
        }
        let _ = b.write(&[0.01 * f64::from(k), 1.0]);
    }
    let _ = b.write_safe();
    counting_alloc::disarm();
    assert_eq!(faults, 1);
    assert_eq!(
        counting_alloc::allocations(),
        0,
        "allocations in the real-time path; the first at {}",
        counting_alloc::first_allocation()
    );
}
