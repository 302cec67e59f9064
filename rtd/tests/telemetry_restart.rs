//! A daemon killed with SIGKILL leaves its iceoryx2 node and services behind; the next start
//! cleans them up by itself and publishes again (no manual `rm -rf /tmp/iceoryx2`).

mod telemetry_common;

use iceoryx2::prelude::*;
use rtd::telemetry::{self, Sample, services};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;
use telemetry_common::*;

const CHILD_ENV: &str = "FLEXARM_TEST_CHILD_RIG";

/// Not a test on its own: the publisher process the restart test starts and kills. It runs
/// only when the parent asks for it (`--ignored` and the environment variable).
#[test]
#[ignore]
fn child_publisher() {
    let Ok(rig) = std::env::var(CHILD_ENV) else {
        return;
    };
    let (_thread, mut rt) = telemetry::start(&config(&rig)).unwrap();
    println!("CHILD-READY");
    let mut seq = 0;
    loop {
        rt.push_sample(&sample(seq));
        seq += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Kills the child if the test fails before it does.
struct KillOnDrop(std::process::Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn restart_after_sigkill_needs_no_manual_cleanup() {
    let rig = RigGuard::new("restart");
    let child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--ignored",
            "--exact",
            "child_publisher",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, &rig.0)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut child = KillOnDrop(child);
    let mut lines = BufReader::new(child.0.stdout.take().unwrap()).lines();
    assert!(
        lines.any(|l| l.is_ok_and(|l| l.trim_end().ends_with("CHILD-READY"))),
        "child never became ready"
    );

    // The child's node is alive and owns the services.
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    assert!(
        services::open::<Sample>(&node, &rig.0, "telemetry")
            .unwrap()
            .is_some()
    );
    drop(node);

    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(child.0.id() as i32),
        nix::sys::signal::Signal::SIGKILL,
    )
    .unwrap();
    child.0.wait().unwrap();

    // Start again in this process, as a restarted daemon would.
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).expect("restart after SIGKILL");
    assert!(
        !dead_node_named(&services::daemon_node_name(&rig.0)),
        "the dead daemon's node was removed"
    );

    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let f = services::open::<Sample>(&node, &rig.0, "telemetry")
        .unwrap()
        .unwrap();
    assert_eq!(
        f.dynamic_config().number_of_publishers(),
        1,
        "only the new publisher remains"
    );
    let sub = services::telemetry_subscriber(&f, &rig.0).unwrap();
    for k in 0..20 {
        assert!(rt.push_sample(&sample(1000 + k)));
    }
    let mut got = Vec::new();
    assert!(wait_until(Duration::from_secs(2), || {
        while let Some(s) = sub.receive().unwrap() {
            got.push(s.payload().seq);
        }
        got.len() >= 20
    }));
    assert_eq!(got, (1000..1020).collect::<Vec<_>>());
    drop(sub);
    thread.shutdown().unwrap();
}
