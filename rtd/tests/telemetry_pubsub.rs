//! The publisher thread and iceoryx2 subscribers in one process: ordered delivery, and a
//! stalled subscriber that loses samples without costing an active one anything.

mod telemetry_common;

use rtd::telemetry::{self, Sample, services};
use std::time::Duration;
use telemetry_common::*;

type Sub = iceoryx2::port::subscriber::Subscriber<iceoryx2::prelude::ipc::Service, Sample, ()>;

fn subscribe(node: &iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>, rig: &str) -> Sub {
    let f = services::open::<Sample>(node, rig, "telemetry")
        .unwrap()
        .expect("daemon created the service");
    services::telemetry_subscriber(&f, rig).unwrap()
}

fn node() -> iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service> {
    use iceoryx2::prelude::*;
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

fn drain(sub: &Sub, into: &mut Vec<Sample>) {
    while let Some(s) = sub.receive().unwrap() {
        into.push(*s.payload());
    }
}

/// Pushes `n` samples, `per_ms` every millisecond (the loop's rate), while `active` drains.
fn run_loop(
    rt: &mut telemetry::RtTelemetry,
    n: u64,
    per_ms: u64,
    active: &Sub,
    got: &mut Vec<Sample>,
) {
    let mut seq = 0;
    while seq < n {
        for _ in 0..per_ms.min(n - seq) {
            assert!(rt.push_sample(&sample(seq)), "ring full at {seq}");
            seq += 1;
        }
        std::thread::sleep(Duration::from_millis(1));
        drain(active, got);
    }
}

#[test]
fn every_sample_arrives_in_order_with_its_contents() {
    let rig = RigGuard::new("pubsub");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    let node = node();
    let sub = subscribe(&node, &rig.0);
    let n = 2000;
    let mut got = Vec::new();
    run_loop(&mut rt, n, 5, &sub, &mut got);
    assert!(wait_until(Duration::from_secs(2), || {
        drain(&sub, &mut got);
        got.len() as u64 >= n
    }));
    let stats = thread.shutdown().unwrap();
    assert_eq!(stats.samples_published, n);
    assert_eq!(stats.send_failures, 0);
    assert_eq!(got.len() as u64, n);
    for (i, s) in got.iter().enumerate() {
        assert_eq!(
            *s,
            sample(i as u64),
            "sample {i} differs after the round trip"
        );
    }
}

#[test]
fn a_stalled_subscriber_sees_gaps_and_the_active_one_loses_nothing() {
    let rig = RigGuard::new("stall");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    let node = node();
    let stalled = subscribe(&node, &rig.0);
    let active = subscribe(&node, &rig.0);
    let buffer = stalled.buffer_size();
    // 5 kHz for 0.6 s: three times the stalled subscriber's buffer.
    let n = 3 * buffer as u64;
    let mut got = Vec::new();
    run_loop(&mut rt, n, 5, &active, &mut got);
    assert!(wait_until(Duration::from_secs(2), || {
        drain(&active, &mut got);
        got.len() as u64 >= n
    }));
    let stats = thread.shutdown().unwrap();
    assert_eq!(
        stats.samples_published, n,
        "the publisher never blocked or failed"
    );
    let seqs: Vec<u64> = got.iter().map(|s| s.seq).collect();
    assert_eq!(
        seqs,
        (0..n).collect::<Vec<_>>(),
        "the active subscriber lost nothing"
    );

    // Safe overflow: the stalled queue kept only the newest `buffer` samples.
    let mut old = Vec::new();
    drain(&stalled, &mut old);
    assert_eq!(old.len(), buffer);
    assert_eq!(old.last().unwrap().seq, n - 1, "it holds the newest sample");
    let first = old[0].seq;
    assert_eq!(
        first,
        n - buffer as u64,
        "the gap from seq 0 shows {first} lost samples"
    );
    assert!(old.windows(2).all(|w| w[1].seq == w[0].seq + 1));
}

#[test]
fn a_full_ring_refuses_and_counts_without_blocking() {
    let rig = RigGuard::new("ringfull");
    let mut cfg = config(&rig.0);
    cfg.ring_capacity = 8;
    cfg.poll_period = Duration::from_millis(100);
    let (thread, mut rt) = telemetry::start(&cfg).unwrap();
    let t0 = std::time::Instant::now();
    let accepted = (0..100).filter(|&k| rt.push_sample(&sample(k))).count();
    assert!(
        t0.elapsed() < Duration::from_millis(50),
        "pushing never waits"
    );
    // 8 slots, one of them kept for the final sample.
    assert!((7..100).contains(&accepted), "{accepted} accepted");
    assert_eq!(rt.dropped_samples(), 100 - accepted as u64);
    // The run's final sample (state safe) still gets through a ring the run filled.
    let mut last = sample(100);
    last.state = telemetry::LoopState::Safe as u8;
    assert!(rt.push_sample(&last), "the final sample is never dropped");
    let stats = thread.shutdown().unwrap();
    assert_eq!(stats.samples_dropped_in_ring, 100 - accepted as u64);
    assert_eq!(stats.samples_published, accepted as u64 + 1);
}

/// `--wait-for-subscribers`: the wait times out without a subscriber, ends when one connects
/// late, and that subscriber then receives the first sample sent after it.
#[test]
fn waiting_for_a_late_subscriber_gives_it_the_first_sample() {
    use std::time::Instant;
    let rig = RigGuard::new("waitsub");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    let t0 = Instant::now();
    assert_eq!(
        thread.wait_for_subscribers(1, Duration::from_millis(200), || false),
        0
    );
    assert!(t0.elapsed() >= Duration::from_millis(200));
    // Give up at once when told to (a signal during the wait).
    assert_eq!(
        thread.wait_for_subscribers(1, Duration::from_secs(60), || true),
        0
    );

    let name = rig.0.clone();
    let late = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(300));
        let node = node();
        let sub = subscribe(&node, &name);
        // Keep the port until the first sample arrived.
        assert!(wait_until(Duration::from_secs(10), || {
            matches!(sub.receive(), Ok(Some(s)) if s.payload().seq == 0)
        }));
    });
    let t1 = Instant::now();
    assert_eq!(
        thread.wait_for_subscribers(1, Duration::from_secs(30), || false),
        1
    );
    assert!(
        t1.elapsed() >= Duration::from_millis(250),
        "{:?}",
        t1.elapsed()
    );
    assert!(rt.push_sample(&sample(0)));
    late.join().expect("the late subscriber received seq 0");
    thread.shutdown().unwrap();
}
