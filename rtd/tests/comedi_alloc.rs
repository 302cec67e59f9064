//! The Comedi backend's read, write and write_safe allocate nothing: a counting global allocator
//! of this test binary counts every allocation made while the flag is set, around 200 cycles
//! against the C-ABI test double (whose own allocations, e.g. its record, are made by the
//! double's allocator, not counted here).
#![cfg(feature = "comedi")]

mod comedi_common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

use comedi_common::*;
use rtd::io::Backend;
use rtd::io::comedi::{IoConfig, open};

struct Counting;

thread_local! {
    // Per thread: the test harness's own threads allocate too, and a process-wide flag counted
    // theirs (2 allocations once in a loaded CI run); the backend runs on the test's thread.
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}
/// Where the first counted allocation came from, for the failure message.
static FIRST: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Counts an allocation made while armed on this thread; the first one's backtrace is kept
/// (disarmed while it is taken, so that its own allocations are not counted).
fn count() {
    if ARMED.try_with(|a| a.replace(false)).unwrap_or(false) {
        let n = ALLOCS.with(|n| {
            n.set(n.get() + 1);
            n.get()
        });
        if n == 1 {
            let here = format!(
                "thread {:?}\n{}",
                std::thread::current().name(),
                std::backtrace::Backtrace::force_capture()
            );
            if let Ok(mut f) = FIRST.try_lock() {
                *f = Some(here);
            }
        }
        ARMED.with(|a| a.set(true));
    }
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's layout, forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: forwarded.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    ARMED.with(|a| a.set(true));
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
    ARMED.with(|a| a.set(false));
    assert_eq!(faults, 1);
    assert_eq!(
        ALLOCS.with(Cell::get),
        0,
        "allocations in the real-time path; the first at {}",
        FIRST
            .lock()
            .map_or(String::new(), |f| f.clone().unwrap_or_default())
    );
}
