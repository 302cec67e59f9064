//! The checks are not vacuous: the real inputs of the project go down their accepting path
//! (where the strong invariants are), and a broken input down the refusing one.

use ctl::testing::ArtifactBuilder;
use fuzz_checks::{command, ctl_bin, design_file, reference, rig};
use rtd::telemetry::{Command, CommandKind, CommandLimits, validate};

#[test]
fn a_valid_ctl_bin_loads_and_runs_and_a_flipped_byte_is_refused() {
    let a = ArtifactBuilder::new(4, 2, 4, 2)
        .axis(ctl::AxisVar::Payload, &[0.0, 0.5])
        .build();
    let bytes = ctl::to_bytes(&a).unwrap();
    assert!(ctl_bin::load_and_run(&bytes).is_ok());
    let mut bad = bytes.clone();
    *bad.last_mut().unwrap() ^= 1;
    assert!(matches!(
        ctl_bin::load_and_run(&bad),
        Err(ctl::CtlError::Checksum { .. })
    ));
    // Re-framed, the checksum is right again and the flipped byte reaches the decoder.
    let framed = ctl_bin::reframe(&bad).unwrap();
    assert_eq!(framed[HEADER..], bad[HEADER..]);
    assert!(!matches!(
        ctl_bin::load_and_run(&framed),
        Err(ctl::CtlError::Checksum { .. })
    ));
}

const HEADER: usize = ctl::HEADER_LEN;

#[test]
fn the_shipped_rigs_parse_and_build() {
    for name in [
        "rig1dof-horizontal",
        "rig1dof-vertical",
        "rig2dof-horizontal",
        "rig2dof-vertical",
    ] {
        let path = format!("{}/../../configs/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(path).unwrap();
        let r = rig::parse_and_build(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.n_joints(), if name.contains("2dof") { 2 } else { 1 });
    }
    assert!(rig::parse_and_build("name = 3").is_err());
}

#[test]
fn the_shipped_designs_parse() {
    for name in [
        "design-1dof",
        "design-1dof-vertical",
        "design-2dof",
        "design-2dof-vertical",
    ] {
        let path = format!("{}/../../configs/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(path).unwrap();
        let d = design_file::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(d.axes.is_some());
    }
    assert!(design_file::parse("ts = 0.001").is_err());
}

#[test]
fn specs_parse_in_their_context() {
    let two = reference::context(b'4');
    let r = reference::parse_and_sample("move:0.5|seq:hold;step:-0.3@2", &two).unwrap();
    assert_eq!(r.joints(), 2);
    let one = reference::context(b'1');
    assert!(reference::parse_and_sample("step:0.5|step:0.1", &one).is_err());
}

#[test]
fn the_command_fixture_accepts_in_range_commands_only() {
    let a = command::artifact();
    let l = CommandLimits::from_artifact(&a);
    // The joint ranges ±1.5 and ±2 rad less the guards' 10 % margins (0.3, 0.4 rad).
    let ok = Command::new(CommandKind::Reference, 1, [1.2, -1.6, 0.0, 0.0]);
    assert_eq!(validate(&ok, &l), Ok(CommandKind::Reference));
    let far = Command::new(CommandKind::Reference, 2, [1.3, 0.0, 0.0, 0.0]);
    assert!(validate(&far, &l).is_err());
    let p = Command::new(CommandKind::PayloadOverride, 3, [0.5, 0.0, 0.0, 0.0]);
    assert_eq!(validate(&p, &l), Ok(CommandKind::PayloadOverride));
    // A record decodes to the command it encodes.
    assert_eq!(command::decode(&command::encode(&ok)), ok);
    let stream: Vec<u8> = [ok, far, p].iter().flat_map(command::encode).collect();
    command::check(&stream);
}
