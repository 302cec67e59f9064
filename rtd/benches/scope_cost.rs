//! What a live scope costs the daemon: `rtd --sim` (1DOF, 1 kHz, the shipped design) with
//! `rtd-log`, without and with a [`rtd::scope::Scope`] attached and read as a panel reads it
//! (a frame every 50 ms, serialised to JSON), in alternating pairs so that the machine's drift
//! falls on both arms alike. Prints the loop's wake-up latency and compute time (p50/p99/max,
//! from `--stats-json`), overruns, and what rtd-log and the scope lost, per run and as medians
//! per arm: the Markdown of BENCHMARKS.md.
//!
//!     cargo bench -p rtd --bench scope_cost -- [--seconds 20] [--pairs 3]
//!
//! As root the loop runs at SCHED_FIFO 80 as `rtd` does by default: it sleeps every period
//! (no busy loop); the scope's thread and this process stay at normal priority.

use rtd::scope::{Scope, ScopeOptions};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

struct Run {
    scope: bool,
    stats: Value,
    log: Value,
    scope_seen: u64,
    scope_lost: u64,
    frames: u64,
}

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map_or(default, |v| {
            v.parse()
                .unwrap_or_else(|_| panic!("{name} {v}: not a number"))
        })
}

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs")
}

fn read_json(p: &Path) -> Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap()
}

/// One run of `seconds` under its own service name and directories.
fn run(ctl: &Path, k: usize, scope: bool, seconds: f64) -> Run {
    let name = format!("bench-scope-{}-{k}", std::process::id());
    let dir = std::env::temp_dir().join(&name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut logger = Command::new(env!("CARGO_BIN_EXE_rtd-log"))
        .args(["--rig", &name, "--until-daemon-exits", "-o"])
        .arg(dir.join("run.csv"))
        .arg("--summary-json")
        .arg(dir.join("log.json"))
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let reader = scope.then(|| {
        let s = Scope::attach(&name, ScopeOptions::default()).unwrap();
        let stop = stop.clone();
        std::thread::spawn(move || {
            let (mut cursor, mut frames) = (0, 0u64);
            while !stop.load(Ordering::Acquire) {
                let f = s.frame_since(cursor);
                cursor = f.cursor;
                // What the panel sends to the browser.
                std::hint::black_box(serde_json::to_string(&f).unwrap());
                frames += 1;
                std::thread::sleep(Duration::from_millis(50));
            }
            let f = s.frame_since(cursor);
            (frames, (f.samples_seen, f.samples_lost))
        })
    });
    let mut rtd = Command::new(env!("CARGO_BIN_EXE_rtd"));
    rtd.arg("--controller")
        .arg(ctl)
        .arg("--sim")
        .arg(configs().join("rig1dof-horizontal.toml"))
        .args([
            "--duration",
            &seconds.to_string(),
            "--reference",
            "sine:0.3,0.5",
        ])
        .args([
            "--overrun-consecutive",
            "0",
            "--overrun-per-second",
            "0",
            "--allow-non-rt",
        ])
        .args(["--telemetry-name", &name, "--subscriber-timeout", "20"])
        .args(["--wait-for-subscribers", if scope { "2" } else { "1" }])
        .arg("--stats-json")
        .arg(dir.join("stats.json"))
        .arg("--state-dir")
        .arg(dir.join("state"))
        .arg("--lock-dir")
        .arg(dir.join("lock"))
        .env("RUST_LOG", "error")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.join("rtd.err")).unwrap());
    if nix::unistd::geteuid().is_root() {
        rtd.arg("--allow-root");
    }
    let status = rtd.status().unwrap();
    let err = std::fs::read_to_string(dir.join("rtd.err")).unwrap_or_default();
    assert!(status.success(), "rtd run {k}: {status}: {err}");
    let logged = logger.wait().unwrap();
    assert!(logged.success(), "rtd-log run {k}: {logged}");
    // Past the scope's pause that closes its last bucket.
    std::thread::sleep(Duration::from_millis(200));
    stop.store(true, Ordering::Release);
    let (frames, (scope_seen, scope_lost)) = reader.map_or((0, (0, 0)), |r| r.join().unwrap());
    let r = Run {
        scope,
        stats: read_json(&dir.join("stats.json")),
        log: read_json(&dir.join("log.json")),
        scope_seen,
        scope_lost,
        frames,
    };
    let _ = std::fs::remove_dir_all(&dir);
    // SAFETY: this run's processes have ended and its scope is dropped.
    let _ = unsafe { rtd::telemetry::services::force_remove_rig(&name) };
    r
}

fn us(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN) / 1e3
}

fn dist(v: &Value) -> String {
    format!(
        "{:.1} / {:.1} / {:.1}",
        us(&v["p50"]),
        us(&v["p99"]),
        us(&v["max"])
    )
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

fn main() {
    // Only errors from iceoryx2 (its missing-config warning is noise here).
    let log = rtd::logging::init(rtd::logging::Options {
        iceoryx2_level: iceoryx2::prelude::LogLevel::Error,
        ..rtd::logging::Options::new("scope_cost", "error")
    });
    // `cargo bench` passes `--bench`; everything else is ours.
    let seconds = arg("--seconds", 20.0);
    let pairs = arg("--pairs", 3.0) as usize;
    let dir = std::env::temp_dir().join(format!("bench-scope-ctl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ctl = dir.join("ctl.bin");
    let d = design::synth::Design::load(&configs().join("design-1dof.toml")).unwrap();
    let a = design::synth::synth_rig(&configs().join("rig1dof-horizontal.toml"), &d)
        .unwrap()
        .artifact;
    ctl::save(&ctl, &a).unwrap();

    let mut runs = Vec::new();
    for p in 0..pairs {
        // Alternate which arm goes first.
        let order = if p % 2 == 0 {
            [false, true]
        } else {
            [true, false]
        };
        for scope in order {
            runs.push(run(&ctl, runs.len(), scope, seconds));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    log.finish(Duration::from_millis(100));

    println!(
        "| run | scope | cycles | overruns | rtd-log lost | scope seen / lost (frames read) | latency p50 / p99 / max µs | compute p50 / p99 / max µs |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (k, r) in runs.iter().enumerate() {
        let scope = if r.scope {
            format!("{} / {} ({})", r.scope_seen, r.scope_lost, r.frames)
        } else {
            String::new()
        };
        println!(
            "| {} | {} | {} | {} | {} | {scope} | {} | {} |",
            k + 1,
            if r.scope { "attached" } else { "none" },
            r.stats["cycles"],
            r.stats["overruns"],
            r.log["lost"],
            dist(&r.stats["latency_ns"]),
            dist(&r.stats["compute_ns"]),
        );
    }
    println!();
    println!(
        "| arm (median of {pairs} runs) | latency p50 / p99 / max µs | compute p50 / p99 / max µs | overruns | rtd-log lost |"
    );
    println!("|---|---|---|---|---|");
    for scope in [false, true] {
        let of = |f: &dyn Fn(&Run) -> f64| {
            median(runs.iter().filter(|r| r.scope == scope).map(f).collect())
        };
        let m = |group: &'static str, q: &'static str| of(&|r: &Run| us(&r.stats[group][q]));
        println!(
            "| {} | {:.1} / {:.1} / {:.1} | {:.1} / {:.1} / {:.1} | {} | {} |",
            if scope { "scope attached" } else { "no scope" },
            m("latency_ns", "p50"),
            m("latency_ns", "p99"),
            m("latency_ns", "max"),
            m("compute_ns", "p50"),
            m("compute_ns", "p99"),
            m("compute_ns", "max"),
            of(&|r: &Run| r.stats["overruns"].as_f64().unwrap_or(f64::NAN)),
            of(&|r: &Run| r.log["lost"].as_f64().unwrap_or(f64::NAN)),
        );
    }
}
