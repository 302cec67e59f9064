//! Least privilege: started as root, `rtd` refuses unless told which user to
//! become; with `--user` it runs as that user with only CAP_SYS_NICE and CAP_IPC_LOCK (and
//! still gets SCHED_FIFO and mlockall through them), an empty ambient set, a bounding set of
//! the two and no_new_privs. Someone outside the trust model (another uid) can neither command
//! the daemon nor read its telemetry. Needs root (to switch users); skipped otherwise.

use crate::common::*;
use crate::telemetry_common::{RigGuard, config};
use rtd::telemetry::{self, Command, CommandKind, Sample, services};
use std::os::unix::process::CommandExt;
use std::process::{Command as Proc, Stdio};
use std::time::Duration;

const NOBODY: u32 = 65534;
const CHILD: &str = "FAULT_MATRIX_OUTSIDER";

fn root() -> bool {
    // SAFETY: geteuid has no preconditions.
    let r = unsafe { libc::geteuid() } == 0;
    if !r {
        eprintln!("SKIPPED: switching users needs root; this test process is not root");
    }
    r
}

fn field<'a>(status: &'a str, name: &str) -> &'a str {
    status
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{name}:")))
        .map_or("", str::trim)
}

#[test]
fn as_root_rtd_refuses_or_becomes_the_user_with_only_two_capabilities() {
    if !root() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("fault-matrix-user-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ctl = dir.join("ctl.bin");
    ctl::save(&ctl, &bound_artifact(CREEP_V, 0.0)).unwrap();
    // The latch and the locks where nobody may write them.
    let shared = dir.join("shared");
    std::fs::create_dir_all(&shared).unwrap();
    std::os::unix::fs::chown(&shared, Some(NOBODY), Some(NOBODY)).unwrap();
    let base = |c: &mut Proc| {
        c.arg("--controller")
            .arg(&ctl)
            .arg("--state-dir")
            .arg(shared.join("state"))
            .arg("--lock-dir")
            .arg(shared.join("lock"))
            .arg("--sim")
            .arg(rig_file())
            .args(["--no-telemetry", "--allow-non-rt", "--priority", "10"])
            // About privileges, not timing: a loaded CI machine's overruns must not fault it.
            .args(["--overrun-consecutive", "0", "--overrun-per-second", "0"]);
    };
    // Root without --user: refused, before anything is opened.
    let mut c = Proc::new(env!("CARGO_BIN_EXE_rtd"));
    base(&mut c);
    let out = c.args(["--duration", "0.1"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("refuses to run as root") && err.contains("--user"),
        "{err}"
    );
    assert!(!err.contains("load and validate controller"), "{err}");

    // --user nobody: runs as nobody with the two capabilities, and they work.
    let mut c = Proc::new(env!("CARGO_BIN_EXE_rtd"));
    base(&mut c);
    let child = c
        .args(["--duration", "3", "--user", "nobody"])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id();
    // Wait (on a loaded machine start-up takes a while) until the loop, the supervisor and
    // the main thread exist; then every thread of it has the same credentials.
    let read_tasks = || -> Vec<String> {
        std::fs::read_dir(format!("/proc/{pid}/task"))
            .map(|d| {
                d.filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("status")).ok())
                    .collect()
            })
            .unwrap_or_default()
    };
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    let mut tasks = read_tasks();
    while tasks.len() < 3 && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
        tasks = read_tasks();
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        tasks.len() >= 3,
        "loop, supervisor and main threads: {}",
        tasks.len()
    );
    for st in &tasks {
        let uids: Vec<&str> = field(st, "Uid").split_whitespace().collect();
        assert_eq!(uids, ["65534"; 4], "real, effective, saved, fs uid");
        assert_eq!(field(st, "Gid").split_whitespace().next(), Some("65534"));
        // CAP_IPC_LOCK (14) and CAP_SYS_NICE (23): 0x804000.
        for set in ["CapPrm", "CapEff", "CapBnd"] {
            assert_eq!(field(st, set), "0000000000804000", "{set}");
        }
        assert_eq!(field(st, "CapInh"), "0000000000000000");
        assert_eq!(field(st, "CapAmb"), "0000000000000000");
        assert_eq!(field(st, "NoNewPrivs"), "1");
    }
    assert!(err.contains("switched to nobody"), "{err}");
    // The kept capabilities are enough for the real-time set-up.
    assert!(
        err.contains("SCHED_FIFO on loop thread          ok"),
        "{err}"
    );
    assert!(
        err.contains("lock memory                        ok"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// In the child (uid nobody): tries to command and to read the rig's services; prints what
/// worked.
#[test]
fn outsider_child() {
    let Ok(rig) = std::env::var(CHILD) else {
        return;
    };
    use iceoryx2::prelude::*;
    // SAFETY: getuid has no preconditions.
    println!("OUTSIDER uid {}", unsafe { libc::getuid() });
    let node = match NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
    {
        Ok(n) => n,
        Err(e) => {
            println!("OUTSIDER node refused: {e:?}");
            return;
        }
    };
    match services::open::<Command>(&node, &rig, "command") {
        Ok(Some(f)) => match f.publisher_builder().create() {
            Ok(p) => match p.send_copy(Command::new(CommandKind::Stop, 7, [0.0; 4])) {
                Ok(_) => println!("OUTSIDER COMMANDED"),
                Err(e) => println!("OUTSIDER send refused: {e:?}"),
            },
            Err(e) => println!("OUTSIDER publisher refused: {e:?}"),
        },
        Ok(None) => println!("OUTSIDER command service not visible"),
        Err(e) => println!("OUTSIDER command refused: {e}"),
    }
    match services::open::<Sample>(&node, &rig, "telemetry") {
        Ok(Some(f)) => match services::telemetry_subscriber(&f, &rig) {
            Ok(s) => {
                std::thread::sleep(Duration::from_millis(100));
                if let Ok(Some(_)) = s.receive() {
                    println!("OUTSIDER READ");
                } else {
                    println!("OUTSIDER subscribed, nothing received");
                }
            }
            Err(e) => println!("OUTSIDER subscriber refused: {e}"),
        },
        Ok(None) => println!("OUTSIDER telemetry service not visible"),
        Err(e) => println!("OUTSIDER telemetry refused: {e}"),
    }
}

#[test]
fn another_uid_can_neither_command_nor_read() {
    if !root() {
        return;
    }
    let rig = RigGuard::new("outsider");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    let publishing = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
    let p2 = publishing.clone();
    let pusher = std::thread::spawn(move || {
        let mut seq = 0;
        while p2.load(std::sync::atomic::Ordering::Relaxed) {
            rt.push_sample(&crate::telemetry_common::sample(seq));
            seq += 1;
            std::thread::sleep(Duration::from_millis(1));
        }
        rt
    });
    let out = Proc::new(std::env::current_exe().unwrap())
        .args([
            "privilege::outsider_child",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD, &rig.0)
        .uid(NOBODY)
        .gid(NOBODY)
        .output()
        .unwrap();
    publishing.store(false, std::sync::atomic::Ordering::Relaxed);
    let mut rt = pusher.join().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    eprintln!("{text}");
    assert!(
        text.contains("OUTSIDER uid 65534"),
        "the child did not run as nobody: {text}"
    );
    assert!(
        !text.contains("OUTSIDER COMMANDED"),
        "another uid commanded the daemon"
    );
    assert!(
        !text.contains("OUTSIDER READ"),
        "another uid read the telemetry"
    );
    assert!(
        rt.poll_command().is_none(),
        "a command got through to the loop"
    );
    let stats = thread.shutdown().unwrap();
    assert_eq!(stats.commands_accepted + stats.commands_rejected, 0);
}
