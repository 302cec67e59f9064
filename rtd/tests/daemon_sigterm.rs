//! SIGTERM in mid-motion: the daemon goes stopping → safe, the last output written is the safe
//! output, and the sample log is complete (contiguous sequence numbers, final sample `safe`).
//! Real-time pacing at 1 ms; under SCHED_FIFO only if this process may (it sleeps every period).

mod loop_common;

use loop_common::*;
use rtd::daemon::{self, RtOptions};
use rtd::state::{State, StopReason};
use std::time::Duration;

/// Records the loop thread's scheduling policy when it arms.
struct Policy(std::sync::Arc<std::sync::Mutex<Option<(i32, i32)>>>);
impl rtd::looping::Observer for Policy {
    fn armed(&mut self) {
        *self.0.lock().unwrap() = Some(rtd::rt::sched::current_policy());
    }
}

#[test]
fn sigterm_mid_motion_ends_with_the_safe_output_and_a_complete_log() {
    let log = new_log();
    let a = ctl::testing::ArtifactBuilder::new(2, 1, 2, 1)
        .ts(1e-3)
        .build();
    let opts = RtOptions {
        allow_non_rt: true,
        priority: 10,
        overrun: rtd::looping::OverrunPolicy {
            max_consecutive: 0,
            max_per_second: 0,
        },
        ..RtOptions::default()
    };
    let tel = RecTel::default();
    let seen = tel.seen.clone();
    let killer = std::thread::spawn(move || {
        // 300 cycles into the run (a fixed delay raced the start-up on a loaded machine: the
        // mlockall and the prefault can take longer than the delay).
        let t0 = std::time::Instant::now();
        while seen.load(std::sync::atomic::Ordering::SeqCst) < 300
            && t0.elapsed() < Duration::from_secs(20)
        {
            std::thread::sleep(Duration::from_millis(1));
        }
        // SAFETY: signalling our own process.
        unsafe { libc::kill(libc::getpid(), libc::SIGTERM) };
    });
    let policy = std::sync::Arc::new(std::sync::Mutex::new(None));
    let mut plant = Plant::new(1e-3, log.clone());
    plant.pos = 5.0; // far from the target: the PD law is still driving it at 0.3 s
    let s = daemon::run_with_port(
        &a,
        Pd::new(),
        plant,
        None,
        "plant".into(),
        Vec::new(),
        &opts,
        Policy(policy.clone()),
        Some(Box::new(tel.clone())),
    )
    .unwrap();
    killer.join().unwrap();
    assert_eq!(
        (s.outcome.final_state, s.outcome.stop),
        (State::Safe, StopReason::Signal)
    );
    assert_eq!(s.supervisor.signal, Some(libc::SIGTERM));
    // The loop thread alone is SCHED_FIFO where permitted (it degrades to SCHED_OTHER otherwise).
    let fifo = s
        .steps
        .iter()
        .any(|r| r.step == rtd::daemon::Step::SchedFifo && r.status == rtd::daemon::Status::Ok);
    let want = if fifo {
        (libc::SCHED_FIFO, 10)
    } else {
        (libc::SCHED_OTHER, 0)
    };
    assert_eq!(*policy.lock().unwrap(), Some(want));
    assert_eq!(
        rtd::rt::sched::current_policy().0,
        libc::SCHED_OTHER,
        "the calling thread stays normal"
    );
    let ops = log.lock().unwrap().clone();
    let last_write = ops
        .iter()
        .rev()
        .find_map(|o| {
            if let Op::Write(u) = o {
                Some(u[0])
            } else {
                None
            }
        })
        .unwrap();
    assert!(
        last_write.abs() > 1e-3,
        "not in motion when the signal came: u = {last_write}"
    );
    assert_eq!(last_output(&log), Some(Op::WriteSafe));
    let samples = tel.samples.lock().unwrap();
    assert!(samples.len() > 100, "{} samples", samples.len());
    assert!(samples.windows(2).all(|w| w[1].seq == w[0].seq + 1));
    assert_eq!(samples.last().unwrap().state, State::Safe as u8);
}
