//! `rtd-log`'s memory does not grow with the run (it once kept 16 B per sample, ≈ 1.4 GB
//! a day at 1 kHz): 10⁶ samples through the in-process [`Recorder`] leave its heap where it
//! was after the first thousand. A counting global allocator measures the bytes live.

use counting_alloc::live_bytes;
use rtd::telemetry::Sample;
use rtd::telemetry::logger::linefile::FlushPolicy;
use rtd::telemetry::logger::recorder::Recorder;
use std::time::{Duration, Instant};

#[global_allocator]
static ALLOC: counting_alloc::Counting = counting_alloc::Counting;

/// A small sample (one measurement) so that 10⁶ rows stay a small file.
fn sample(seq: u64) -> Sample {
    let mut s = Sample::zeroed();
    s.seq = seq;
    s.t_ns = seq * 1_000_000;
    s.n_y = 1;
    s.y[0] = (seq % 10) as f64;
    // Latencies spread over 1 ns .. 4 ms and compute times over 0 .. 100 µs: every bin
    // region of the histograms is touched.
    s.wakeup_latency_ns = ((seq * 7919) % 4_000_000) as i64;
    s.compute_ns = ((seq * 104_729) % 100_000) as u32;
    s
}

#[test]
fn the_recorders_memory_does_not_grow_with_the_sample_count() {
    const NODE: u128 = 7;
    let dir = std::env::temp_dir().join(format!("rtdlog-mem-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    /// Removes the directory even when an assertion fails.
    struct Clean(std::path::PathBuf);
    impl Drop for Clean {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
    let _clean = Clean(dir.clone());
    let csv = dir.join("run.csv");
    let mut rec = Recorder::new(&csv, FlushPolicy::default(), Duration::from_millis(50));
    let feed = |rec: &mut Recorder, seqs: std::ops::Range<u64>| {
        for k in seqs {
            let now = Instant::now();
            rec.sample(NODE, &sample(k), now);
            rec.settle(now, false);
            if k % 64 == 0 {
                rec.tick(now);
            }
        }
    };
    feed(&mut rec, 0..1000);
    let (live0, heap0) = (live_bytes(), rec.heap_bytes());
    feed(&mut rec, 1000..1_001_000);
    let (live1, heap1) = (live_bytes(), rec.heap_bytes());
    assert!(!rec.failed());
    eprintln!("live heap {live0} → {live1} B, recorder {heap0} → {heap1} B");
    // The old logger: 16 B × 10⁶ = 16 MB more.
    assert!(
        live1 - live0 < 64 * 1024,
        "live heap grew by {} B over 10⁶ samples",
        live1 - live0
    );
    assert_eq!(
        heap1, heap0,
        "the recorder's buffers and histograms are fixed"
    );
    let s = rec.finish();
    assert_eq!((s.samples, s.rows, s.lost), (1_001_000, 1_001_000, 0));
    // The statistics still describe all of them: the maximum latency is exact.
    assert_eq!(
        s.latency_ns.max,
        (0..1_001_000u64)
            .map(|k| sample(k).wakeup_latency_ns)
            .max()
            .unwrap()
    );
    assert_eq!(
        s.latency_histogram.iter().map(|b| b.count).sum::<u64>(),
        1_001_000
    );
}
