//! `rtd ctl` against a running `rtd --sim`: every command's answer, the reasons of refused
//! ones, a garbage argument refused before anything is sent, `watch` showing the state
//! changes, and `reset` of a latched fault.

#[path = "fault_matrix/common.rs"]
#[allow(dead_code)]
mod common;
#[path = "ctl_common/mod.rs"]
mod ctl_common;
#[path = "loop_common/mod.rs"]
mod loop_common;
#[path = "telemetry_common/mod.rs"]
mod telemetry_common;

use ctl_common::{Daemon, Kill};
use std::time::Duration;

#[test]
fn every_command_is_answered_and_refusals_say_why() {
    let mut d = Daemon::new("answers");
    d.start(&["--wait-for-start", "--duration", "60"]);
    let s = d.wait_state("armed");
    assert_eq!(s["running"], true);
    assert_eq!(s["latched"], serde_json::Value::Null);
    assert!(s["last_seq"].as_u64().is_some(), "{s}");

    // Armed: start runs the loop.
    let (code, a, text) = d.ctl(&["start"]);
    assert_eq!(code, 0, "{text}");
    assert_eq!(
        (a["command"].as_str(), a["accepted"].as_bool()),
        (Some("start"), Some(true))
    );
    assert_eq!(a["state"], "running", "{a}");
    assert!(a["command_id"].as_u64().unwrap() > 0);
    // Start while running: the loop refuses it after the publisher accepted it.
    let (code, a, text) = d.ctl(&["start"]);
    assert_eq!(code, 1, "{text}");
    assert_eq!(a["accepted"], false);
    assert_eq!(a["reason"], "start: not armed", "{a}");
    // A reference inside the shaped range is taken; one outside is refused with the range.
    let (code, a, text) = d.ctl(&["reference", "0.1"]);
    assert_eq!(
        (code, &a["accepted"]),
        (0, &serde_json::json!(true)),
        "{text}"
    );
    assert_eq!(a["reason"], "reference accepted");
    let (code, a, text) = d.ctl(&["reference", "9"]);
    assert_eq!(code, 1, "{text}");
    let why = a["reason"].as_str().unwrap();
    assert!(
        why.starts_with("reference joint 0: 9 rad outside shaped range ["),
        "{why}"
    );
    // Two joints for a one-joint controller: the unused argument is refused.
    let (code, a, text) = d.ctl(&["reference", "0.1,0.2"]);
    assert_eq!(code, 1, "{text}");
    assert!(a["reason"].as_str().unwrap().contains("must be 0"), "{a}");
    // The payload: an override inside the schedule's range is what the status then shows;
    // one outside is refused with the range; a release is taken.
    let (code, a, text) = d.ctl(&["payload", "0.1"]);
    assert_eq!(code, 0, "{text}");
    assert_eq!(
        (a["command"].as_str(), a["reason"].as_str()),
        (Some("payload_override"), Some("payload_override accepted"))
    );
    let s = d.wait_state("running");
    assert_eq!(s["payload_kg"], 0.1, "{s}");
    let (code, a, text) = d.ctl(&["payload", "0.5"]);
    assert_eq!(code, 1, "{text}");
    assert_eq!(a["reason"], "payload 0.5 kg outside [0, 0.2]", "{a}");
    let (code, a, text) = d.ctl(&["payload", "release"]);
    assert_eq!(code, 0, "{text}");
    assert_eq!(a["reason"], "payload_release accepted", "{a}");

    // Garbage is refused by rtd ctl itself (exit 2), never sent: the daemon logs no command
    // answer for it (it logs every rejection at warn).
    let before = d.stderr().matches("CommandRejected").count();
    for bad in [
        vec!["reference", "abc"],
        vec!["reference", "nan"],
        vec!["reference", "0.1,0.2,0.3"],
        vec!["payload", "heavy"],
        vec!["payload", "inf"],
        vec!["frobnicate"],
    ] {
        let (code, _, text) = d.ctl(&bad);
        assert_eq!(code, 2, "{bad:?}: {text}");
        assert!(!text.is_empty(), "{bad:?}: says what is wrong");
    }
    std::thread::sleep(Duration::from_millis(100));
    assert_eq!(
        d.stderr().matches("CommandRejected").count(),
        before,
        "{}",
        d.stderr()
    );

    // Reset is refused while the daemon owns the rig, and the latch is untouched.
    let (code, a, text) = ctl_reset(&d);
    assert_eq!(code, 1, "{text}");
    assert!(
        a["reason"].as_str().unwrap().contains("pid"),
        "names the owner: {a}"
    );

    // Stop: waits for safe; the daemon then ends cleanly.
    let s = d.wait_state("running");
    assert!(s["last_seq"].as_u64().unwrap() > 0);
    let (code, a, text) = d.ctl(&["stop"]);
    assert_eq!(code, 0, "{text}");
    assert_eq!(
        (a["accepted"].as_bool(), a["state"].as_str()),
        (Some(true), Some("safe"))
    );
    assert_eq!(d.wait(Duration::from_secs(10)), Some(0), "{}", d.stderr());
    // No daemon: status and commands exit 3 and say so.
    let (code, s, text) = d.ctl(&["status", "--timeout", "0.2"]);
    assert_eq!(code, 3, "{text}");
    assert_eq!(
        (s["running"].as_bool(), s["state"].as_str()),
        (Some(false), Some("absent"))
    );
    let (code, e, text) = d.ctl(&["start", "--timeout", "0.2"]);
    assert_eq!(code, 3, "{text}");
    assert!(
        e["error"].as_str().unwrap().contains("no daemon for rig"),
        "{e}"
    );
}

/// `rtd ctl reset`: the latch and the owner lock are the controller's rig's, not the service
/// name's.
fn ctl_reset(d: &Daemon) -> (i32, serde_json::Value, String) {
    d.ctl_of(common::RIG_NAME, &["reset"])
}

#[test]
fn watch_prints_the_state_changes_of_a_start_and_a_stop() {
    let mut d = Daemon::new("watch");
    d.start(&["--wait-for-start", "--duration", "60"]);
    d.wait_state("armed");
    let out_path = d.dir.0.join("watch.out");
    let err_path = d.dir.0.join("watch.err");
    let mut watch = Kill(
        d.ctl_command(&["watch", "--timeout", "30"])
            .stdout(std::fs::File::create(&out_path).unwrap())
            .stderr(std::fs::File::create(&err_path).unwrap())
            .spawn()
            .unwrap(),
    );
    // It says when it is subscribed.
    assert!(
        telemetry_common::wait_until(Duration::from_secs(10), || {
            std::fs::read_to_string(&err_path).is_ok_and(|t| t.contains("watching the events"))
        }),
        "the watcher never subscribed: {}",
        std::fs::read_to_string(&err_path).unwrap_or_default()
    );
    assert_eq!(d.ctl(&["start"]).0, 0);
    assert_eq!(d.ctl(&["stop"]).0, 0);
    // Until Ctrl-C, once it printed the end of the run.
    assert!(
        telemetry_common::wait_until(Duration::from_secs(10), || {
            std::fs::read_to_string(&out_path).is_ok_and(|t| t.contains(r#""state":"safe""#))
        }),
        "never saw safe: {}",
        std::fs::read_to_string(&out_path).unwrap_or_default()
    );
    let pid = nix::unistd::Pid::from_raw(watch.0.id() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGINT).unwrap();
    let code = loop {
        if let Some(s) = watch.0.try_wait().unwrap() {
            break s.code();
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let text = std::fs::read_to_string(&out_path).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(code, Some(0), "{text}");
    let seen: Vec<(String, String)> = lines
        .iter()
        // A shared machine misses a deadline now and then (reported, not a fault here).
        .filter(|l| l["kind"] != "overrun")
        .map(|l| {
            (
                l["kind"].as_str().unwrap().into(),
                l["state"].as_str().unwrap().into(),
            )
        })
        .collect();
    let want = [
        ("command_accepted", "armed"),
        ("state_changed", "running"),
        ("command_accepted", "running"),
        ("state_changed", "stopping"),
        ("state_changed", "safe"),
    ];
    let want: Vec<(String, String)> = want
        .iter()
        .map(|(k, s)| (k.to_string(), s.to_string()))
        .collect();
    assert_eq!(seen, want, "{lines:?}");
    assert!(
        lines.iter().any(|l| l["reason"] == "start command"),
        "{lines:?}"
    );
    // The loop's own events are in cycle order (the publisher's answers carry the seq it had
    // last seen, so they may precede a loop event of the cycle before).
    let loop_seqs: Vec<u64> = lines
        .iter()
        .filter(|l| l["kind"] == "state_changed")
        .map(|l| l["seq"].as_u64().unwrap())
        .collect();
    assert!(loop_seqs.windows(2).all(|w| w[0] <= w[1]), "{lines:?}");
}

#[test]
fn reset_clears_a_latched_fault_and_the_next_start_runs() {
    let d = Daemon::new("reset");
    // A 3 V drive with the joint range narrowed to ±0.3 rad: the joint limit within ~0.15 s.
    let faulting = d.dir.0.join("fault.bin");
    let mut a = common::bound_artifact(3.0, 0.0);
    a.limits.joint_min = vec![-0.3];
    a.limits.joint_max = vec![0.3];
    ctl::save(&faulting, &a).unwrap();
    let out = d
        .command(&faulting, &["--fast", "--duration", "5"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Status names the latch (no daemon runs: exit 3).
    let (code, s, text) = d.ctl_of(common::RIG_NAME, &["status", "--timeout", "0.2"]);
    assert_eq!(code, 3, "{text}");
    let latched = s["latched"].as_str().expect("latched");
    assert!(
        latched.starts_with("fault at ") && latched.ends_with("joint limit"),
        "{latched}"
    );

    // Held until reset.
    let held = d
        .command(&d.ctl, &["--fast", "--duration", "0.1"])
        .output()
        .unwrap();
    assert_eq!(held.status.code(), Some(4));
    let (code, a, text) = ctl_reset(&d);
    assert_eq!(code, 0, "{text}");
    assert_eq!(
        (a["command"].as_str(), a["accepted"].as_bool()),
        (Some("reset"), Some(true))
    );
    assert!(a["reason"].as_str().unwrap().contains("joint limit"), "{a}");
    assert!(
        !d.state_dir()
            .join(format!("{}.latch", common::RIG_NAME))
            .exists()
    );
    // Nothing left to reset: refused, saying so.
    let (code, a, _) = ctl_reset(&d);
    assert_eq!(code, 1);
    assert!(a["reason"].as_str().unwrap().contains("not latched"), "{a}");
    let ran = d
        .command(&d.ctl, &["--fast", "--duration", "0.1"])
        .output()
        .unwrap();
    assert_eq!(
        ran.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ran.stderr)
    );
}
