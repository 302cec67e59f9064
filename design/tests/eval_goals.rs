//! Goals: parsing `[goals]`, the pass/fail table, and `design evaluate`'s exit code.

#[path = "eval_support.rs"]
mod support;

use design::eval::{Goals, check, evaluate};
use design::run::Run;
use std::process::Command;
use support::{Synth, scratch};

#[test]
fn goal_table_passes_and_fails_on_the_bound() {
    // ζ = 0.5, ω = 10: overshoot 16.3 %.
    let m = evaluate(&Run::parse(&Synth::default().csv(), "s.csv").unwrap()).unwrap();
    let os = m.joints[0].steps[0].overshoot_pct;
    let text = format!(
        "[model]\nmodes = 2\n\n[goals]\novershoot_pct = {}\npeak_u_v = 4.0\n",
        os + 1e-9
    );
    let g = Goals::parse(&text, "d.toml").unwrap();
    let rows = check(&m, &g);
    assert_eq!(rows.len(), 2);
    assert!(rows[0].pass && rows[0].goal == "overshoot_pct" && rows[0].channel == "theta1");
    // Peak |u| is 5 V > 4 V.
    assert!(!rows[1].pass && rows[1].channel == "motor1" && rows[1].value == Some(5.0));
    let g = Goals::parse("[goals]\novershoot_pct = 16.0\n", "d.toml").unwrap();
    assert!(!check(&m, &g)[0].pass);
    // An undefined metric fails its goal.
    let slow = evaluate(
        &Run::parse(
            &Synth {
                zeta: 0.02,
                n: 1000,
                ..Synth::default()
            }
            .csv(),
            "x",
        )
        .unwrap(),
    )
    .unwrap();
    let rows = check(
        &slow,
        &Goals::parse("[goals]\nsettling_time_s = 100.0\n", "d").unwrap(),
    );
    assert_eq!((rows[0].value, rows[0].pass), (None, false));
}

#[test]
fn bad_goal_files_are_named() {
    let e = |t: &str| Goals::parse(t, "d.toml").unwrap_err().to_string();
    assert!(
        e("[model]\n").contains("d.toml: no [goals] table"),
        "{}",
        e("[model]\n")
    );
    assert!(
        e("[goals]\nsettle = 1.0\n").contains("unknown field `settle`"),
        "{}",
        e("[goals]\nsettle = 1.0\n")
    );
    assert_eq!(
        e("[goals]\nrise_time_s = -1.0\n"),
        "d.toml: [goals] rise_time_s = -1: expected a finite number ≥ 0"
    );
    assert!(e("[goals]\nrise_time_s = \"fast\"\n").starts_with("d.toml:"));
}

fn design(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_design"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn evaluate_exit_code_follows_the_goals() {
    let dir = scratch("eval_goals_cli");
    let run = dir.join("run.csv");
    std::fs::write(&run, Synth::default().csv()).unwrap();
    let pass = dir.join("pass.toml");
    std::fs::write(&pass, "[goals]\nsettling_time_s = 1.0\novershoot_pct = 20.0\nresidual_strain = 1e-4\nrms_tip_error_rad = 0.2\npeak_u_v = 10.0\nrise_time_s = 0.3\n").unwrap();
    let fail = dir.join("fail.toml");
    std::fs::write(
        &fail,
        "[goals]\nsettling_time_s = 0.5\novershoot_pct = 20.0\n",
    )
    .unwrap();

    let out = design(&[
        "evaluate".as_ref(),
        run.as_os_str(),
        "--goals".as_ref(),
        pass.as_os_str(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("all 6 goals met"), "{stdout}");

    let out = design(&[
        "evaluate".as_ref(),
        run.as_os_str(),
        "--goals".as_ref(),
        fail.as_os_str(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("settling_time_s") && stdout.contains("FAIL"),
        "{stdout}"
    );
    assert!(stdout.contains("1 of 2 goals FAILED"), "{stdout}");

    let out = design(&[
        "evaluate".as_ref(),
        run.as_os_str(),
        "--goals".as_ref(),
        fail.as_os_str(),
        "--json".as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["pass"], false);
    let rows = v["goals"].as_array().unwrap();
    let settle = rows
        .iter()
        .find(|r| r["goal"] == "settling_time_s")
        .unwrap();
    assert_eq!(
        (&settle["channel"], &settle["pass"]),
        (&"theta1".into(), &false.into())
    );
    let os = rows.iter().find(|r| r["goal"] == "overshoot_pct").unwrap();
    assert_eq!(os["pass"], true);
    let ts = v["metrics"]["joints"][0]["steps"][0]["settling_time"]
        .as_f64()
        .unwrap();
    assert!(ts > 0.5 && ts < 1.0, "{ts}");

    // Without goals: metrics only, success.
    let out = design(&["evaluate".as_ref(), run.as_os_str()]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("theta1"));

    // Bad input: exit 2 with the file named.
    let missing = dir.join("nope.csv");
    let out = design(&["evaluate".as_ref(), missing.as_os_str()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.csv"));
    let bad = dir.join("bad.csv");
    std::fs::write(
        &bad,
        "t [s],ref_a [rad],fault [1],payload_est [kg],payload_conf [1]\n0,1,0,0\n",
    )
    .unwrap();
    let out = design(&["evaluate".as_ref(), bad.as_os_str()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("bad.csv: line 2: 4 cells, the header has 5")
    );
}
