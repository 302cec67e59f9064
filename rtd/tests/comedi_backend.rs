//! The Comedi backend against the C-ABI test double: channel mapping, raw ↔ physical against
//! hand-computed values (two ranges, both polarities), software calibration, and one instruction
//! list per cycle. Each test runs in a child process that loads the double (see comedi_common).
#![cfg(feature = "comedi")]

mod comedi_common;

use std::path::Path;

use comedi_common::*;
use rtd::io::Backend;
use rtd::io::comedi::{IoConfig, open};

fn rig_io() -> IoConfig {
    IoConfig::from_rig_toml(RIG_IO, Path::new("rig.toml")).expect("RIG_IO parses")
}

fn close(b: impl Backend) {
    drop(b);
}

/// AI codes scripted per channel; the inputs of RIG_IO read channels 3, 1, 7, 0.
const SCRIPTED: &str = r#"
[[inputs]]
subdevice = 0
channel = 3
codes = [16384]
[[inputs]]
subdevice = 0
channel = 1
codes = [49152]
[[inputs]]
subdevice = 0
channel = 7
codes = [6554]
[[inputs]]
subdevice = 0
channel = 0
codes = [60000]
"#;

#[test]
fn inputs_map_to_their_channels_and_convert_as_computed_by_hand() {
    let Some(rec) = under_double(
        "inputs_map_to_their_channels_and_convert_as_computed_by_hand",
        &board(SCRIPTED),
    ) else {
        return;
    };
    let mut b = open(Path::new("/dev/comedi0"), &rig_io()).expect("open");
    assert_eq!(b.n_measurements(), 4);
    assert_eq!(b.input_conversions(), ["range table"; 4]);
    let mut y = [0.0; 4];
    b.read(&mut y).expect("read");
    // theta_m: ±10 V, code 16384 of 65535: v = −10 + 20·16384/65535 = −4.999923704; y = 0.5·v + 0.1.
    // tacho: ±5 V, code 49152: v = −5 + 10·49152/65535 = 2.500114443; y = 2·v.
    // strain_1: 0..10 V, code 6554: v = 10·6554/65535.
    // strain_2: ±10 V, code 60000: v = −10 + 20·60000/65535.
    let want = [
        -2.399961852445258,
        5.0002288853284504,
        1.0000762951094835,
        8.310826276035705,
    ];
    for (k, (got, want)) in y.iter().zip(want).enumerate() {
        assert!((got - want).abs() < 1e-12, "input {k}: {got} vs {want}");
    }
    close(b);
    let r = record(&rec);
    let reads: Vec<_> = lists(&r)
        .into_iter()
        .filter(|l| insns(l).iter().any(|i| kind(i) == "read"))
        .collect();
    assert_eq!(reads.len(), 1);
    let specs: Vec<_> = insns(&reads[0]).iter().map(spec).collect();
    // (subdevice, channel, range, aref): aref ground 0, common 1, diff 2.
    assert_eq!(
        specs,
        [(0, 3, 0, 0), (0, 1, 1, 2), (0, 7, 2, 0), (0, 0, 0, 1)]
    );
}

#[test]
fn outputs_convert_as_computed_by_hand_and_clamp_to_the_range() {
    let Some(rec) = under_double(
        "outputs_convert_as_computed_by_hand_and_clamp_to_the_range",
        &board(""),
    ) else {
        return;
    };
    let mut b = open(Path::new("/dev/comedi0"), &rig_io()).expect("open");
    // u1 → AO ch 1, ±10 V: code = ⌊(u + 10)/20·65535 + ½⌋.
    //   u = −3 → 22937.25 → 22937;  u = 7.25 → 56523.9375 → 56524.
    // u2 → AO ch 0, 0..5 V, v = (u − 1)/2: u = 6 → v = 2.5 → 32767.5 → 32768;
    //   u = −3 → v = −2, held at 0 V → 0;  u = 100 → v = 49.5, held at 5 V → 65535.
    b.write(&[-3.0, 6.0]).expect("write");
    b.write(&[7.25, -3.0]).expect("write");
    b.write(&[0.0, 100.0]).expect("write");
    close(b);
    let writes: Vec<_> = dac_writes(&record(&rec))
        .into_iter()
        .map(|(s, c, code, _)| (s, c, code))
        .collect();
    // Open writes the safe output first: 0 V is code 32768 on ±10 V (32767.5 rounds up), 0 on
    // 0..5 V; drop writes it again at the end.
    let safe = [(1, 1, 32768), (1, 0, 0)];
    let cycles = [
        (1, 1, 22937),
        (1, 0, 32768),
        (1, 1, 56524),
        (1, 0, 0),
        (1, 1, 32768),
        (1, 0, 65535),
    ];
    let want: Vec<_> = safe.iter().chain(&cycles).chain(&safe).copied().collect();
    assert_eq!(writes, want);
}

#[test]
fn a_loopback_wire_returns_what_was_written() {
    let extra = format!(
        "{STRAIN_1}[[inputs]]\nsubdevice = 0\nchannel = 3\nloopback = {{ subdevice = 1, channel = 1 }}\n"
    );
    let Some(_) = under_double("a_loopback_wire_returns_what_was_written", &board(&extra)) else {
        return;
    };
    let mut b = open(Path::new("/dev/comedi0"), &rig_io()).expect("open");
    let mut y = [0.0; 4];
    for u in [-7.5, -1.0, 0.3, 4.0, 9.0] {
        b.write(&[u, 1.0]).expect("write");
        b.read(&mut y).expect("read");
        // theta_m = 0.5·v + 0.1 with v = u up to two quantisation steps of 20/65535 V.
        let v = (y[0] - 0.1) / 0.5;
        assert!(
            (v - u).abs() < 2.0 * 20.0 / 65535.0,
            "u {u} read back as {v}"
        );
    }
}

#[test]
fn every_cycle_reads_all_inputs_in_one_instruction_list() {
    let Some(rec) = under_double(
        "every_cycle_reads_all_inputs_in_one_instruction_list",
        &board(SCRIPTED),
    ) else {
        return;
    };
    let mut b = open(Path::new("/dev/comedi0"), &rig_io()).expect("open");
    let mut y = [0.0; 4];
    let cycles = 40;
    for k in 0..cycles {
        b.read(&mut y).expect("read");
        b.write(&[0.01 * k as f64, 1.0]).expect("write");
    }
    b.write_safe().expect("safe");
    close(b);
    let all = lists(&record(&rec));
    let reading: Vec<_> = all
        .iter()
        .filter(|l| insns(l).iter().any(|i| kind(i) == "read"))
        .collect();
    assert_eq!(reading.len(), cycles, "one list with reads per cycle");
    for l in &reading {
        assert_eq!(insns(l).len(), 4, "all four inputs in it, nothing else");
        assert!(insns(l).iter().all(|i| kind(i) == "read"));
        assert_eq!(l["returned"], 4);
    }
    // Outputs likewise: one list per cycle with both DACs and the heartbeat.
    let cycle_writes = all
        .iter()
        .filter(|l| insns(l).iter().any(|i| kind(i) == "bits"))
        .count();
    assert_eq!(cycle_writes, cycles);
}

/// strain_1 reads AI channel 7 on 0..10 V, where 0 V is code 0, a range limit: give it 1 V.
const STRAIN_1: &str = "[[inputs]]\nsubdevice = 0\nchannel = 7\nvolts = [1.0]\n";

const SOFTCAL: &str = r#"
[[inputs]]
subdevice = 0
channel = 7
volts = [1.0]
[[calibration]]
subdevice = 0
channel = 3
range = 0
direction = "to_physical"
coefficients = [-10.0, 0.0003]
[[calibration]]
subdevice = 1
channel = 1
range = 0
direction = "from_physical"
coefficients = [32700.0, 3276.8]
[[inputs]]
subdevice = 0
channel = 3
codes = [16384]
"#;

#[test]
fn software_calibration_is_used_where_the_card_has_it() {
    let text = board(SOFTCAL)
        .replace("channels = 16\n", "channels = 16\nsoft_calibrated = true\n")
        .replace("channels = 2\n", "channels = 2\nsoft_calibrated = true\n");
    let Some(rec) = under_double("software_calibration_is_used_where_the_card_has_it", &text)
    else {
        return;
    };
    let mut b = open(Path::new("/dev/comedi0"), &rig_io()).expect("open");
    assert_eq!(
        b.input_conversions(),
        [
            "software calibration",
            "range table",
            "range table",
            "range table"
        ]
    );
    assert_eq!(
        b.output_conversions(),
        ["software calibration", "range table"]
    );
    // The channels without a polynomial say so.
    assert_eq!(b.notes().len(), 4, "{:?}", b.notes());
    assert!(
        b.notes()
            .iter()
            .any(|n| n.contains("tacho") && n.contains("range table"))
    );
    let mut y = [0.0; 4];
    b.read(&mut y).expect("read");
    // v = −10 + 0.0003·16384 = −5.0848 V; y = 0.5·v + 0.1.
    assert!((y[0] - -2.4424).abs() < 1e-12, "{}", y[0]);
    // code = nearbyint(32700 + 3276.8·u): u = −3 → 22869.6 → 22870. u = −20 is held at −10 V,
    // where the polynomial is −68: comedilib would wrap it to 4294967228; the backend gives 0.
    // u = 20 is held at 10 V: 65468.
    b.write(&[-3.0, 1.0]).expect("write");
    b.write(&[-20.0, 1.0]).expect("write");
    b.write(&[20.0, 1.0]).expect("write");
    close(b);
    let u1: Vec<_> = dac_writes(&record(&rec))
        .into_iter()
        .filter(|w| w.1 == 1)
        .map(|w| w.2)
        .collect();
    // Safe 0 V = 32700 at open and at drop.
    assert_eq!(u1, [32700, 22870, 0, 65468, 32700]);
}

#[test]
fn a_non_finite_command_is_a_write_fault_not_a_dac_value() {
    let Some(rec) = under_double(
        "a_non_finite_command_is_a_write_fault_not_a_dac_value",
        &board(""),
    ) else {
        return;
    };
    let mut b = open(Path::new("/dev/comedi0"), &rig_io()).expect("open");
    assert_eq!(b.write(&[f64::NAN, 0.0]), Err(rtd::io::IoFault::Write));
    assert_eq!(
        b.write(&[0.0]),
        Err(rtd::io::IoFault::Write),
        "wrong length"
    );
    let mut y = [0.0; 3];
    assert_eq!(b.read(&mut y), Err(rtd::io::IoFault::Read), "wrong length");
    close(b);
    // Only the safe output at open and drop reached the card.
    assert_eq!(dac_writes(&record(&rec)).len(), 4);
}
