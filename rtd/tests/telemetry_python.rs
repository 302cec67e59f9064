//! examples/subscriber.py (the `iceoryx2` PyPI package) decodes real samples from the daemon's
//! publisher. Skipped, with a message, only where python3 with iceoryx2 cannot be had.

mod telemetry_common;

use rtd::telemetry;
use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use telemetry_common::*;

fn python_with_iceoryx2() -> Result<(), String> {
    let has = || {
        Command::new("python3")
            .args(["-c", "import iceoryx2"])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
    };
    if has() {
        return Ok(());
    }
    let req = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/requirements.txt");
    let out = Command::new("python3")
        .args(["-m", "pip", "install", "--quiet", "-r"])
        .arg(&req)
        .output()
        .map_err(|e| format!("python3 not runnable: {e}"))?;
    if has() {
        Ok(())
    } else {
        Err(format!(
            "pip install -r {} failed: {}",
            req.display(),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

#[test]
fn python_subscriber_decodes_real_samples() {
    if let Err(why) = python_with_iceoryx2() {
        eprintln!("SKIPPED: python3 with iceoryx2==0.10.0 is not available: {why}");
        return;
    }
    let rig = RigGuard::new("py");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    // Publish at 1 kHz until the script is done (it subscribes whenever it is ready).
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let pusher = std::thread::spawn(move || {
        let mut seq = 0;
        while !stop2.load(Ordering::Relaxed) {
            rt.push_sample(&sample(seq));
            seq += 1;
            std::thread::sleep(Duration::from_millis(1));
        }
    });
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/subscriber.py");
    let out = Command::new("python3")
        .arg(&script)
        .args([
            "--rig",
            &rig.0,
            "--count",
            "200",
            "--timeout",
            "4",
            "--json",
        ])
        .env("IOX2_LOG_LEVEL", "Error")
        .output()
        .unwrap();
    stop.store(true, Ordering::Relaxed);
    pusher.join().unwrap();
    thread.shutdown().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "subscriber.py failed: {stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(stdout.trim().lines().last().unwrap()).unwrap();
    assert_eq!(v["received"], 200);
    assert_eq!(v["lost"], 0);
    let first = v["samples"][0].clone();
    let seq = first["seq"].as_u64().unwrap();
    let expect = sample(seq);
    assert_eq!(first["version"], 1);
    assert_eq!(first["state"], "running");
    assert_eq!(first["t"].as_f64().unwrap(), expect.t_ns as f64 / 1e9);
    let y: Vec<f64> = serde_json::from_value(first["y"].clone()).unwrap();
    assert_eq!(
        y,
        expect.y[..5].to_vec(),
        "decoded measurements of seq {seq}"
    );
    let xh: Vec<f64> = serde_json::from_value(first["x_hat"].clone()).unwrap();
    assert_eq!(xh, expect.x_hat[..8].to_vec());
    let sched: Vec<f64> = serde_json::from_value(first["sched"].clone()).unwrap();
    assert_eq!(sched, vec![0.1, 0.2]);
    assert_eq!(first["payload_conf"], 0.9);
    assert_eq!(first["compute_ns"], expect.compute_ns);
}
