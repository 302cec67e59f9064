//! Refusals and faults against the C-ABI test double: a configuration that does not match the
//! board is refused naming the signal with the DACs untouched; the heartbeat toggles once per
//! cycle and stops on a fault; a read error, a saturated code and a vanished device each fault
//! and end with the safe output on every DAC; a panic writes it too.
#![cfg(feature = "comedi")]

mod comedi_common;

use std::path::Path;

use comedi_common::*;
use rtd::io::comedi::{IoConfig, open};
use rtd::io::{Backend, IoFault};

fn io(text: &str) -> IoConfig {
    IoConfig::from_rig_toml(text, Path::new("rig.toml")).expect("parses")
}

const DEV: &str = "/dev/comedi0";

/// strain_1 (AI 7, 0..10 V) must not read 0 V, which is code 0, a range limit.
const STRAIN_1: &str = "[[inputs]]\nsubdevice = 0\nchannel = 7\nvolts = [1.0]\n";

/// The safe output of RIG_IO: u1 (AO 1, ±10 V) 0 V = code 32768; u2 (AO 0, 0..5 V) = code 0.
const SAFE: [(u64, u64, u64); 2] = [(1, 1, 32768), (1, 0, 0)];

#[test]
fn mismatches_are_refused_naming_the_signal_and_leave_the_dacs_alone() {
    let text = board("").replace(
        "ranges = [{ min = -10.0, max = 10.0 }, { min = 0.0, max = 5.0 }]",
        "ranges = [{ min = -10.0, max = 10.0 }, { min = 0.0, max = 5.0 }, { min = 1.0, max = 5.0 }]",
    );
    let Some(rec) = under_double(
        "mismatches_are_refused_naming_the_signal_and_leave_the_dacs_alone",
        &text,
    ) else {
        return;
    };
    let cases = [
        (
            RIG_IO.replace(
                "name = \"tacho\"\nsubdevice = 0",
                "name = \"tacho\"\nsubdevice = 3",
            ),
            "\"tacho\"",
            "subdevice 3 is a digital output, expected an analog input",
        ),
        (
            RIG_IO.replace("channel = 7", "channel = 16"),
            "\"strain_1\"",
            "channel 16 is beyond the 16 channels of subdevice 0",
        ),
        (
            RIG_IO.replace("channel = 3\nrange = 0", "channel = 3\nrange = 3"),
            "\"theta_m\"",
            "range 3 does not exist",
        ),
        (
            RIG_IO.replace(
                "name = \"u1\"\nsubdevice = 1\nchannel = 1\nrange = 0",
                "name = \"u1\"\nsubdevice = 1\nchannel = 1\nrange = 0\naref = \"diff\"",
            ),
            "\"u1\"",
            "aref diff is not supported by subdevice 1 (it supports ground)",
        ),
        (
            RIG_IO.replace(
                "name = \"u2\"\nsubdevice = 1",
                "name = \"u2\"\nsubdevice = 9",
            ),
            "\"u2\"",
            "subdevice 9 does not exist (the card has 4)",
        ),
        (
            RIG_IO.replace(
                "name = \"u2\"\nsubdevice = 1",
                "name = \"u2\"\nsubdevice = 2",
            ),
            "\"u2\"",
            "subdevice 2 is a digital I/O, expected an analog output",
        ),
        (
            RIG_IO.replace("channel = 0\nrange = 1", "channel = 0\nrange = 2"),
            "\"u2\"",
            "cannot output the safe 0 V",
        ),
        (
            RIG_IO.replace(
                "[io.heartbeat]\nsubdevice = 2",
                "[io.heartbeat]\nsubdevice = 1",
            ),
            "\"heartbeat\"",
            "subdevice 1 is an analog output, expected a digital output or a digital I/O",
        ),
        (
            RIG_IO.replace(
                "[io.heartbeat]\nsubdevice = 2\nchannel = 3",
                "[io.heartbeat]\nsubdevice = 3\nchannel = 4",
            ),
            "\"heartbeat\"",
            "channel 4 is beyond the 4 channels of subdevice 3",
        ),
    ];
    for (text, signal, mismatch) in &cases {
        let err = open(Path::new(DEV), &io(text))
            .err()
            .expect("must be refused");
        let msg = err.to_string();
        assert!(msg.contains(signal), "{signal} not named: {msg}");
        assert!(msg.contains(mismatch), "{mismatch:?} not in: {msg}");
        assert!(msg.contains(DEV), "device not named: {msg}");
    }
    let r = record(&rec);
    assert_eq!(r["opens"], cases.len() as u64);
    assert_eq!(
        r["closes"],
        cases.len() as u64,
        "every refused card was closed"
    );
    assert!(
        lists(&r).is_empty(),
        "no instruction reached the card: {:?}",
        lists(&r)
    );
    assert!(r["dio_config"].as_array().is_some_and(|a| a.is_empty()));
}

/// The heartbeat level of each output list: bit 3 of the DIO word after the list.
fn heartbeat_levels(r: &serde_json::Value) -> Vec<u64> {
    lists(r)
        .iter()
        .flat_map(insns)
        .filter(|i| kind(i) == "bits")
        .map(|i| {
            assert_eq!(word(&i, 0), 1 << 3, "mask of line 3");
            (word(&i, 1) >> 3) & 1
        })
        .collect()
}

#[test]
fn the_heartbeat_toggles_once_per_cycle_and_stops_on_a_fault() {
    let extra = format!("{STRAIN_1}[faults]\nread_error_at = 21\n");
    let Some(rec) = under_double(
        "the_heartbeat_toggles_once_per_cycle_and_stops_on_a_fault",
        &board(&extra),
    ) else {
        return;
    };
    let mut b = open(Path::new(DEV), &io(RIG_IO)).expect("open");
    let mut y = [0.0; 4];
    let mut cycles = 0;
    let fault = loop {
        if let Err(f) = b.read(&mut y) {
            break f;
        }
        b.write(&[0.0, 1.0]).expect("write");
        cycles += 1;
        assert!(cycles <= 20, "the fault did not come");
    };
    assert_eq!((fault, cycles), (IoFault::Read, 20));
    b.write_safe().expect("safe");
    drop(b);
    let r = record(&rec);
    let levels = heartbeat_levels(&r);
    let want: Vec<u64> = (0..20).map(|k| (k + 1) % 2).collect();
    assert_eq!(levels, want, "one toggle per cycle, none after the fault");
    // The DIO line was configured as an output once.
    assert_eq!(
        r["dio_config"],
        serde_json::json!([{ "subdevice": 2, "channel": 3, "direction": 1 }])
    );
}

/// Runs cycles until a fault; returns it and the record after write_safe and drop.
fn run_to_fault(rec: &Path) -> (IoFault, serde_json::Value) {
    let mut b = open(Path::new(DEV), &io(RIG_IO)).expect("open");
    let mut y = [0.0; 4];
    let mut fault = None;
    for k in 0..50 {
        if let Err(f) = b.read(&mut y) {
            fault = Some(f);
            break;
        }
        // A non-zero drive, so that the safe output is visible as a change.
        b.write(&[3.0 + 0.01 * k as f64, 4.0]).expect("write");
    }
    let fault = fault.expect("a fault within 50 cycles");
    let safe = b.write_safe();
    drop(b);
    let r = record(rec);
    if fault == IoFault::Vanished {
        assert_eq!(safe, Err(IoFault::Vanished));
    } else {
        assert_eq!(safe, Ok(()));
    }
    (fault, r)
}

/// After the last cycle, every DAC was sent its safe code (attempted, if the card is gone).
fn assert_ends_safe(r: &serde_json::Value, must_succeed: bool) {
    let writes = dac_writes(r);
    let last_cycle = writes
        .iter()
        .rposition(|w| w.2 != 32768 && w.2 != 0)
        .expect("a drive was written");
    let after = &writes[last_cycle + 1..];
    for (s, c, code) in SAFE {
        assert!(
            after
                .iter()
                .any(|w| (w.0, w.1, w.2) == (s, c, code) && (!must_succeed || w.3 > 0)),
            "DAC {s}/{c} not driven to code {code} after the fault: {after:?}"
        );
    }
    assert!(
        after
            .iter()
            .all(|w| SAFE.iter().any(|s| (s.0, s.1, s.2) == (w.0, w.1, w.2))),
        "{after:?}"
    );
}

#[test]
fn an_injected_read_error_faults_and_ends_safe() {
    let extra = format!("{STRAIN_1}[faults]\nread_error_at = 5\n");
    let Some(rec) = under_double(
        "an_injected_read_error_faults_and_ends_safe",
        &board(&extra),
    ) else {
        return;
    };
    let (fault, r) = run_to_fault(&rec);
    assert_eq!(fault, IoFault::Read);
    assert_ends_safe(&r, true);
}

#[test]
fn a_short_instruction_list_faults_and_ends_safe() {
    let extra = format!("{STRAIN_1}[faults]\nshort_read_at = 3\n");
    let Some(rec) = under_double(
        "a_short_instruction_list_faults_and_ends_safe",
        &board(&extra),
    ) else {
        return;
    };
    let (fault, r) = run_to_fault(&rec);
    assert_eq!(fault, IoFault::Read);
    assert_ends_safe(&r, true);
}

#[test]
fn a_saturated_code_faults_naming_the_input_and_ends_safe() {
    let extra = format!("{STRAIN_1}[faults]\nsaturate_at = 7\n");
    let Some(rec) = under_double(
        "a_saturated_code_faults_naming_the_input_and_ends_safe",
        &board(&extra),
    ) else {
        return;
    };
    let (fault, r) = run_to_fault(&rec);
    assert_eq!(fault, IoFault::Saturated { channel: 0 });
    assert_ends_safe(&r, true);
}

#[test]
fn a_vanished_device_faults_and_every_dac_is_still_tried() {
    // Call 1 is the safe output at open, then read/write pairs: call 9 is the 4th cycle's write,
    // so the 5th cycle's read finds the card gone.
    let extra = format!("{STRAIN_1}[faults]\nvanish_after = 9\n");
    let Some(rec) = under_double(
        "a_vanished_device_faults_and_every_dac_is_still_tried",
        &board(&extra),
    ) else {
        return;
    };
    let (fault, r) = run_to_fault(&rec);
    assert_eq!(fault, IoFault::Vanished);
    assert_ends_safe(&r, false);
    // The whole list failed, then each DAC alone: 1 + 2 attempts by write_safe, as many by drop.
    let tail: Vec<_> = lists(&r)
        .iter()
        .rev()
        .take(6)
        .map(|l| (insns(l).len(), l["returned"].as_i64()))
        .collect();
    assert_eq!(
        tail,
        [
            (1, Some(-1)),
            (1, Some(-1)),
            (2, Some(-1)),
            (1, Some(-1)),
            (1, Some(-1)),
            (2, Some(-1))
        ]
    );
}

#[test]
fn a_panic_writes_the_safe_output_from_the_hook() {
    let Some(rec) = under_double(
        "a_panic_writes_the_safe_output_from_the_hook",
        &board(STRAIN_1),
    ) else {
        return;
    };
    let mut b = open(Path::new(DEV), &io(RIG_IO)).expect("open");
    b.write(&[5.0, 4.0]).expect("write");
    // The backend is leaked, so only the panic hook can bring the DACs back to 0 V.
    let leaked = std::mem::ManuallyDrop::new(b);
    let joined = std::thread::spawn(move || {
        let _keep = leaked;
        panic!("injected panic in the loop");
    })
    .join();
    assert!(joined.is_err());
    let r = record(&rec);
    assert_eq!(r["opens"], 2, "the hook opened the card afresh");
    let writes = dac_writes(&r);
    let tail: Vec<_> = writes[writes.len() - 2..]
        .iter()
        .map(|w| (w.0, w.1, w.2))
        .collect();
    assert_eq!(tail, SAFE);
}
