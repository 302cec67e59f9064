//! Shared helpers of the telemetry and rtd-log tests: unique rig names and a guard that removes
//! the rig's iceoryx2 services even when the test fails.
#![allow(dead_code)]

use iceoryx2::prelude::*;
use rtd::telemetry::{CommandLimits, Sample, TelemetryConfig, services};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

static COUNTER: AtomicU32 = AtomicU32::new(0);

/// A rig name no other test (in this or another process) uses, e.g. `t1234-3-pubsub`.
pub fn unique_rig(tag: &str) -> String {
    format!(
        "t{}-{}-{tag}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

/// Removes the rig's services on drop. Declare it before anything that holds a port, so it
/// drops last.
pub struct RigGuard(pub String);

impl RigGuard {
    pub fn new(tag: &str) -> Self {
        RigGuard(unique_rig(tag))
    }
}

impl Drop for RigGuard {
    fn drop(&mut self) {
        // SAFETY: the rig name is unique to this test, whose ports are all dropped by now.
        let _ = unsafe { services::force_remove_rig(&self.0) };
    }
}

pub fn limits() -> CommandLimits {
    CommandLimits {
        n_j: 2,
        joint_min: [-1.5, -2.0],
        joint_max: [1.5, 2.0],
        payload_min: 0.0,
        payload_max: 0.5,
    }
}

pub fn config(rig: &str) -> TelemetryConfig {
    TelemetryConfig::new(rig, limits())
}

/// A sample whose contents are a function of `seq`, so a reader can check it decoded the right
/// bytes: y[i] = seq + i/10, u[i] = -seq - i, x_hat[i] = i·seq, …
pub fn sample(seq: u64) -> Sample {
    let k = seq as f64;
    let mut s = Sample::zeroed();
    s.seq = seq;
    s.t_ns = seq * 1_000_000;
    s.wakeup_latency_ns = (seq % 50) as i64 * 1000;
    s.compute_ns = 5000 + (seq % 7) as u32;
    s.state = 2;
    s.fault = (seq % 3) as u32;
    s.n_y = 5;
    s.n_u = 2;
    s.n_x = 8;
    s.n_j = 2;
    s.n_s = 2;
    for i in 0..5 {
        s.y[i] = k + i as f64 / 10.0;
    }
    s.u = [-k, -k - 1.0, 0.0, 0.0];
    for i in 0..8 {
        s.x_hat[i] = i as f64 * k;
    }
    s.reference = [0.5, -0.25];
    s.y_c = [k * 1e-3, -k * 1e-3, 1.0, 2.0];
    s.sched = [0.1, 0.2, 0.0];
    s.payload_est = 0.1;
    s.payload_conf = 0.9;
    s
}

/// Polls `f` every ms until it is true or `timeout` passes; returns whether it became true.
pub fn wait_until(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    f()
}

/// Whether a dead node (its process gone, its resources left behind) of this name exists.
pub fn dead_node_named(name: &str) -> bool {
    let mut found = false;
    Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Dead(v) = &state {
            use iceoryx2::node::NodeView;
            found |= v
                .details()
                .as_ref()
                .is_some_and(|d| d.name().as_str() == name);
        }
        CallbackProgression::Continue
    })
    .unwrap();
    found
}

/// Removes the files `rtd-log -o csv` may have written: `csv` and its events, and the
/// numbered runs after it (`x.1.csv`, …) up to the first missing one.
pub fn remove_run_files(csv: &std::path::Path) {
    for k in 0..1000 {
        let (c, e) = rtd::telemetry::logger::runfiles::names(csv, k);
        let found = std::fs::remove_file(&c).is_ok() | std::fs::remove_file(&e).is_ok();
        if !found && k > 0 {
            break;
        }
    }
}
