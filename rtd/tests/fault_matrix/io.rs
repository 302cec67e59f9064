//! I/O faults of the backend: a read error, a write error, a device that disappears. (The same
//! faults at the libcomedi level, against the C-ABI test double, are rtd/tests/comedi_faults.rs.)

use crate::common::*;
use rtd::state::{State, fault};

fn io_fault(at: IoAt) -> (rtd::daemon::RunSummary, String, crate::loop_common::Log) {
    let (mut r, log) = rec();
    r.io = Some(at);
    let (s, tel) = run(&artifact(2.0, 0.0), r, &fast(2000));
    let (_, reason) = fault_event(&tel);
    assert_final_sample(&tel, State::Fault);
    (s, reason, log)
}

#[test]
fn an_io_read_error_faults_and_ends_safe() {
    let (s, reason, log) = io_fault(IoAt::Read(150));
    assert_eq!(
        (s.outcome.final_state, s.outcome.fault, s.outcome.cycles),
        (State::Fault, fault::IO_READ, 150)
    );
    assert_eq!(reason, "read: input read failed");
    assert!(s.outcome.safe_ok);
    assert_ends_safe(&log);
}

#[test]
fn an_io_write_error_faults_and_ends_safe() {
    let (s, reason, log) = io_fault(IoAt::Write(150));
    assert_eq!(
        (s.outcome.final_state, s.outcome.fault, s.outcome.cycles),
        (State::Fault, fault::IO_WRITE, 150)
    );
    assert_eq!(reason, "write: output write failed");
    assert_ends_safe(&log);
}

#[test]
fn a_device_that_disappears_faults_and_the_safe_output_is_still_tried() {
    let (s, reason, log) = io_fault(IoAt::Vanish(150));
    // The safe output was attempted (last) and failed: both bits, and the outcome says so.
    assert_eq!(
        (s.outcome.final_state, s.outcome.fault),
        (State::Fault, fault::IO_VANISHED | fault::SAFE_OUTPUT)
    );
    assert!(!s.outcome.safe_ok);
    assert_eq!(reason, "read: device vanished");
    assert_ends_safe(&log);
}
