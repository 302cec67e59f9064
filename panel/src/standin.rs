//! Stand-in for `rtd::client` and `rtd::scope` with the agreed signatures, until they land.
#![allow(dead_code)]

pub mod client {
    use std::time::Duration;

    pub enum CtlCommand {
        Start,
        Stop,
        Reference(Vec<f64>),
        PayloadOverride(f64),
        PayloadRelease,
    }
    #[derive(Debug, Clone, serde::Serialize)]
    pub struct Answer {
        pub command: String,
        pub command_id: u32,
        pub accepted: bool,
        pub reason: String,
        pub state: String,
    }
    #[derive(Debug, Clone, serde::Serialize)]
    pub struct Status {
        pub rig: String,
        pub running: bool,
        pub state: String,
        pub latched: Option<String>,
        pub last_seq: Option<u64>,
        pub payload_kg: Option<f64>,
    }
    #[derive(Debug, thiserror::Error)]
    pub enum ClientError {
        #[error("no daemon for rig {0}")]
        NoDaemon(String),
    }
    pub struct Client;
    impl Client {
        pub fn connect(rig: &str) -> Result<Client, ClientError> {
            Err(ClientError::NoDaemon(rig.into()))
        }
        pub fn send(&mut self, _cmd: CtlCommand, _t: Duration) -> Result<Answer, ClientError> {
            Err(ClientError::NoDaemon(String::new()))
        }
        pub fn status(&mut self, _t: Duration) -> Result<Status, ClientError> {
            Err(ClientError::NoDaemon(String::new()))
        }
    }
}

pub mod scope {
    pub struct ScopeOptions {
        pub bucket_s: f64,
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
    #[derive(Debug, Clone, serde::Serialize)]
    pub struct TraceMeta {
        pub name: String,
        pub unit: String,
        pub group: String,
    }
    #[derive(Debug, Clone, serde::Serialize)]
    pub struct Bucket {
        pub t: f64,
        pub n: u32,
        pub min: Vec<f64>,
        pub max: Vec<f64>,
    }
    #[derive(Debug, Clone, serde::Serialize)]
    pub struct HistBin {
        pub lo: f64,
        pub hi: f64,
        pub count: u64,
    }
    #[derive(Debug, Clone, serde::Serialize)]
    pub struct ScopeEvent {
        pub t: f64,
        pub kind: String,
        pub text: String,
    }
    #[derive(Debug, Clone, serde::Serialize)]
    pub struct ScopeFrame {
        pub cursor: u64,
        pub rig: String,
        pub state: String,
        pub signals: Vec<TraceMeta>,
        pub buckets: Vec<Bucket>,
        pub latency_us: Vec<HistBin>,
        pub events: Vec<ScopeEvent>,
        pub samples_seen: u64,
        pub samples_lost: u64,
    }
    #[derive(Debug, thiserror::Error)]
    pub enum ScopeError {
        #[error("no daemon for rig {0}")]
        NoDaemon(String),
    }
    pub struct Scope;
    impl Scope {
        pub fn attach(rig: &str, _opts: ScopeOptions) -> Result<Scope, ScopeError> {
            Err(ScopeError::NoDaemon(rig.into()))
        }
        pub fn frame_since(&self, _cursor: u64) -> ScopeFrame {
            unreachable!("the stand-in never attaches")
        }
    }
}
