//! `design replay` on logged `rtd --sim` runs: each shipped rig's run replays bit-identical
//! through the same `ctl::Runner`; one altered measurement is found at exactly its sample; a
//! run of another controller, and a run without its set-up lines, are refused saying why.

use design::replay::{Outcome, ReplayError, ReplayInput, ReplayInputError, replay};
use flexarm_tests::{
    rtd_sim, synthesise_coarse, synthesise_coarse_edited, unique_name, workspace_bin,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The run's directory and iceoryx2 services, removed even when the test fails.
struct Scratch {
    dir: PathBuf,
    rig: String,
    logger: Option<std::process::Child>,
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if let Some(mut l) = self.logger.take() {
            let _ = l.kill();
            let _ = l.wait();
        }
        // SAFETY: the daemon and the logger of this run have exited; nobody else uses its name.
        let _ = unsafe { rtd::telemetry::services::force_remove_rig(&self.rig) };
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A logged run of `rtd --sim` on `rig` for `seconds` under `art`: (scratch, ctl.bin, run.csv).
fn logged_run(rig: &str, art: &ctl::Artifact, seconds: f64) -> (Scratch, PathBuf, PathBuf) {
    logged_run_with(rig, art, seconds, |_, _| {})
}

/// [`logged_run`], calling `during(rig name)` while the daemon runs.
fn logged_run_with(
    rig: &str,
    art: &ctl::Artifact,
    seconds: f64,
    during: impl FnOnce(&str, &mut std::process::Child),
) -> (Scratch, PathBuf, PathBuf) {
    let mut s = Scratch {
        dir: std::env::temp_dir().join(unique_name("flexarm-replay")),
        rig: unique_name(rig),
        logger: None,
    };
    std::fs::create_dir_all(&s.dir).unwrap();
    let ctl_bin = s.dir.join("ctl.bin");
    ctl::save(&ctl_bin, art).unwrap();
    let csv = s.dir.join("run.csv");
    let logger = Command::new(workspace_bin("rtd-log"))
        .args(["--rig", &s.rig, "--until-daemon-exits", "--duration"])
        .arg(format!("{}", seconds + 30.0))
        .arg("-o")
        .arg(&csv)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    s.logger = Some(logger);
    let reference = if art.joint_angle_measurement.len() == 2 {
        "seq:hold;r2r:0.4,0.73@0.2|seq:hold;r2r:0.3,0.73@0.2"
    } else {
        "seq:hold;r2r:0.4,0.55@0.2"
    };
    let mut child = rtd_sim(&s.dir, &ctl_bin, rig, &s.rig, seconds)
        // rtd-log records from the first sample however late a loaded machine starts it.
        .args(["--wait-for-subscribers", "1", "--subscriber-timeout", "60"])
        .args(["--reference", reference])
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(s.dir.join("rtd.err")).unwrap())
        .spawn()
        .unwrap();
    during(&s.rig, &mut child);
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "rtd failed on {rig}: {}",
        std::fs::read_to_string(s.dir.join("rtd.err")).unwrap_or_default()
    );
    let deadline = Instant::now() + Duration::from_secs(20);
    let logger = s.logger.as_mut().unwrap();
    while logger.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "rtd-log did not end after rtd");
        std::thread::sleep(Duration::from_millis(50));
    }
    (s, ctl_bin, csv)
}

fn identical(rig: &str, design_file: &str) {
    let art = synthesise_coarse(&format!("{rig}.toml"), design_file, 3);
    let (_s, _, csv) = logged_run(rig, &art, 1.5);
    let input = ReplayInput::read(&csv, None).unwrap();
    let rows = input.run.len();
    assert!(rows >= 1400, "{rig}: only {rows} rows");
    assert_eq!(
        replay(&art, &input).unwrap(),
        Outcome::Identical { samples: rows },
        "{rig}"
    );
}

#[test]
fn a_logged_run_of_the_1dof_horizontal_rig_replays_bit_identical() {
    identical("rig1dof-horizontal", "design-1dof.toml");
}

#[test]
fn a_logged_run_of_the_1dof_vertical_rig_replays_bit_identical() {
    identical("rig1dof-vertical", "design-1dof-vertical.toml");
}

#[test]
fn a_logged_run_of_the_2dof_horizontal_rig_replays_bit_identical() {
    identical("rig2dof-horizontal", "design-2dof.toml");
}

#[test]
fn a_logged_run_of_the_2dof_vertical_rig_replays_bit_identical() {
    identical("rig2dof-vertical", "design-2dof-vertical.toml");
}

/// `text` with the first measurement of data row `row` (0-based, `#` lines not counted)
/// scaled by 1 + 1e-9.
fn alter(text: &str, row: usize, column: usize) -> String {
    let mut seen = None::<usize>;
    let mut out = String::new();
    for line in text.lines() {
        let data = !line.starts_with('#') && !line.trim().is_empty();
        let mut line = line.to_string();
        if data {
            let k = seen.map_or(0, |k| k + 1);
            seen = Some(k);
            // Row k of the data is line k + 1 of the non-comment lines (the header is 0).
            if k == row + 1 {
                let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
                let v: f64 = cells[column].parse().unwrap();
                cells[column] = (v * (1.0 + 1e-9) + 1e-12).to_string();
                line = cells.join(",");
            }
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}

fn run_design(args: &[&Path]) -> (i32, String) {
    let out = Command::new(workspace_bin("design"))
        .arg("replay")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr),
    )
}

#[test]
fn an_altered_measurement_is_found_at_its_sample_and_other_controllers_are_refused() {
    let rig = "rig1dof-horizontal";
    let art = synthesise_coarse(&format!("{rig}.toml"), "design-1dof.toml", 3);
    let (s, ctl_bin, csv) = logged_run(rig, &art, 1.5);
    let text = std::fs::read_to_string(&csv).unwrap();
    let input = ReplayInput::read(&csv, None).unwrap();
    let y0 = input
        .run
        .columns
        .iter()
        .position(|c| c.name == art.measurements[0].name)
        .unwrap();

    // The command line: bit-identical, exit 0.
    let (code, said) = run_design(&[&csv, Path::new("--controller"), &ctl_bin]);
    assert_eq!(code, 0, "{said}");
    assert_eq!(
        said.trim(),
        format!("bit-identical over {} samples", input.run.len())
    );

    for row in [0, 1, 733, input.run.len() - 2] {
        let altered = s.dir.join(format!("altered{row}.csv"));
        std::fs::write(&altered, alter(&text, row, y0)).unwrap();
        let back = ReplayInput::read(&altered, Some(&design::replay::events_path(&csv))).unwrap();
        match replay(&art, &back).unwrap() {
            Outcome::Diverged(d) => {
                assert_eq!((d.row, d.seq), (row, row as u64), "{d}");
                assert_ne!(d.logged.to_bits(), d.computed.to_bits());
            }
            other => panic!("row {row} altered, replay says {other:?}"),
        }
        if row == 733 {
            let (code, said) = run_design(&[&altered, Path::new("--controller"), &ctl_bin]);
            assert_eq!(code, 1, "{said}");
            assert!(
                said.starts_with("diverges at sample 733 (row 733"),
                "{said}"
            );
        }
    }

    // Another controller (other weights, same rig and signals): refused, naming both digests.
    let other = synthesise_coarse_edited(
        &format!("{rig}.toml"),
        "design-1dof.toml",
        3,
        &[("q_p = 400.0", "q_p = 500.0")],
    );
    let e = replay(&other, &input).unwrap_err();
    assert!(matches!(e, ReplayError::OtherController { .. }), "{e}");
    let other_bin = s.dir.join("other.bin");
    ctl::save(&other_bin, &other).unwrap();
    let (code, said) = run_design(&[&csv, Path::new("--controller"), &other_bin]);
    assert_eq!(code, 2, "{said}");
    assert!(said.contains("another controller"), "{said}");

    // A file without its set-up lines (as logged before them) says what it lacks.
    let old = s.dir.join("old.csv");
    let stripped: String = text
        .lines()
        .filter(|l| !l.starts_with("#replay."))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&old, stripped).unwrap();
    match ReplayInput::read(&old, None) {
        Err(ReplayInputError::NoSetup { missing, .. }) => {
            assert_eq!(missing, "#replay.artifact")
        }
        other => panic!("{other:?}"),
    }
}

/// Sends `cmds` (after the given delays from the first sample) to the daemon of `rig`.
fn send_commands(
    rig: &str,
    daemon: &mut std::process::Child,
    cmds: &[(Duration, rtd::telemetry::Command)],
) {
    use rtd::telemetry::{Sample, services};
    let node = rtd::telemetry::root::node_builder()
        .unwrap()
        .signal_handling_mode(iceoryx2::prelude::SignalHandlingMode::Disabled)
        .create::<iceoryx2::prelude::ipc::Service>()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let (telemetry, command) = loop {
        let t = services::open::<Sample>(&node, rig, "telemetry").unwrap();
        let c = services::open::<rtd::telemetry::Command>(&node, rig, "command").unwrap();
        if let (Some(t), Some(c)) = (t, c) {
            break (t, c);
        }
        assert!(
            Instant::now() < deadline,
            "the daemon never created its services"
        );
        if let Some(status) = daemon.try_wait().unwrap() {
            panic!("rtd ended ({status}) before its services were seen");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let samples = telemetry.subscriber_builder().create().unwrap();
    let client = command.publisher_builder().create().unwrap();
    // The run has begun once a sample arrives.
    while samples.receive().unwrap().is_none() {
        assert!(Instant::now() < deadline, "no sample from the daemon");
        std::thread::sleep(Duration::from_millis(5));
    }
    let start = Instant::now();
    for (at, c) in cmds {
        std::thread::sleep(at.saturating_sub(start.elapsed()));
        client.send_copy(*c).unwrap();
    }
}

#[test]
fn the_commands_the_loop_applied_are_replayed_at_their_sample() {
    use rtd::telemetry::{Command as Cmd, CommandKind};
    let rig = "rig1dof-horizontal";
    let art = synthesise_coarse(&format!("{rig}.toml"), "design-1dof.toml", 3);
    let cmds = [
        (
            Duration::from_millis(300),
            Cmd::new(CommandKind::Reference, 1, [0.2, 0.0, 0.0, 0.0]),
        ),
        (
            Duration::from_millis(500),
            Cmd::new(CommandKind::PayloadOverride, 2, [0.1 + 0.05, 0.0, 0.0, 0.0]),
        ),
        (
            Duration::from_millis(700),
            Cmd::new(CommandKind::PayloadRelease, 3, [0.0; 4]),
        ),
    ];
    let (s, _, csv) = logged_run_with(rig, &art, 1.5, |name, daemon| {
        send_commands(name, daemon, &cmds)
    });
    let input = ReplayInput::read(&csv, None).unwrap();
    let kinds: Vec<_> = input.commands.iter().map(|(_, c)| c.clone()).collect();
    assert_eq!(
        kinds,
        [
            design::replay::Applied::Reference([0.2, 0.0]),
            design::replay::Applied::PayloadOverride(0.1 + 0.05),
            design::replay::Applied::PayloadRelease
        ]
    );
    assert_eq!(
        replay(&art, &input).unwrap(),
        Outcome::Identical {
            samples: input.run.len()
        }
    );
    // Without the events, the reference command is missed exactly where the loop took it.
    let none = s.dir.join("no-events.jsonl");
    std::fs::write(&none, "").unwrap();
    let blind = ReplayInput::read(&csv, Some(&none)).unwrap();
    match replay(&art, &blind).unwrap() {
        Outcome::Diverged(d) => assert_eq!(d.seq, input.commands[0].0, "{d}"),
        other => panic!("replayed without its commands: {other:?}"),
    }
}
