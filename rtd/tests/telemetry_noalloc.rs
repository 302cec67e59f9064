//! The real-time side of telemetry allocates nothing: a counting global allocator records the
//! allocations of the calling thread around `push_sample`, `push_event` and `poll_command`.

mod telemetry_common;

use rtd::telemetry::{self, Event, EventKind, LoopState};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use telemetry_common::*;

struct Counting;

fn count() {
    if WATCHED.with(|w| w.get()) {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
    }
}

fn allocations() -> u64 {
    ALLOCATIONS.with(|a| a.get())
}

thread_local! {
    static WATCHED: Cell<bool> = const { Cell::new(false) };
    /// Allocations made by this thread while watched.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn rt_side_never_allocates() {
    let rig = RigGuard::new("noalloc");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    let samples: Vec<_> = (0..3000).map(sample).collect();
    WATCHED.with(|w| w.set(true));
    let mut pushed = 0;
    for s in &samples {
        // Also past a full ring: the refusal path must not allocate either.
        pushed += rt.push_sample(s) as u32;
        rt.push_event(Event::new(
            EventKind::Info,
            LoopState::Running,
            0,
            s.seq,
            "cycle",
        ));
        while rt.poll_command().is_some() {}
    }
    // The final sample takes the slot kept for it, past a ring the run may have filled.
    let mut last = sample(3000);
    last.state = LoopState::Safe as u8;
    let final_pushed = rt.push_sample(&last);
    WATCHED.with(|w| w.set(false));
    assert_eq!(allocations(), 0, "the RT side allocated");
    assert!(
        pushed >= 1023,
        "the ring took at least its capacity less the final sample's slot ({pushed})"
    );
    assert!(final_pushed, "the final sample was dropped");
    thread.shutdown().unwrap();
}

/// The allocator counts what it should (so the zero above means something).
#[test]
fn the_counter_sees_an_allocation() {
    WATCHED.with(|w| w.set(true));
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    WATCHED.with(|w| w.set(false));
    drop(v);
    assert!(allocations() > before);
}
