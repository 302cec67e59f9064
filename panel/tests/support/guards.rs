//! What the panel's tests clean up on drop, also when they fail: a temporary folder, a running
//! panel server, a child process.
#![allow(dead_code)]

use panel::server::Running;
use std::net::SocketAddr;
use std::path::PathBuf;

/// A temporary folder of a unique name, removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        let d = std::env::temp_dir().join(flexarm_tests::unique_name(&format!("flexarm-{tag}")));
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A panel server, stopped on drop.
pub struct Server(pub Option<Running>);

impl Server {
    pub fn addr(&self) -> SocketAddr {
        self.0.as_ref().expect("running").addr
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(r) = self.0.take() {
            r.stop();
        }
    }
}

/// A child killed and reaped on drop.
pub struct Kill(pub std::process::Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}
