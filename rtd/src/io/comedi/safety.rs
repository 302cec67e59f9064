//! The last line of defence: a panic hook that writes 0 V to every DAC of every open backend,
//! before unwinding (which drops the backend and writes it again) or an abort (which would not).
//!
//! The hook does not touch the loop's handles: it opens each card afresh from its path and
//! writes the codes computed at start-up. The registry is locked only at open, drop and in the
//! hook (with `try_lock`), never by the loop.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, Once};

use super::device::Device;
use super::insn::{Insn, InsnList, Op};

/// One DAC write of the safe output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SafeWrite {
    pub subdevice: u32,
    pub channel: u32,
    pub range: u32,
    pub aref: u32,
    pub code: u32,
}

struct Plan {
    id: u64,
    cards: Vec<(PathBuf, Vec<SafeWrite>)>,
}

static PLANS: Mutex<Vec<Plan>> = Mutex::new(Vec::new());
static NEXT: AtomicU64 = AtomicU64::new(1);
static HOOK: Once = Once::new();

pub fn register(cards: Vec<(PathBuf, Vec<SafeWrite>)>) -> u64 {
    let id = NEXT.fetch_add(1, Ordering::Relaxed);
    PLANS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(Plan { id, cards });
    id
}

pub fn deregister(id: u64) {
    PLANS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|p| p.id != id);
}

/// Writes every registered safe output, each DAC on its own so that one failure does not stop
/// the others. Returns the number of DAC writes that failed; [`BUSY`] if the registry was locked
/// (a backend opening or closing at that moment: its own drop writes the safe output).
pub fn write_all_safe() -> usize {
    let plans = match PLANS.try_lock() {
        Ok(g) => g,
        Err(std::sync::TryLockError::Poisoned(e)) => e.into_inner(),
        Err(std::sync::TryLockError::WouldBlock) => return BUSY,
    };
    let mut failed = 0;
    for plan in plans.iter() {
        for (path, writes) in &plan.cards {
            let Ok(dev) = Device::open(path) else {
                failed += writes.len();
                continue;
            };
            let spec: Vec<Insn> = writes
                .iter()
                .map(|w| Insn {
                    op: Op::Write,
                    subdevice: w.subdevice,
                    channel: w.channel,
                    range: w.range,
                    aref: w.aref,
                })
                .collect();
            let mut list = InsnList::new(&spec);
            for (i, w) in writes.iter().enumerate() {
                list.set_word(i, 0, w.code);
                if dev.execute_one(&mut list, i) != Ok(1) {
                    failed += 1;
                }
            }
        }
    }
    failed
}

/// [`write_all_safe`]'s answer when it could not look at the registry.
pub const BUSY: usize = usize::MAX;

/// Installs (once per process) a panic hook that calls [`write_all_safe`] and then the hook that
/// was there before.
pub fn install_panic_hook() {
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            match write_all_safe() {
                0 => {}
                BUSY => eprintln!("rtd: panic: the safe-output registry was busy"),
                n => eprintln!("rtd: panic: {n} DAC writes of the safe output failed"),
            }
            previous(info);
        }));
    });
}
