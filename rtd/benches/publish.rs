//! The cost of one telemetry publish: the loop's ring push, and the publisher thread's iceoryx2
//! send, against a plain 816-byte copy measured in the same process (the baseline).
//!
//! Also the reason for the ring: the first `send()` after a subscriber connects maps that
//! subscriber's memory inside the calling thread; its time is reported beside a steady send.
//!
//!     cargo bench -p rtd --bench publish
//!
//! Prints nanoseconds per operation (median and max over batches, and p99 where per-call).

use iceoryx2::prelude::*;
use rtd::telemetry::{Sample, ring, services};
use std::hint::black_box;
use std::time::Instant;

const BATCH: usize = 1000;
const BATCHES: usize = 200;

fn sample(seq: u64) -> Sample {
    let mut s = Sample::zeroed();
    s.seq = seq;
    s.n_y = 8;
    s.n_x = 20;
    s
}

/// ns per operation for each batch of `BATCH` calls of `f`.
fn per_op(mut f: impl FnMut(usize)) -> Vec<f64> {
    let mut out = Vec::with_capacity(BATCHES);
    for b in 0..BATCHES {
        let t = Instant::now();
        for i in 0..BATCH {
            f(b * BATCH + i);
        }
        out.push(t.elapsed().as_nanos() as f64 / BATCH as f64);
    }
    out
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((p * v.len() as f64) as usize).min(v.len() - 1)]
}

fn main() {
    // Baseline: copy one sample into a slot of a preallocated array.
    let mut slots = vec![Sample::zeroed(); 1024];
    let mut base = per_op(|i| {
        slots[i & 1023] = black_box(sample(i as u64));
        black_box(&slots[i & 1023]);
    });
    let base_med = median(&mut base);

    // Ring push (consumer drains between batches, so no push is refused).
    let (mut p, mut c) = ring::channel::<Sample>(BATCH);
    let mut push = Vec::with_capacity(BATCHES);
    for b in 0..BATCHES {
        let t = Instant::now();
        for i in 0..BATCH {
            assert!(p.push(black_box(&sample((b * BATCH + i) as u64))));
        }
        push.push(t.elapsed().as_nanos() as f64 / BATCH as f64);
        while c.pop().is_some() {}
    }
    let push_med = median(&mut push);
    let push_max = push.iter().cloned().fold(0.0, f64::max);

    // iceoryx2 send_copy of a sample, with one subscriber that drains.
    let rig = format!("bench{}", std::process::id());
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let svc = services::create(&node, &rig, &services::Qos::default()).unwrap();
    let publisher = svc.telemetry.publisher_builder().create().unwrap();
    let mut send0 = per_op(|i| {
        publisher.send_copy(sample(i as u64)).unwrap();
    });
    let sub = services::telemetry_subscriber(&svc.telemetry, &rig).unwrap();
    let mut send1 = Vec::with_capacity(BATCHES);
    for b in 0..BATCHES {
        let t = Instant::now();
        for i in 0..BATCH / 10 {
            publisher.send_copy(sample((b * BATCH + i) as u64)).unwrap();
        }
        send1.push(t.elapsed().as_nanos() as f64 / (BATCH / 10) as f64);
        while sub.receive().unwrap().is_some() {}
    }
    drop(sub);

    // The first send after a subscriber connects (connection set-up in the sender's thread).
    let mut connect = Vec::new();
    let mut steady = Vec::new();
    for k in 0..50u64 {
        let sub = services::telemetry_subscriber(&svc.telemetry, &rig).unwrap();
        let t = Instant::now();
        publisher.send_copy(sample(k)).unwrap();
        connect.push(t.elapsed().as_nanos() as f64);
        let t = Instant::now();
        publisher.send_copy(sample(k)).unwrap();
        steady.push(t.elapsed().as_nanos() as f64);
        drop(sub);
    }
    let (send0_med, send1_med) = (median(&mut send0), median(&mut send1));
    println!(
        "telemetry publish cost, ns per sample of {} bytes (median over {BATCHES} batches)",
        size_of::<Sample>()
    );
    println!("  baseline copy into an array     {base_med:8.1}   ratio 1.00");
    println!(
        "  ring push (RT thread)           {push_med:8.1}   ratio {:.2}   max batch {push_max:.1}",
        push_med / base_med
    );
    println!(
        "  iceoryx2 send_copy, 0 subs      {send0_med:8.1}   ratio {:.2}",
        send0_med / base_med
    );
    println!(
        "  iceoryx2 send_copy, 1 sub       {send1_med:8.1}   ratio {:.2}",
        send1_med / base_med
    );
    println!(
        "  send after a subscriber connects: median {:.0} ns, p90 {:.0} ns, max {:.0} ns; the next send: median {:.0} ns, max {:.0} ns (50 connects)",
        pct(&mut connect.clone(), 0.5),
        pct(&mut connect.clone(), 0.9),
        connect.iter().cloned().fold(0.0, f64::max),
        pct(&mut steady.clone(), 0.5),
        steady.iter().cloned().fold(0.0, f64::max),
    );
}
