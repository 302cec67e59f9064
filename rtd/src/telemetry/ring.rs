//! A preallocated, lock-free, single-producer single-consumer ring of `Copy` values (the
//! realtime_tools pattern): the real-time thread pushes without waiting, a non-RT thread pops.
//!
//! Two monotonically increasing counters, `head` (next slot to write, owned by the producer) and
//! `tail` (next slot to read, owned by the consumer), index a power-of-two array by `counter &
//! mask`. The ring holds `head - tail` values, between 0 and `capacity`. The producer publishes a
//! slot with a `Release` store of `head` after writing it; the consumer reads the slot after an
//! `Acquire` load of `head`, and frees it with a `Release` store of `tail`, which the producer
//! loads with `Acquire` before reusing the slot. Each side keeps a cached copy of the other's
//! counter so that the common case touches one shared cache line only. No allocation, lock or
//! syscall after [`channel`].

use std::cell::UnsafeCell;
use std::mem::MaybeUninit;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// Keeps the producer's and the consumer's counters on separate cache lines.
#[repr(align(128))]
struct Padded<T>(T);

struct Shared<T> {
    head: Padded<AtomicUsize>,
    tail: Padded<AtomicUsize>,
    /// Pushes refused because the ring was full.
    dropped: Padded<AtomicU64>,
    mask: usize,
    slots: Box<[UnsafeCell<MaybeUninit<T>>]>,
}

// SAFETY: a slot is written only by the single producer while it is outside [tail, head) and
// read only by the single consumer while it is inside; the counters' Release/Acquire pairs
// order those accesses. T: Send is enough since values move from one thread to the other.
unsafe impl<T: Send> Sync for Shared<T> {}
unsafe impl<T: Send> Send for Shared<T> {}

/// The writing end; exactly one exists per ring.
pub struct Producer<T> {
    shared: Arc<Shared<T>>,
    head: usize,
    cached_tail: usize,
}

/// The reading end; exactly one exists per ring.
pub struct Consumer<T> {
    shared: Arc<Shared<T>>,
    tail: usize,
    cached_head: usize,
}

/// Creates a ring holding at least `capacity` values (rounded up to a power of two, at least 1)
/// and returns its two ends. This is the only allocation.
pub fn channel<T: Copy + Send>(capacity: usize) -> (Producer<T>, Consumer<T>) {
    let cap = capacity.max(1).next_power_of_two();
    // Zeroed, not merely reserved: every page is touched here, so the first pushes on the RT
    // thread do not page-fault (mlockall then keeps the pages resident).
    let slots = (0..cap)
        .map(|_| UnsafeCell::new(MaybeUninit::zeroed()))
        .collect();
    let shared = Arc::new(Shared {
        head: Padded(AtomicUsize::new(0)),
        tail: Padded(AtomicUsize::new(0)),
        dropped: Padded(AtomicU64::new(0)),
        mask: cap - 1,
        slots,
    });
    (
        Producer {
            shared: shared.clone(),
            head: 0,
            cached_tail: 0,
        },
        Consumer {
            shared,
            tail: 0,
            cached_head: 0,
        },
    )
}

impl<T: Copy + Send> Producer<T> {
    /// Copies `value` into the ring; `false` (and the drop counter incremented) when full.
    /// Never blocks, allocates or calls the kernel.
    #[inline]
    pub fn push(&mut self, value: &T) -> bool {
        self.push_leaving(value, 0)
    }

    /// As [`Producer::push`], but refuses while fewer than `reserve + 1` slots are free, so
    /// that `reserve` slots stay for what must get through (the loop's final sample).
    #[inline]
    pub fn push_leaving(&mut self, value: &T, reserve: usize) -> bool {
        let cap = (self.shared.mask + 1).saturating_sub(reserve);
        if self.head.wrapping_sub(self.cached_tail) >= cap {
            self.cached_tail = self.shared.tail.0.load(Ordering::Acquire);
            if self.head.wrapping_sub(self.cached_tail) >= cap {
                self.shared.dropped.0.fetch_add(1, Ordering::Relaxed);
                return false;
            }
        }
        let slot = &self.shared.slots[self.head & self.shared.mask];
        // SAFETY: the slot is outside [tail, head): the consumer does not read it (see Shared).
        unsafe { (*slot.get()).write(*value) };
        self.head = self.head.wrapping_add(1);
        self.shared.head.0.store(self.head, Ordering::Release);
        true
    }

    /// Number of values the ring can hold.
    pub fn capacity(&self) -> usize {
        self.shared.mask + 1
    }

    /// Pushes refused so far because the ring was full.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.0.load(Ordering::Relaxed)
    }
}

impl<T: Copy + Send> Consumer<T> {
    /// Takes the oldest value, if any. Never blocks.
    #[inline]
    pub fn pop(&mut self) -> Option<T> {
        if self.tail == self.cached_head {
            self.cached_head = self.shared.head.0.load(Ordering::Acquire);
            if self.tail == self.cached_head {
                return None;
            }
        }
        let slot = &self.shared.slots[self.tail & self.shared.mask];
        // SAFETY: the slot is inside [tail, head), so the producer wrote it before its Release
        // store of head, which our Acquire load saw; the producer will not touch it until our
        // Release store of tail below.
        let value = unsafe { (*slot.get()).assume_init_read() };
        self.tail = self.tail.wrapping_add(1);
        self.shared.tail.0.store(self.tail, Ordering::Release);
        Some(value)
    }

    /// Values waiting (a snapshot; may grow while the producer runs).
    pub fn len(&self) -> usize {
        self.shared
            .head
            .0
            .load(Ordering::Acquire)
            .wrapping_sub(self.tail)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Pushes refused so far because the ring was full.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.0.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capacity_rounds_up_and_full_ring_refuses() {
        let (mut p, mut c) = channel::<u32>(5);
        assert_eq!(p.capacity(), 8);
        for i in 0..8 {
            assert!(p.push(&i));
        }
        assert!(!p.push(&99));
        assert_eq!(p.dropped(), 1);
        assert_eq!(c.len(), 8);
        for i in 0..8 {
            assert_eq!(c.pop(), Some(i));
        }
        assert_eq!(c.pop(), None);
        assert!(p.push(&100), "a drained ring accepts again");
        assert_eq!(c.pop(), Some(100));
    }

    #[test]
    fn reserved_slots_are_left_for_plain_pushes() {
        let (mut p, mut c) = channel::<u32>(4);
        for i in 0..3 {
            assert!(p.push_leaving(&i, 1));
        }
        assert!(!p.push_leaving(&3, 1), "the last slot is reserved");
        assert!(p.push(&7), "a plain push takes the reserved slot");
        assert!(!p.push(&8));
        assert_eq!(p.dropped(), 2);
        assert_eq!(
            (0..4).map(|_| c.pop().unwrap()).collect::<Vec<_>>(),
            [0, 1, 2, 7]
        );
    }
}
