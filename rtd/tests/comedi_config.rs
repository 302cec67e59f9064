//! The `[io]` section of a rig file: what parses, and what is refused with a message naming the
//! file, the field and the value.
#![cfg(feature = "comedi")]

mod comedi_common;

use std::path::Path;

use comedi_common::RIG_IO;
use rtd::io::comedi::{Aref, ComediError, IoConfig};

fn parse(text: &str) -> Result<IoConfig, ComediError> {
    IoConfig::from_rig_toml(text, Path::new("configs/test.toml"))
}

fn refused(text: &str) -> String {
    let e = parse(text).expect_err("must be refused");
    let msg = e.to_string();
    assert!(
        msg.starts_with("configs/test.toml: "),
        "message names the file: {msg}"
    );
    msg
}

#[test]
fn the_reference_section_parses_in_order_with_defaults() {
    let io = parse(RIG_IO).expect("valid");
    assert_eq!(
        io.input_names(),
        ["theta_m", "tacho", "strain_1", "strain_2"]
    );
    assert_eq!(io.output_names(), ["u1", "u2"]);
    assert_eq!(io.device.as_deref(), Some(Path::new("/dev/comedi0")));
    let t = &io.inputs[0];
    assert_eq!(
        (t.subdevice, t.channel, t.range, t.aref),
        (0, 3, 0, Aref::Ground)
    );
    assert_eq!((t.scale, t.offset), (0.5, 0.1));
    assert_eq!(io.inputs[1].aref, Aref::Diff);
    assert_eq!(io.inputs[3].aref, Aref::Common);
    // Defaults: scale 1, offset 0, range 0, aref ground.
    assert_eq!((io.inputs[2].scale, io.inputs[2].offset), (1.0, 0.0));
    assert_eq!(io.inputs[1].field, "io.inputs[1]");
    let hb = io.heartbeat.expect("heartbeat");
    assert_eq!((hb.subdevice, hb.channel), (2, 3));
    assert_eq!(Aref::Diff.code(), comedi_sys::AREF_DIFF);
}

#[test]
fn a_rig_file_without_io_is_refused_pointing_at_probe() {
    let msg = refused("name = \"rig\"\n[beam]\nlength = 1.0\n");
    assert!(msg.contains("io") && msg.contains("rtd probe"), "{msg}");
}

#[test]
fn bad_values_are_refused_naming_field_and_value() {
    let cases = [
        (
            RIG_IO.replace("aref = \"diff\"", "aref = \"floating\""),
            "io.inputs[1].aref",
            "floating",
        ),
        (
            RIG_IO.replace("scale = 2.0\n[[io.inputs]]", "scale = 0.0\n[[io.inputs]]"),
            "io.inputs[1].scale",
            "0",
        ),
        (
            RIG_IO.replace("name = \"tacho\"", "name = \"theta_m\""),
            "io.inputs[1].name",
            "theta_m",
        ),
        (
            RIG_IO.replace("channel = 7", "channel = 3"),
            "io.inputs[2]",
            "channel 3",
        ),
        (
            RIG_IO.replace("subdevice = 2\nchannel = 3", "subdevice = 1\nchannel = 1"),
            "io.heartbeat",
            "channel 1",
        ),
        (
            RIG_IO.replace("offset = 0.1", "offset = nan"),
            "io.inputs[0].offset",
            "NaN",
        ),
        (
            RIG_IO.replace("range = 2", "range = 2\ngain = 3"),
            "io",
            "gain",
        ),
    ];
    for (text, field, value) in cases {
        let msg = refused(&text);
        assert!(msg.contains(field), "{field} not named in: {msg}");
        assert!(msg.contains(value), "{value} not named in: {msg}");
    }
}

#[test]
fn a_section_without_outputs_is_refused() {
    let text = "[io]\n[[io.inputs]]\nname = \"a\"\nsubdevice = 0\nchannel = 0\n";
    let msg = refused(text);
    assert!(msg.contains("io.outputs"), "{msg}");
}

#[test]
fn malformed_toml_is_an_error_not_a_panic() {
    let msg = refused("[io\nname = ");
    assert!(msg.contains("(toml)"), "{msg}");
}

#[test]
fn every_rig_file_in_configs_has_a_valid_io_section() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("configs/") {
        let path = entry.expect("entry").path();
        let name = path.file_name().and_then(|s| s.to_str()).unwrap_or("");
        if !(name.starts_with("rig") && name.ends_with(".toml")) {
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("read");
        let io = IoConfig::from_rig_toml(&text, &path).unwrap_or_else(|e| panic!("{e}"));
        // 1DOF: pot, tacho, 2 strain gauges, 1 motor; 2DOF: 2 pots, 2 tachos, 4 gauges, 2 motors.
        let joints = io.outputs.len();
        assert!(joints == 1 || joints == 2, "{name}");
        assert_eq!(io.inputs.len(), 4 * joints, "{name}");
        n += 1;
    }
    assert!(n >= 4, "found {n} rig files");
}
