//! SimRig::read and SimRig::write allocate nothing (counting global allocator).

mod common;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread: the harness's own threads allocate too (a loaded CI run once counted 4 of
    // theirs here); only the test thread's allocations are the loop's.
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    if ARMED.try_with(Cell::get).unwrap_or(false) {
        let _ = ALLOCS.try_with(|n| n.set(n.get() + 1));
    }
}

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
fn read_write_and_queries_allocate_nothing() {
    for name in ["rig1dof-vertical", "rig2dof-vertical"] {
        let mut rig = common::rig(name);
        rig.fidelity.modes_per_link = 3;
        let mut s = model::SimRig::new(&rig, 5).unwrap();
        let mut y = vec![0.0; s.measurements().len()];
        let u = vec![0.5; s.n_inputs()];
        let mut tips = vec![0.0; s.n_inputs()];
        let before = ALLOCS.with(Cell::get);
        ARMED.with(|a| a.set(true));
        for k in 0..200 {
            s.read(&mut y);
            s.write(&u, 1e-3);
            s.tip_angles(&mut tips);
            if k == 100 {
                s.set_payload(0.2);
                s.set_disturbance(&[0.1, -0.1]);
            }
        }
        let _ = s.energy();
        ARMED.with(|a| a.set(false));
        let after = ALLOCS.with(Cell::get);
        assert_eq!(
            after - before,
            0,
            "{name}: {} allocations in the loop",
            after - before
        );
        assert!(s.time() > 0.19);
    }
}
