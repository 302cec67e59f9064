//! The counter itself: it sees an allocation, a reallocation, only the armed thread's, and the
//! heap's growth and release.

#[global_allocator]
static ALLOC: counting_alloc::Counting = counting_alloc::Counting;

use counting_alloc::{counted, live_bytes};

#[test]
fn sees_allocations_and_reallocations_of_its_own_thread_only() {
    counting_alloc::assert_installed();
    let (_, none) = counted(|| std::hint::black_box(3 + 4));
    assert_eq!(none, 0);
    let (v, one) = counted(|| std::hint::black_box(Vec::<u64>::with_capacity(8)));
    assert_eq!(one, 1);
    let (_, grown) = counted(move || {
        let mut v = v;
        v.extend(0..1000);
        v
    });
    assert!(grown >= 1, "a reallocation is counted ({grown})");
    // Spawning allocates on this thread (the child's handle and packet); the child's 4 KiB buffer
    // is the child's. Compared with a spawn that allocates nothing in the child, after one
    // spawn outside the count (first-use initialisation).
    std::thread::scope(|s| {
        s.spawn(|| ());
    });
    let (_, spawn_only) = counted(|| {
        std::thread::scope(|s| {
            s.spawn(|| ());
        })
    });
    let (_, other_thread) = counted(|| {
        std::thread::scope(|s| {
            s.spawn(|| std::hint::black_box(vec![0u8; 4096]));
        })
    });
    assert_eq!(
        other_thread, spawn_only,
        "the child's allocation was counted"
    );
    assert!(!counting_alloc::first_allocation().is_empty());
}

#[test]
fn live_bytes_follow_the_heap() {
    let before = live_bytes();
    let big = std::hint::black_box(vec![0u8; 1 << 20]);
    let during = live_bytes();
    drop(big);
    let after = live_bytes();
    // Other tests' threads allocate meanwhile; a MiB stands far above their noise.
    assert!(during - before >= (1 << 20) - 4096, "{before} → {during}");
    assert!(during - after >= (1 << 20) - 4096, "{during} → {after}");
}
