//! The `rtd` command line: help with examples, `rtd check --json`, usage errors.

use std::process::Command;

fn rtd(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rtd"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn help_shows_every_option_and_examples() {
    let (code, out, _) = rtd(&["--help"]);
    assert_eq!(code, 0);
    for opt in [
        "--controller",
        "--sim",
        "--comedi",
        "--duration",
        "--fast",
        "--seed",
        "--cpu",
        "--priority",
        "--allow-non-rt",
        "--stats-json",
    ] {
        assert!(out.contains(opt), "{opt} missing from --help");
    }
    assert!(out.contains("Examples:") && out.contains("rtd check"));
}

#[test]
fn check_reports_json_with_a_finding_per_area() {
    let (code, out, err) = rtd(&["check", "--json"]);
    assert!(code == 0 || code == 3, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f = v["findings"].as_array().unwrap();
    assert!(f.len() >= 6);
    assert!(f.iter().any(|x| x["item"] == "kernel"));
    // Exit code 3 exactly when something is not ready.
    let ready = f.iter().all(|x| x["ok"] == true);
    assert_eq!(code == 0, ready);
}

#[test]
fn usage_errors_are_refused_with_a_message() {
    // Both plants, or none.
    let (code, _, err) = rtd(&[
        "--controller",
        "c.bin",
        "--sim",
        "a.toml",
        "--comedi",
        "/dev/comedi0",
        "--rig",
        "a.toml",
    ]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = rtd(&["--controller", "c.bin"]);
    assert_eq!(code, 2, "{err}");
    // --comedi needs --rig.
    let (code, _, err) = rtd(&["--controller", "c.bin", "--comedi", "/dev/comedi0"]);
    assert_eq!(code, 2);
    assert!(err.contains("--rig"), "{err}");
    // Priorities outside SCHED_FIFO's range and bad durations.
    let (code, _, err) = rtd(&[
        "--controller",
        "c.bin",
        "--sim",
        "a.toml",
        "--priority",
        "120",
    ]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = rtd(&[
        "--controller",
        "c.bin",
        "--sim",
        "a.toml",
        "--duration",
        "-1",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("duration") || err.contains("-1"), "{err}");
}

#[test]
fn plant_payload_is_for_the_simulated_rig_and_must_be_a_mass() {
    // Only with --sim (a real rig's payload is what it is).
    let (code, _, err) = rtd(&[
        "--controller",
        "c.bin",
        "--comedi",
        "/dev/comedi0",
        "--rig",
        "a.toml",
        "--plant-payload",
        "0.2",
    ]);
    assert_ne!(code, 0, "{err}");
    assert!(
        err.contains("--plant-payload") && err.contains("--sim"),
        "{err}"
    );
    for bad in ["-0.1", "NaN", "inf"] {
        let (code, _, err) = rtd(&[
            "--controller",
            "c.bin",
            "--sim",
            "a.toml",
            "--plant-payload",
            bad,
        ]);
        assert_ne!(code, 0, "{bad}: {err}");
        assert!(err.contains("--plant-payload"), "{bad}: {err}");
    }
}
