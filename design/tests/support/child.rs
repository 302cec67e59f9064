//! Runs a binary under test in a child with its address space bounded (`RLIMIT_AS`) and a hang
//! guard, and reports how it ended and its peak memory: an unbounded read or allocation fails
//! the test instead of the machine, and a hang fails it after [`HANG_GUARD`] (failure
//! detection, not a speed assertion). Included with `#[path]` by the `bounded_inputs` tests of
//! `design` and `rtd` (RELIABILITY.md, "Bounded inputs").
#![allow(dead_code)]

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Address-space limit of the child: far above what a refused input needs, far below what
/// reading `/dev/zero` or allocating 10⁹ samples would take.
pub const AS_LIMIT: u64 = 2 << 30;
/// A child still running after this long is taken to hang.
pub const HANG_GUARD: Duration = Duration::from_secs(20);
/// Most bytes of the child's stderr kept (a 105 MB error is cut here, and seen to be long).
pub const KEEP: u64 = 1 << 20;

/// How the child ended.
#[derive(Debug)]
pub struct Outcome {
    /// Exit code; None when killed by a signal.
    pub code: Option<i32>,
    /// The signal that ended it (SIGABRT for an allocation failure, SIGSEGV, …).
    pub signal: Option<i32>,
    pub stderr: String,
    /// Total bytes the child wrote to stderr (kept: at most [`KEEP`]).
    pub stderr_len: u64,
    /// Peak resident memory, KiB (`ru_maxrss`).
    pub max_rss_kib: i64,
}

impl Outcome {
    /// Ended by `exit(code)` with a message and no panic.
    pub fn assert_refused(&self, code: i32, what: &str) {
        assert_eq!(
            (self.code, self.signal),
            (Some(code), None),
            "{what}: expected exit {code}; stderr: {}",
            self.stderr
        );
        assert!(
            !self.stderr.contains("panicked"),
            "{what}: panicked: {}",
            self.stderr
        );
    }
}

fn drain(mut r: impl Read + Send + 'static) -> std::thread::JoinHandle<(String, u64)> {
    std::thread::spawn(move || {
        let mut kept = Vec::new();
        let _ = (&mut r).take(KEEP).read_to_end(&mut kept);
        let rest = std::io::copy(&mut r, &mut std::io::sink()).unwrap_or(0);
        let n = kept.len() as u64 + rest;
        (String::from_utf8_lossy(&kept).into_owned(), n)
    })
}

/// Run `cmd` bounded (see the module doc).
// The child is reaped by `wait4` (for its rusage), which clippy does not see.
#[allow(clippy::zombie_processes)]
pub fn run(mut cmd: Command) -> Outcome {
    cmd.stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let lim = libc::rlimit {
                rlim_cur: AS_LIMIT as libc::rlim_t,
                rlim_max: AS_LIMIT as libc::rlim_t,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let mut child = cmd.spawn().expect("spawn the binary under test");
    let err = drain(child.stderr.take().unwrap());
    let pid = child.id() as libc::pid_t;
    let start = Instant::now();
    let mut status = 0;
    // SAFETY: a zeroed rusage is a valid out-parameter.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        // SAFETY: pid is our child; status and ru are valid out-parameters.
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut ru) };
        if r == pid {
            break;
        }
        assert!(r == 0, "wait4: {}", std::io::Error::last_os_error());
        if start.elapsed() > HANG_GUARD {
            // SAFETY: pid is our child, not yet reaped.
            unsafe { libc::kill(pid, libc::SIGKILL) };
            let _ = child.wait();
            panic!(
                "the child hung: still running after {:?}: {:?}",
                HANG_GUARD, cmd
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let (stderr, stderr_len) = err.join().unwrap();
    let (code, signal) = if libc::WIFEXITED(status) {
        (Some(libc::WEXITSTATUS(status)), None)
    } else {
        (None, Some(libc::WTERMSIG(status)))
    };
    Outcome {
        code,
        signal,
        stderr,
        stderr_len,
        max_rss_kib: ru.ru_maxrss,
    }
}

/// A temporary directory of its own for this test binary.
pub fn tmp(tag: &str, name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("bounded-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// A FIFO at `path` (no writer ever opens it: a blocking open would wait forever).
pub fn fifo(path: &std::path::Path) {
    let _ = std::fs::remove_file(path);
    let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
}

/// A sparse file of `len` bytes starting with `head` (no disk space for the rest).
pub fn sparse(path: &std::path::Path, head: &[u8], len: u64) {
    std::fs::write(path, head).unwrap();
    std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .unwrap()
        .set_len(len)
        .unwrap();
}

/// The secret line of a shadow-like file, which no error may print.
pub const SECRET: &str = "root:$6$S3cr3tHashN0tToBePrinted$abcdef:19000:0:99999:7:::";
