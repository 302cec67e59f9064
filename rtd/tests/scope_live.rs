//! The scope against a running `rtd --sim` at 1 kHz beside `rtd-log`: it connects when the
//! daemon appears, its samples advance while it is read, every bucket's min/max equals the
//! extremes of the logged rows in that bucket, the latency histogram counts every cycle, the
//! events show the run's state changes, and it loses no sample.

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
use rtd::scope::{Bucket, Scope, ScopeOptions};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn the_scope_follows_a_live_run_exactly_and_loses_nothing() {
    let mut d = Daemon::new("scope");
    let csv = d.dir.0.join("run.csv");
    let mut logger = Kill(
        Command::new(env!("CARGO_BIN_EXE_rtd-log"))
            .args([
                "--rig",
                &d.rig.0,
                "--until-daemon-exits",
                "--duration",
                "60",
                "-o",
            ])
            .arg(&csv)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    // Attached before the daemon exists: it connects when the services appear.
    let opts = ScopeOptions {
        bucket_s: 0.01,
        window_s: 10.0,
    };
    let scope = Scope::attach(&d.rig.0, opts).unwrap();
    assert_eq!(scope.frame_since(0).state, "absent");
    // Held armed until both the scope and rtd-log are subscribed: both see sample 0.
    d.start(&["--duration", "2", "--wait-for-subscribers", "2"]);

    // Read as a panel would, every 50 ms, until the run ended.
    let (mut cursor, mut buckets, mut events) = (0, Vec::<Bucket>::new(), Vec::new());
    let mut seen_counts = Vec::new();
    let end = Instant::now() + Duration::from_secs(30);
    loop {
        let f = scope.frame_since(cursor);
        assert!(f.cursor >= cursor);
        cursor = f.cursor;
        assert_eq!(f.samples_lost, 0, "lost while read at 1 kHz");
        seen_counts.push(f.samples_seen);
        let state_now = f.state.clone();
        buckets.extend(f.buckets);
        events.extend(f.events);
        let ended = d.child.as_mut().unwrap().0.try_wait().unwrap().is_some();
        if ended && state_now == "safe" {
            break;
        }
        assert!(Instant::now() < end, "the run never ended: {}", d.stderr());
        std::thread::sleep(Duration::from_millis(50));
    }
    // One more read after the pause that closes the last bucket.
    std::thread::sleep(Duration::from_millis(200));
    let last = scope.frame_since(cursor);
    buckets.extend(last.buckets.iter().cloned());
    events.extend(last.events.iter().cloned());
    assert_eq!(d.wait(Duration::from_secs(5)), Some(0), "{}", d.stderr());

    // Samples advanced while the run was read.
    let distinct = seen_counts.windows(2).filter(|w| w[1] > w[0]).count();
    assert!(distinct >= 10, "{seen_counts:?}");

    // rtd-log's run: every row is a sample, and the scope saw as many.
    let code = loop {
        if let Some(s) = logger.0.try_wait().unwrap() {
            break s.code();
        }
        assert!(Instant::now() < end, "rtd-log did not end");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(code, Some(0));
    let run = ctl::run::Run::read(&csv).unwrap();
    let t = run.time();
    assert!(t.len() >= 1900, "{} rows", t.len());
    assert_eq!(last.samples_seen, t.len() as u64);
    assert_eq!(last.samples_lost, 0);
    assert_eq!(buckets.iter().map(|b| b.n as usize).sum::<usize>(), t.len());

    // Every bucket against the rows of its 10 ms, signal by signal (names are the CSV's).
    let bucket_ns = 10_000_000u64;
    let t_ns: Vec<u64> = t.iter().map(|&t| (t * 1e9).round() as u64).collect();
    let columns: Vec<&[f64]> = last
        .signals
        .iter()
        .map(|s| {
            run.column(&s.name)
                .unwrap_or_else(|| panic!("{} not in the CSV", s.name))
        })
        .collect();
    let groups: Vec<&str> = last.signals.iter().map(|s| s.group.as_str()).collect();
    for g in ["reference", "tip", "joint", "strain", "input"] {
        assert!(groups.contains(&g), "{g} in {groups:?}");
    }
    for b in &buckets {
        let idx = (b.t * 1e9).round() as u64 / bucket_ns;
        let rows: Vec<usize> = (0..t_ns.len())
            .filter(|&r| t_ns[r] / bucket_ns == idx)
            .collect();
        assert_eq!(rows.len(), b.n as usize, "bucket at {} s", b.t);
        for (k, col) in columns.iter().enumerate() {
            let lo = rows.iter().map(|&r| col[r]).fold(f64::INFINITY, f64::min);
            let hi = rows
                .iter()
                .map(|&r| col[r])
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(
                (b.min[k], b.max[k]),
                (lo, hi),
                "{} at {} s",
                last.signals[k].name,
                b.t
            );
        }
    }
    // The noise of the sensors moves at least one envelope (the test compares real ranges).
    assert!(
        buckets
            .iter()
            .any(|b| b.min.iter().zip(&b.max).any(|(a, z)| z > a))
    );

    // Every cycle's wake-up latency is in the histogram (the final sample carries none).
    let counted: u64 = last.latency_us.iter().map(|b| b.count).sum();
    assert_eq!(counted, last.samples_seen - 1);
    // The run's state changes, in order.
    let states: Vec<&str> = events
        .iter()
        .filter(|e| e.kind == "state_changed")
        .map(|e| e.text.split(':').next().unwrap())
        .collect();
    assert_eq!(
        states,
        ["armed", "running", "stopping", "safe"],
        "{events:?}"
    );
}

#[test]
fn the_scope_follows_the_next_daemon_after_one_ends() {
    let mut d = Daemon::new("scope-restart");
    let scope = Scope::attach(&d.rig.0, ScopeOptions::default()).unwrap();
    let mut cycles = 0;
    for run in 0..2 {
        let stats = d.dir.0.join(format!("stats{run}.json"));
        let stats_arg = stats.to_str().unwrap().to_string();
        d.start(&[
            "--duration",
            "0.3",
            "--wait-for-subscribers",
            "1",
            "--stats-json",
            &stats_arg,
        ]);
        assert_eq!(d.wait(Duration::from_secs(20)), Some(0), "{}", d.stderr());
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        // The final sample is published besides the cycles.
        cycles += s["cycles"].as_u64().unwrap() + 1;
        let seen = || scope.frame_since(0).samples_seen;
        assert!(
            telemetry_common::wait_until(Duration::from_secs(5), || seen() == cycles),
            "saw {} of {cycles}",
            seen()
        );
    }
    std::thread::sleep(Duration::from_millis(200));
    let f = scope.frame_since(0);
    assert_eq!((f.samples_lost, f.state.as_str()), (0, "safe"));
    let restarts: Vec<_> = f.events.iter().filter(|e| e.kind == "scope").collect();
    assert_eq!(restarts.len(), 1, "{:?}", f.events);
    assert_eq!(restarts[0].text, "new run from seq 0");
    // The kept buckets are the second run's: its ~300 samples, from t = 0.
    let n: u32 = f.buckets.iter().map(|b| b.n).sum();
    assert!(
        f.buckets[0].t == 0.0 && n as u64 <= cycles / 2 + 5,
        "{n} of {cycles}"
    );
}
