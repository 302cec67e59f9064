//! A counting global allocator for tests: one implementation for the two questions the tests ask.
//!
//! - **Does this code allocate?** Counting is per thread: [`arm`] starts counting the
//!   allocations (and reallocations) made *on the calling thread*, [`disarm`] stops,
//!   [`allocations`] reads the thread's count. Per thread because the test harness's own threads
//!   allocate at any time (a process-wide flag once counted two of theirs in a loaded CI run).
//!   The first counted allocation keeps its backtrace for the failure message
//!   ([`first_allocation`]).
//! - **Does memory grow?** [`live_bytes`] is the process's heap in use, always counted.
//!
//! A test binary installs it with
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOC: counting_alloc::Counting = counting_alloc::Counting;
//! ```
//!
//! Without that line the functions still work but count nothing, which [`counted`]'s callers
//! catch with [`assert_installed`].

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Mutex;
use std::sync::atomic::{AtomicIsize, Ordering::Relaxed};

/// The allocator: the system's, counting.
pub struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

static LIVE: AtomicIsize = AtomicIsize::new(0);
static FIRST: Mutex<Option<String>> = Mutex::new(None);

/// Counts an allocation if this thread is armed. Disarmed while the first one's backtrace is
/// taken, so that the capture's own allocations are not counted. `try_with`: a thread being torn
/// down has no thread-locals left, and an allocator must not panic.
fn count() {
    if !ARMED.try_with(|a| a.replace(false)).unwrap_or(false) {
        return;
    }
    let n = COUNT.with(|c| {
        c.set(c.get() + 1);
        c.get()
    });
    if n == 1 {
        let here = format!(
            "thread {:?}\n{}",
            std::thread::current().name(),
            std::backtrace::Backtrace::force_capture()
        );
        if let Ok(mut first) = FIRST.try_lock() {
            first.get_or_insert(here);
        }
    }
    ARMED.with(|a| a.set(true));
}

fn bytes(size: usize) -> isize {
    isize::try_from(size).unwrap_or(isize::MAX)
}

// SAFETY: every call is forwarded unchanged to the system allocator; this only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        LIVE.fetch_add(bytes(layout.size()), Relaxed);
        // SAFETY: the caller's layout, forwarded.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        LIVE.fetch_add(bytes(layout.size()), Relaxed);
        // SAFETY: forwarded.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(bytes(layout.size()), Relaxed);
        // SAFETY: forwarded.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        LIVE.fetch_add(bytes(new_size) - bytes(layout.size()), Relaxed);
        // SAFETY: forwarded.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Starts counting the calling thread's allocations.
pub fn arm() {
    ARMED.with(|a| a.set(true));
}

/// Stops counting the calling thread's allocations.
pub fn disarm() {
    ARMED.with(|a| a.set(false));
}

/// The calling thread's allocations counted so far (while armed).
pub fn allocations() -> usize {
    COUNT.with(Cell::get)
}

/// Runs `f` armed on this thread; returns its value and the allocations it made.
pub fn counted<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = allocations();
    arm();
    let out = f();
    disarm();
    (out, allocations() - before)
}

/// Where the first counted allocation of the process was made (thread and backtrace).
pub fn first_allocation() -> String {
    FIRST
        .lock()
        .map(|f| f.clone().unwrap_or_else(|| "(none recorded)".into()))
        .unwrap_or_default()
}

/// Bytes of heap in use by the process now.
pub fn live_bytes() -> isize {
    LIVE.load(Relaxed)
}

/// Panics unless this binary's global allocator is [`Counting`] (an allocation made under
/// [`counted`] must be seen), so that a test that forgot the `#[global_allocator]` line cannot
/// pass by counting nothing.
pub fn assert_installed() {
    let (v, n) = counted(|| std::hint::black_box(vec![1u8; 64]));
    drop(v);
    assert!(
        n >= 1,
        "counting_alloc::Counting is not this binary's #[global_allocator]"
    );
}
