//! The supervisor speaks sd_notify over a unix datagram socket: READY=1 once the loop makes
//! progress, WATCHDOG=1 only while it does, and on a stall it forces the safe output, stops
//! pinging and asks the loop to stop.

use rtd::io::IoFault;
use rtd::looping::{SafeOutput, Shared};
use rtd::state::{State, StopReason, fault};
use rtd::supervisor::{Notifier, Supervisor, SupervisorConfig};
use std::os::unix::net::UnixDatagram;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

struct CountSafe(AtomicU32);
impl SafeOutput for CountSafe {
    fn force_safe(&self) -> Result<(), IoFault> {
        self.0.fetch_add(1, Ordering::SeqCst);
        Ok(())
    }
}

fn drain(sock: &UnixDatagram, until: Instant, out: &mut Vec<(Instant, String)>) {
    let mut buf = [0u8; 256];
    while Instant::now() < until {
        if let Ok(n) = sock.recv(&mut buf) {
            out.push((
                Instant::now(),
                String::from_utf8_lossy(&buf[..n]).into_owned(),
            ));
        }
    }
}

#[test]
fn ready_and_watchdog_only_while_the_loop_progresses_then_safe_output_on_a_stall() {
    let dir = std::env::temp_dir().join(format!("rtd-notify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("notify.sock");
    let _ = std::fs::remove_file(&path);
    let sock = UnixDatagram::bind(&path).unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(5)))
        .unwrap();

    let shared = Arc::new(Shared::default());
    assert!(shared.state.transition(State::Armed) && shared.state.transition(State::Running));
    let safe = Arc::new(CountSafe(AtomicU32::new(0)));
    let cfg = SupervisorConfig {
        poll: Duration::from_millis(5),
        stall_timeout: Duration::from_millis(80),
        stats_interval: Duration::from_secs(10),
        watchdog: Some(Duration::from_millis(40)),
        watch_signals: false,
    };
    let notifier = Notifier::at(path.to_str().unwrap()).unwrap();
    let sup = Supervisor::spawn(
        shared.clone(),
        Some(safe.clone() as Arc<dyn SafeOutput>),
        cfg,
        Some(notifier),
        Box::new(()),
    )
    .unwrap();

    // 250 ms of progress.
    let beater = {
        let shared = shared.clone();
        std::thread::spawn(move || {
            for k in 1..=50 {
                shared.beat(k);
                std::thread::sleep(Duration::from_millis(5));
            }
        })
    };
    let mut msgs = Vec::new();
    drain(
        &sock,
        Instant::now() + Duration::from_millis(250),
        &mut msgs,
    );
    beater.join().unwrap();
    let stalled_from = Instant::now();
    // Then none: after 80 ms a stall.
    drain(
        &sock,
        Instant::now() + Duration::from_millis(250),
        &mut msgs,
    );
    let rep = sup.stop();

    assert!(msgs[0].1.starts_with("READY=1"), "{msgs:?}");
    assert_eq!(
        msgs.iter().filter(|m| m.1.starts_with("READY=1")).count(),
        1
    );
    let pings: Vec<Instant> = msgs
        .iter()
        .filter(|m| m.1 == "WATCHDOG=1")
        .map(|m| m.0)
        .collect();
    assert!(
        pings.len() >= 5,
        "expected a ping every ~20 ms while progressing: {msgs:?}"
    );
    // No ping later than one ping interval after progress stopped.
    assert!(
        pings
            .iter()
            .all(|&t| t < stalled_from + Duration::from_millis(30)),
        "pinged during the stall: {msgs:?}"
    );
    assert!(msgs.iter().any(|m| m.1.contains("stalled")), "{msgs:?}");
    assert_eq!(
        safe.0.load(Ordering::SeqCst),
        1,
        "safe output forced exactly once"
    );
    assert!(shared.forced_safe());
    assert_eq!(shared.stop_reason(), StopReason::Stall);
    assert_ne!(shared.fault() & fault::STALL, 0);
    assert_eq!(rep.stall, Some(Some(true)));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_loop_that_is_not_armed_is_never_declared_stalled() {
    let shared = Arc::new(Shared::default()); // idle
    let cfg = SupervisorConfig {
        poll: Duration::from_millis(5),
        stall_timeout: Duration::from_millis(20),
        stats_interval: Duration::from_millis(20),
        watchdog: None,
        watch_signals: false,
    };
    let sup = Supervisor::spawn(shared.clone(), None, cfg, None, Box::new(())).unwrap();
    std::thread::sleep(Duration::from_millis(100));
    let rep = sup.stop();
    assert_eq!(rep.stall, None);
    assert!(!shared.forced_safe());
}
