//! One owner per device and per rig: exclusive, non-blocking `flock`s on lock
//! files in a lock directory, taken after the controller is loaded and before the backend is
//! opened, so that a second `rtd` is refused before it touches the hardware.
//!
//! Two locks, because either alone leaves a hole: the device lock stops two daemons driving
//! one card under different rig names, the rig lock stops two daemons publishing (and keeping
//! a latch, [`super::latch`]) under one rig name on different plants (`--sim` included).
//!
//! Lock files, not the device node: opening a Comedi node runs the driver's open, which is
//! already "touching the hardware"; a lock file is keyed by the device's canonical path
//! (symlinks such as `/dev/comedi_card` → `/dev/comedi0` resolve to one key; a path that does
//! not exist, as under the test double, is taken as given). Every daemon on a machine must use
//! the same lock directory, the default [`DEFAULT_LOCK_DIR`]; `--lock-dir` is for tests.
//!
//! The files are never deleted (deleting a flocked file lets a newcomer lock a fresh inode
//! beside the holder). `flock` is released when the file is closed, including by process death
//! (SIGKILL), so a crash never leaves a stale lock. The holder writes its pid into the file, so
//! a refused daemon can name it.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::fd::AsRawFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

/// The lock directory every `rtd` on a machine shares (`rtd.service` creates it:
/// `RuntimeDirectory=lock/flexarm`).
pub const DEFAULT_LOCK_DIR: &str = "/run/lock/flexarm";

/// What a lock is about.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Owned {
    Rig(String),
    Device(PathBuf),
}

impl std::fmt::Display for Owned {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Owned::Rig(r) => write!(f, "rig {r:?}"),
            Owned::Device(d) => write!(f, "device {}", d.display()),
        }
    }
}

/// Why a lock was not taken.
#[derive(Debug, thiserror::Error)]
pub enum OwnerError {
    /// Another process holds it.
    #[error(
        "{what} is owned by another rtd ({holder}; lock {}): refused before opening the backend. Stop that daemon first",
        path.display()
    )]
    Busy {
        what: Owned,
        holder: String,
        path: PathBuf,
    },
    /// The lock directory or file cannot be created or opened: refused too, since a daemon that
    /// cannot lock cannot know it is alone.
    #[error(
        "cannot lock {what} in {}: {source} (every rtd on this machine shares {DEFAULT_LOCK_DIR}; --lock-dir DIR for a private test run)",
        dir.display()
    )]
    Io {
        what: Owned,
        dir: PathBuf,
        source: std::io::Error,
    },
}

/// Held locks; dropping it (or the process ending) releases them.
#[derive(Debug)]
pub struct Claim {
    locks: Vec<(Owned, File)>,
}

impl Claim {
    /// What this claim holds, in the order taken.
    pub fn owned(&self) -> impl Iterator<Item = &Owned> {
        self.locks.iter().map(|(o, _)| o)
    }
}

/// Takes the rig's lock, then the device's (`None` for `--sim`), without waiting.
pub fn claim(lock_dir: &Path, rig: &str, device: Option<&Path>) -> Result<Claim, OwnerError> {
    let mut what = vec![Owned::Rig(rig.to_string())];
    if let Some(d) = device {
        what.push(Owned::Device(device_key(d)));
    }
    let mut locks = Vec::with_capacity(what.len());
    for w in what {
        let f = lock_one(lock_dir, &w)?;
        locks.push((w, f));
    }
    Ok(Claim { locks })
}

/// The device as the lock knows it: its canonical path if it exists, else the path as given
/// (made absolute).
pub fn device_key(dev: &Path) -> PathBuf {
    std::fs::canonicalize(dev).unwrap_or_else(|_| std::path::absolute(dev).unwrap_or(dev.into()))
}

/// The lock file of `what` in `dir`: `rig-<name>.lock` or `device-<path>.lock`, with every
/// byte outside `[A-Za-z0-9._-]` written `%XX` (a path's `/`, a name's spaces).
pub fn lock_path(dir: &Path, what: &Owned) -> PathBuf {
    let (prefix, key) = match what {
        Owned::Rig(r) => ("rig", escape(r.as_bytes())),
        Owned::Device(d) => ("device", escape(d.as_os_str().as_encoded_bytes())),
    };
    dir.join(format!("{prefix}-{key}.lock"))
}

/// A name that is safe as one path component.
pub(crate) fn escape(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len());
    for &b in bytes {
        if b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-') {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    if s.starts_with('.') {
        s.replace_range(0..1, "%2E");
    }
    s
}

fn lock_one(dir: &Path, what: &Owned) -> Result<File, OwnerError> {
    let io = |source| OwnerError::Io {
        what: what.clone(),
        dir: dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let path = lock_path(dir, what);
    let mut file = open_lock_file(&path).map_err(io)?;
    // SAFETY: flock on a file descriptor this function owns; no memory is involved.
    if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
        let e = std::io::Error::last_os_error();
        if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
            return Err(OwnerError::Busy {
                what: what.clone(),
                holder: holder(&mut file),
                path,
            });
        }
        return Err(io(e));
    }
    // Ours: say who holds it (best effort: a file another user created opens read-only).
    let _ = file
        .set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| writeln!(file, "pid {}", std::process::id()));
    Ok(file)
}

/// Opens (creating if need be) a lock file; read-only when another user's file cannot be
/// opened for writing (flock needs no write access).
fn open_lock_file(path: &Path) -> std::io::Result<File> {
    let rw = || {
        OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(libc::O_CLOEXEC | libc::O_NOFOLLOW)
            .open(path)
    };
    match rw() {
        Ok(f) => Ok(f),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            match OpenOptions::new()
                .read(true)
                .write(true)
                .create_new(true)
                .mode(0o644)
                .custom_flags(libc::O_CLOEXEC)
                .open(path)
            {
                // Another daemon created it meanwhile: open that one.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => rw(),
                r => r,
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied => OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_CLOEXEC | libc::O_NOFOLLOW)
            .open(path),
        Err(e) => Err(e),
    }
}

/// Who holds a lock, from what the holder wrote (a line, bounded).
fn holder(file: &mut File) -> String {
    let mut buf = [0u8; 64];
    let n = file
        .rewind()
        .and_then(|()| file.read(&mut buf))
        .unwrap_or(0);
    let text = String::from_utf8_lossy(&buf[..n]);
    let line = text.lines().next().unwrap_or("").trim();
    match line.strip_prefix("pid ") {
        Some(pid) if !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()) => {
            format!("pid {pid}")
        }
        _ => "pid unknown".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rtd-owner-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_second_claim_on_the_rig_or_the_device_is_refused_naming_the_holder() {
        let dir = tmp("second");
        let dev = Path::new("/dev/comedi-owner-test");
        let first = claim(&dir, "rig a", Some(dev)).unwrap();
        assert_eq!(first.owned().count(), 2);
        // Same rig on another device: the rig lock.
        match claim(&dir, "rig a", None) {
            Err(OwnerError::Busy { what, holder, path }) => {
                assert_eq!(what, Owned::Rig("rig a".into()));
                assert_eq!(holder, format!("pid {}", std::process::id()));
                assert_eq!(path, dir.join("rig-rig%20a.lock"));
            }
            other => panic!("{other:?}"),
        }
        // Another rig on the same device: the device lock.
        let e = claim(&dir, "rig b", Some(dev)).unwrap_err();
        assert!(
            e.to_string()
                .contains("device /dev/comedi-owner-test is owned by another rtd"),
            "{e}"
        );
        // The refused claim of "rig b" released the rig lock it had taken.
        drop(first);
        let again = claim(&dir, "rig b", Some(dev)).unwrap();
        drop(again);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn lock_names_are_one_path_component() {
        let d = Path::new("/l");
        assert_eq!(
            lock_path(d, &Owned::Device("/dev/comedi0".into())),
            d.join("device-%2Fdev%2Fcomedi0.lock")
        );
        assert_eq!(
            lock_path(d, &Owned::Rig("../x".into())),
            d.join("rig-%2E.%2Fx.lock")
        );
        assert_eq!(
            lock_path(d, &Owned::Rig("rig1dof-horizontal".into())),
            d.join("rig-rig1dof-horizontal.lock")
        );
    }

    #[test]
    fn an_unusable_lock_dir_refuses() {
        let e = claim(Path::new("/proc/rtd-no-such-dir"), "r", None).unwrap_err();
        assert!(matches!(e, OwnerError::Io { .. }), "{e}");
        assert!(e.to_string().contains("--lock-dir"), "{e}");
    }
}
