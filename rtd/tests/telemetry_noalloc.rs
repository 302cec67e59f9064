//! The real-time side of telemetry allocates nothing: a counting global allocator records the
//! allocations of the calling thread around `push_sample`, `push_event` and `poll_command`.

mod telemetry_common;

use rtd::telemetry::{self, Event, EventKind, LoopState};
use telemetry_common::*;

#[global_allocator]
static ALLOC: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn rt_side_never_allocates() {
    let rig = RigGuard::new("noalloc");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    let samples: Vec<_> = (0..3000).map(sample).collect();
    counting_alloc::arm();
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
    counting_alloc::disarm();
    assert_eq!(
        counting_alloc::allocations(),
        0,
        "the RT side allocated; the first at {}",
        counting_alloc::first_allocation()
    );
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
    counting_alloc::assert_installed();
}
