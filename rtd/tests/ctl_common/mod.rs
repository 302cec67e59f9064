//! What the `rtd ctl` and scope tests share: an `rtd --sim` of its own (unique service name,
//! state and lock directories in a scratch directory, all removed on drop, the child killed
//! if still running) and `rtd ctl` runs against it.
#![allow(dead_code)]

use crate::common::rig_file;
use crate::telemetry_common::RigGuard;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The 1DOF rig's holding controller of `common::bound_artifact` (u = −(x̂₀ + x̂₁), no
/// drive), scheduled over a payload axis of 0 to 0.2 kg so that payload overrides have a range.
pub fn artifact() -> ctl::Artifact {
    let b = ctl::testing::ArtifactBuilder::new(4, 1, 4, 1)
        .ts(1e-3)
        .integral(false)
        .axis(ctl::AxisVar::Payload, &[0.0, 0.2])
        .point(|_, p| {
            p.u0 = vec![0.0];
            p.k_c = ctl::Mat::from_rows(&[&[1.0, 1.0, 0.0, 0.0]]);
            p.k_est = ctl::Mat::scaled_identity(4, 0.5);
        });
    let mut l = b.default_limits();
    l.y_min = vec![-1e4; 4];
    l.y_max = vec![1e4; 4];
    let mut a = b.limits(l).build();
    ctl::testing::fit_to_rig(&mut a, &model::load_rig(&rig_file()).unwrap());
    ctl::testing::declare_true_rho(&mut a);
    a
}

/// A scratch directory removed on drop.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("rtd-ctl-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A child killed and reaped on drop.
pub struct Kill(pub Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// One `rtd --sim` and its directories. Field order is drop order: the daemon goes first,
/// then its services, then the files.
pub struct Daemon {
    pub child: Option<Kill>,
    pub rig: RigGuard,
    pub dir: Scratch,
    pub ctl: PathBuf,
}

impl Daemon {
    /// A scratch directory with `ctl.bin` ([`artifact`]), not yet started.
    pub fn new(tag: &str) -> Self {
        let dir = Scratch::new(tag);
        let ctl = dir.0.join("ctl.bin");
        ctl::save(&ctl, &artifact()).unwrap();
        Daemon {
            child: None,
            rig: RigGuard::new(tag),
            dir,
            ctl,
        }
    }

    pub fn state_dir(&self) -> PathBuf {
        self.dir.0.join("state")
    }

    pub fn lock_dir(&self) -> PathBuf {
        self.dir.0.join("lock")
    }

    /// `rtd --sim` of [`Self::ctl`] in real time at normal priority, under this daemon's
    /// service name and directories.
    pub fn command(&self, ctl: &Path, extra: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_rtd"));
        c.arg("--controller")
            .arg(ctl)
            .arg("--sim")
            .arg(rig_file())
            .args(["--allow-non-rt", "--overrun-consecutive", "0"])
            .args(["--overrun-per-second", "0", "--telemetry-name", &self.rig.0])
            .arg("--state-dir")
            .arg(self.state_dir())
            .arg("--lock-dir")
            .arg(self.lock_dir())
            .args(extra)
            .env("RUST_LOG", "warn");
        if nix::unistd::geteuid().is_root() {
            c.arg("--allow-root");
        }
        c
    }

    /// Starts it (stdout and stderr to files in the scratch directory).
    pub fn start(&mut self, extra: &[&str]) {
        let out = std::fs::File::create(self.dir.0.join("rtd.err")).unwrap();
        let child = self
            .command(&self.ctl.clone(), extra)
            .stdout(Stdio::null())
            .stderr(out)
            .spawn()
            .unwrap();
        self.child = Some(Kill(child));
    }

    /// What the daemon wrote on stderr so far.
    pub fn stderr(&self) -> String {
        std::fs::read_to_string(self.dir.0.join("rtd.err")).unwrap_or_default()
    }

    /// Waits for the daemon to end (bounded); its exit status.
    pub fn wait(&mut self, timeout: Duration) -> Option<i32> {
        let end = Instant::now() + timeout;
        let child = &mut self.child.as_mut()?.0;
        while Instant::now() < end {
            if let Some(s) = child.try_wait().unwrap() {
                return s.code();
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        None
    }

    /// `rtd ctl ARGS --rig <this> --json` with the daemon's directories.
    pub fn ctl_command(&self, args: &[&str]) -> Command {
        self.ctl_command_of(&self.rig.0, args)
    }

    /// [`Self::ctl_command`] for another rig name (the latch's is the controller's rig).
    pub fn ctl_command_of(&self, rig: &str, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_rtd"));
        c.arg("ctl")
            .args(args)
            .args(["--rig", rig, "--json"])
            .arg("--state-dir")
            .arg(self.state_dir())
            .arg("--lock-dir")
            .arg(self.lock_dir())
            .env("RUST_LOG", "warn");
        c
    }

    /// Runs `rtd ctl ARGS`: its exit status and its JSON answer (`Null` when it printed none).
    pub fn ctl(&self, args: &[&str]) -> (i32, serde_json::Value, String) {
        self.ctl_of(&self.rig.0, args)
    }

    /// [`Self::ctl`] for another rig name.
    pub fn ctl_of(&self, rig: &str, args: &[&str]) -> (i32, serde_json::Value, String) {
        let out: Output = self.ctl_command_of(rig, args).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let v = serde_json::from_str(text.trim()).unwrap_or(serde_json::Value::Null);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        (out.status.code().unwrap_or(-1), v, format!("{text}{err}"))
    }

    /// Waits (10 s at most) until `rtd ctl status` sees the daemon in `state`.
    pub fn wait_state(&self, state: &str) -> serde_json::Value {
        let end = Instant::now() + Duration::from_secs(10);
        loop {
            let (code, v, text) = self.ctl(&["status", "--timeout", "0.5"]);
            if code == 0 && v["state"] == state {
                return v;
            }
            assert!(
                Instant::now() < end,
                "never {state}: {text}\nrtd: {}",
                self.stderr()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}
