//! State shared between the loop thread and the non-RT threads (supervisor, reporters,
//! signal handling): atomics only, so the loop never waits for anyone.

use super::stats::LoopStats;
use crate::state::{AtomicState, State, StopReason};
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU8, AtomicU32, AtomicU64, Ordering};

#[derive(Debug, Default)]
pub struct Shared {
    pub state: AtomicState,
    /// Cycles completed; the supervisor watches it move.
    heartbeat: AtomicU64,
    stop: AtomicU8,
    /// Set by the supervisor when it forced the safe output: the loop must not write again
    /// except the safe output.
    forced_safe: AtomicBool,
    fault: AtomicU32,
    /// Kernel thread id of the loop thread (0 until it runs).
    tid: AtomicI32,
    pub stats: LoopStats,
}

impl Shared {
    #[inline]
    pub fn beat(&self, cycles: u64) {
        self.heartbeat.store(cycles, Ordering::Release);
    }

    pub fn heartbeat(&self) -> u64 {
        self.heartbeat.load(Ordering::Acquire)
    }

    /// Asks the loop to stop (the first reason wins).
    pub fn request_stop(&self, why: StopReason) {
        let _ = self.stop.compare_exchange(
            StopReason::None as u8,
            why as u8,
            Ordering::AcqRel,
            Ordering::Acquire,
        );
    }

    #[inline]
    pub fn stop_reason(&self) -> StopReason {
        StopReason::from_code(self.stop.load(Ordering::Acquire))
    }

    pub fn set_forced_safe(&self) {
        self.forced_safe.store(true, Ordering::Release);
    }

    #[inline]
    pub fn forced_safe(&self) -> bool {
        self.forced_safe.load(Ordering::Acquire)
    }

    #[inline]
    pub fn add_fault(&self, bits: u32) {
        self.fault.fetch_or(bits, Ordering::AcqRel);
    }

    pub fn fault(&self) -> u32 {
        self.fault.load(Ordering::Acquire)
    }

    pub fn set_tid(&self, tid: i32) {
        self.tid.store(tid, Ordering::Release);
    }

    pub fn tid(&self) -> i32 {
        self.tid.load(Ordering::Acquire)
    }

    pub fn state(&self) -> State {
        self.state.get()
    }
}
