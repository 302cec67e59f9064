//! `rtd probe` against the C-ABI test double: the listing names what the board has, and the
//! starting `[io]` section it prints parses and opens against the same board.
#![cfg(feature = "comedi")]

mod comedi_common;

use std::path::Path;

use comedi_common::*;
use rtd::io::Backend;
use rtd::io::comedi::{IoConfig, open, probe, probe_board, starting_io_section};

#[test]
fn probe_lists_the_board_and_its_starting_section_opens() {
    let text = board("[[inputs]]\nsubdevice = 0\nchannel = 2\nvolts = [1.5]\n")
        .replace("channels = 16\n", "channels = 16\nsoft_calibrated = true\n");
    let Some(rec) = under_double(
        "probe_lists_the_board_and_its_starting_section_opens",
        &text,
    ) else {
        return;
    };
    let dev = Path::new("/dev/comedi0");
    let listing = probe(dev).expect("probe");
    for want in [
        "driver: comedi_double",
        "board: test-card",
        "subdevices: 4",
        "subdevice 0: analog input, 16 channels, maxdata 65535",
        "ranges: 0: [-10, 10] V, 1: [-5, 5] V, 2: [0, 10] V",
        "aref: ground, common, diff",
        "subdevice 1: analog output, 2 channels, maxdata 65535",
        "subdevice 2: digital I/O, 8 channels",
        "subdevice 3: digital output, 4 channels",
        "calibration: software, but cannot read",
        "[[io.inputs]]",
    ] {
        assert!(listing.contains(want), "{want:?} missing from:\n{listing}");
    }
    let b = probe_board(dev).expect("probe");
    assert_eq!(b.subdevices[1].ranges.len(), 2);
    assert!(b.subdevices[0].soft_calibrated && !b.subdevices[1].soft_calibrated);
    let section = starting_io_section(&b);
    let io = IoConfig::from_rig_toml(&section, Path::new("probe.toml"))
        .expect("the starting section parses");
    assert_eq!(io.inputs.len(), 4);
    assert_eq!(io.outputs.len(), 2);
    // The heartbeat goes on the first digital-output subdevice, line 0.
    let hb = io.heartbeat.as_ref().expect("heartbeat");
    assert_eq!((hb.subdevice, hb.channel), (3, 0));
    // Inputs start on the widest range that holds 0 V: ±10 V.
    assert!(io.inputs.iter().all(|s| s.range == 0 && s.subdevice == 0));
    let mut backend = open(dev, &io).expect("the starting section opens against its board");
    let mut y = [0.0; 4];
    backend.read(&mut y).expect("read");
    // Channel 2 reads 1.5 V (scale 1): within one code of ±10 V over 16 bits.
    assert!((y[2] - 1.5).abs() < 20.0 / 65535.0, "{y:?}");
    assert!(
        backend
            .notes()
            .iter()
            .all(|n| n.contains("uncalibrated range table"))
    );
    drop(backend);
    // Probing wrote nothing; the backend wrote only its safe output (at open and at drop).
    let r = record(&rec);
    assert!(
        dac_writes(&r).iter().all(|w| w.2 == 32768),
        "{:?}",
        dac_writes(&r)
    );
    assert_eq!(dac_writes(&r).len(), 4);
}

#[test]
fn probe_of_a_missing_device_is_an_error_naming_it() {
    let text = board("").replace(
        "driver = \"comedi_double\"",
        "driver = \"comedi_double\"\ndevices = [\"/dev/comedi0\"]",
    );
    let Some(_) = under_double("probe_of_a_missing_device_is_an_error_naming_it", &text) else {
        return;
    };
    let err = probe(Path::new("/dev/comedi7")).expect_err("must fail");
    let msg = err.to_string();
    assert!(
        msg.contains("cannot open /dev/comedi7: No such device"),
        "{msg}"
    );
    assert!(probe(Path::new("/dev/comedi0")).is_ok());
}
