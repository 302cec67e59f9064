//! A live scope of a running daemon: a decimating iceoryx2 subscriber in an ordinary thread
//! ([`reader`]) that keeps min/max envelopes of the tip, joint, strain, input and reference
//! signals in buckets of `bucket_s` ([`envelope`]) for the last `window_s`, the loop's
//! wake-up latency histogram, the state and the events ([`store`]). It never blocks the
//! daemon: its subscribers have safe overflow (a full queue drops the oldest sample, which
//! the scope counts as lost), and it takes one of the `telemetry` service's 8 subscriber
//! slots, never one of `rtd-log`'s.
//!
//! ```no_run
//! # fn main() -> Result<(), rtd::scope::ScopeError> {
//! let scope = rtd::scope::Scope::attach("rig1dof-horizontal", Default::default())?;
//! let mut cursor = 0;
//! loop {
//!     let f = scope.frame_since(cursor);
//!     cursor = f.cursor; // draw f.buckets, f.events, f.latency_us …
//!     std::thread::sleep(std::time::Duration::from_millis(100));
//! }
//! # }
//! ```

pub mod envelope;
pub mod reader;
pub mod store;
pub mod traces;

pub use envelope::Bucket;
pub use store::{HistBin, ScopeEvent, ScopeFrame};
pub use traces::TraceMeta;

use crate::telemetry::TelemetryError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::thread::JoinHandle;
use std::time::Duration;

/// The state of a frame before the first sample.
pub const ABSENT: &str = crate::client::ABSENT;

/// How the scope decimates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScopeOptions {
    /// Length of a min/max bucket, s (default 0.01: 10 samples at 1 kHz).
    pub bucket_s: f64,
    /// How much history is kept, s (default 10).
    pub window_s: f64,
}

impl Default for ScopeOptions {
    fn default() -> Self {
        ScopeOptions {
            bucket_s: 0.01,
            window_s: 10.0,
        }
    }
}

/// Most buckets a scope keeps (window / bucket).
pub const MAX_BUCKETS: f64 = 1e6;

impl ScopeOptions {
    fn check(&self) -> Result<(u64, usize), ScopeError> {
        let bad = |field, what: String| Err(ScopeError::Options { field, what });
        if !(self.bucket_s.is_finite() && (1e-6..=10.0).contains(&self.bucket_s)) {
            return bad("bucket_s", format!("{} s not in [1e-6, 10]", self.bucket_s));
        }
        let n = self.window_s / self.bucket_s;
        if !(self.window_s.is_finite() && (1.0..=MAX_BUCKETS).contains(&n)) {
            return bad(
                "window_s",
                format!(
                    "{} s is {n} buckets of {} s: 1 to {MAX_BUCKETS:e}",
                    self.window_s, self.bucket_s
                ),
            );
        }
        Ok(((self.bucket_s * 1e9).round() as u64, n.ceil() as usize))
    }
}

/// Why a scope could not attach.
#[derive(Debug, thiserror::Error)]
pub enum ScopeError {
    #[error("scope option {field}: {what}")]
    Options { field: &'static str, what: String },
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
    #[error("the scope's thread: {0}")]
    Thread(String),
}

/// An attached scope; its thread ends when it is dropped.
pub struct Scope {
    store: Arc<Mutex<Store>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

use store::Store;

impl Scope {
    /// Starts the scope's thread for `rig` (the name its services are published under). The
    /// daemon need not run yet: the scope connects when its services appear, and again to the
    /// next daemon after one ends.
    pub fn attach(rig: &str, opts: ScopeOptions) -> Result<Scope, ScopeError> {
        crate::telemetry::services::check_rig_name(rig)?;
        let (bucket_ns, max_buckets) = opts.check()?;
        let store = Arc::new(Mutex::new(Store::new(rig, max_buckets)));
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = mpsc::channel();
        let (s, st, r) = (store.clone(), stop.clone(), rig.to_string());
        let thread = std::thread::Builder::new()
            .name("scope".into())
            .spawn(move || {
                // iceoryx2's node belongs to the thread that uses it.
                let mut reader = match reader::Reader::new(&r, bucket_ns, s) {
                    Ok(reader) => {
                        let _ = ready_tx.send(Ok(()));
                        reader
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                reader.run(&st);
            })
            .map_err(|e| ScopeError::Thread(e.to_string()))?;
        match ready_rx.recv_timeout(Duration::from_secs(10)) {
            Ok(Ok(())) => Ok(Scope {
                store,
                stop,
                thread: Some(thread),
            }),
            Ok(Err(e)) => Err(e.into()),
            Err(e) => Err(ScopeError::Thread(format!("did not start: {e}"))),
        }
    }

    /// Everything newer than `cursor` (0 = all kept); the frame's own `cursor` is what to ask
    /// next time.
    pub fn frame_since(&self, cursor: u64) -> ScopeFrame {
        self.store
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .frame_since(cursor)
    }
}

impl Drop for Scope {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_out_of_range_are_named() {
        let bad = [
            (
                ScopeOptions {
                    bucket_s: 0.0,
                    window_s: 1.0,
                },
                "bucket_s",
            ),
            (
                ScopeOptions {
                    bucket_s: f64::NAN,
                    window_s: 1.0,
                },
                "bucket_s",
            ),
            (
                ScopeOptions {
                    bucket_s: 0.01,
                    window_s: 0.001,
                },
                "window_s",
            ),
            (
                ScopeOptions {
                    bucket_s: 1e-6,
                    window_s: 10.0,
                },
                "window_s",
            ),
            (
                ScopeOptions {
                    bucket_s: 0.01,
                    window_s: f64::INFINITY,
                },
                "window_s",
            ),
        ];
        for (o, field) in bad {
            let e = o.check().unwrap_err();
            assert!(
                matches!(e, ScopeError::Options { field: f, .. } if f == field),
                "{o:?}: {e}"
            );
        }
        assert_eq!(ScopeOptions::default().check().unwrap(), (10_000_000, 1000));
    }
}
#[cfg(test)]
mod send_checks {
    fn send_sync<T: Send + Sync>() {}
    fn send<T: Send>() {}

    #[test]
    fn a_scope_is_shared_across_threads_and_a_client_moved_to_one() {
        send_sync::<super::Scope>();
        send::<crate::client::Client>();
    }
}
