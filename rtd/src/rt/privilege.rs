//! Least privilege, first thing at start: `rtd` never runs as root and keeps only
//! `CAP_SYS_NICE` (SCHED_FIFO on the loop thread, pinning) and `CAP_IPC_LOCK` (mlockall).
//!
//! [`drop_privileges`]:
//! 1. as root, refuses unless told which user to become (`--user NAME`: supplementary groups of
//!    NAME, then its gid and uid, with `PR_SET_KEEPCAPS` so the two capabilities survive) or
//!    `--allow-root` (tests and dry runs from a root shell: uid 0 stays, but every capability
//!    beyond the two is still dropped, so it cannot override file permissions);
//! 2. drops every other capability from the bounding set (where `CAP_SETPCAP` allows; under the
//!    systemd unit `CapabilityBoundingSet=` has done it already);
//! 3. sets permitted = effective = what it had of the two, inheritable = none, clears the
//!    ambient set (rtd executes nothing);
//! 4. sets `PR_SET_NO_NEW_PRIVS` (no exec can ever regain anything), and verifies the result.
//!
//! The capability calls are raw `capget`/`capset` syscalls through `libc` (the kernel ABI,
//! version 3: two 32-bit words per set), not a crate: five calls do not justify a dependency.

use std::fmt;

/// `CAP_IPC_LOCK`: mlockall beyond RLIMIT_MEMLOCK.
pub const CAP_IPC_LOCK: u32 = 14;
/// `CAP_SYS_NICE`: SCHED_FIFO beyond RLIMIT_RTPRIO, CPU affinity.
pub const CAP_SYS_NICE: u32 = 23;
/// `CAP_SETPCAP`: needed to drop from the bounding set.
pub const CAP_SETPCAP: u32 = 8;
/// The capabilities rtd keeps, as a mask.
pub const KEEP: u64 = (1 << CAP_IPC_LOCK) | (1 << CAP_SYS_NICE);

const CAP_VERSION_3: u32 = 0x2008_0522;

/// Who rtd should be.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PrivilegeOptions {
    /// Become this user (needs root to switch; when already this user, only checked).
    pub user: Option<String>,
    /// Stay uid 0 when started as root (tests, dry runs); capabilities are still dropped.
    pub allow_root: bool,
}

/// Why the privileges could not be brought down to what rtd needs.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PrivilegeError {
    #[error(
        "rtd refuses to run as root: pass --user NAME (the daemon's own user, e.g. flexarm) to \
         switch to it keeping only CAP_SYS_NICE and CAP_IPC_LOCK, or run it as that user (the \
         systemd unit does); --allow-root is for tests and dry runs only"
    )]
    Root,
    #[error("--user {0}: no such user")]
    NoSuchUser(String),
    #[error("--user {user}: switching user needs root, and this process is uid {uid}")]
    NotRoot { user: String, uid: u32 },
    #[error("{what} failed: {}", std::io::Error::from_raw_os_error(*errno))]
    Syscall { what: &'static str, errno: i32 },
    #[error("capabilities beyond CAP_SYS_NICE and CAP_IPC_LOCK remain after the drop: {0:#x}")]
    Remaining(u64),
}

/// The three capability sets of this process (bit k = capability k).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CapSets {
    pub effective: u64,
    pub permitted: u64,
    pub inheritable: u64,
}

/// What [`drop_privileges`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PrivilegeReport {
    pub uid: u32,
    pub gid: u32,
    /// The user switched to, if any.
    pub switched_to: Option<String>,
    pub before: CapSets,
    pub after: CapSets,
    /// Capabilities removed from the bounding set (0 when it could not be touched).
    pub bounding_dropped: u64,
    /// What is left in the bounding set.
    pub bounding: u64,
}

impl fmt::Display for PrivilegeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "uid {} gid {}{}; capabilities {} (had {:#x}); bounding set {:#x}; no_new_privs",
            self.uid,
            self.gid,
            self.switched_to
                .as_ref()
                .map_or(String::new(), |u| format!(" (switched to {u})")),
            names(self.after.permitted),
            self.before.permitted,
            self.bounding,
        )
    }
}

/// "CAP_SYS_NICE, CAP_IPC_LOCK" for the kept bits of `mask` ("none" when empty); other bits in
/// hex.
pub fn names(mask: u64) -> String {
    let mut v = Vec::new();
    if mask & (1 << CAP_SYS_NICE) != 0 {
        v.push("CAP_SYS_NICE".to_string());
    }
    if mask & (1 << CAP_IPC_LOCK) != 0 {
        v.push("CAP_IPC_LOCK".to_string());
    }
    let other = mask & !KEEP;
    if other != 0 {
        v.push(format!("others {other:#x}"));
    }
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

#[repr(C)]
struct CapHeader {
    version: u32,
    pid: i32,
}

#[repr(C)]
#[derive(Clone, Copy, Default)]
struct CapData {
    effective: u32,
    permitted: u32,
    inheritable: u32,
}

fn errno() -> i32 {
    super::last_errno()
}

fn sys(what: &'static str, rc: libc::c_long) -> Result<(), PrivilegeError> {
    if rc < 0 {
        Err(PrivilegeError::Syscall {
            what,
            errno: errno(),
        })
    } else {
        Ok(())
    }
}

/// This process's capability sets.
pub fn capabilities() -> Result<CapSets, PrivilegeError> {
    let mut h = CapHeader {
        version: CAP_VERSION_3,
        pid: 0,
    };
    let mut d = [CapData::default(); 2];
    // SAFETY: header and a two-element data array of the v3 ABI, both owned here.
    let rc = unsafe { libc::syscall(libc::SYS_capget, &mut h, d.as_mut_ptr()) };
    sys("capget", rc)?;
    let join = |f: fn(&CapData) -> u32| u64::from(f(&d[0])) | (u64::from(f(&d[1])) << 32);
    Ok(CapSets {
        effective: join(|c| c.effective),
        permitted: join(|c| c.permitted),
        inheritable: join(|c| c.inheritable),
    })
}

fn set_capabilities(c: CapSets) -> Result<(), PrivilegeError> {
    let mut h = CapHeader {
        version: CAP_VERSION_3,
        pid: 0,
    };
    let split = |m: u64| [m as u32, (m >> 32) as u32];
    let (e, p, i) = (split(c.effective), split(c.permitted), split(c.inheritable));
    let d = [
        CapData {
            effective: e[0],
            permitted: p[0],
            inheritable: i[0],
        },
        CapData {
            effective: e[1],
            permitted: p[1],
            inheritable: i[1],
        },
    ];
    // SAFETY: as in `capabilities`; the kernel only reads `d`.
    let rc = unsafe { libc::syscall(libc::SYS_capset, &mut h, d.as_ptr()) };
    sys("capset", rc)
}

fn prctl(what: &'static str, op: libc::c_int, arg: libc::c_ulong) -> Result<i32, PrivilegeError> {
    // SAFETY: prctl with integer arguments only.
    let rc = unsafe { libc::prctl(op, arg, 0 as libc::c_ulong, 0 as libc::c_ulong, 0) };
    if rc < 0 {
        Err(PrivilegeError::Syscall {
            what,
            errno: errno(),
        })
    } else {
        Ok(rc)
    }
}

/// The highest capability number this kernel knows.
fn cap_last_cap() -> u32 {
    std::fs::read_to_string("/proc/sys/kernel/cap_last_cap")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(40)
        .min(63)
}

/// This process's bounding set.
pub fn bounding_set() -> u64 {
    (0..=cap_last_cap())
        .filter(|&c| prctl("PR_CAPBSET_READ", libc::PR_CAPBSET_READ, c.into()) == Ok(1))
        .fold(0, |m, c| m | (1 << c))
}

/// Whether `PR_SET_NO_NEW_PRIVS` is set.
pub fn no_new_privs() -> bool {
    prctl("PR_GET_NO_NEW_PRIVS", libc::PR_GET_NO_NEW_PRIVS, 0) == Ok(1)
}

fn switch_user(name: &str) -> Result<(u32, u32), PrivilegeError> {
    use nix::unistd::{User, initgroups, setresgid, setresuid};
    let user = User::from_name(name)
        .ok()
        .flatten()
        .ok_or_else(|| PrivilegeError::NoSuchUser(name.to_string()))?;
    let c_name =
        std::ffi::CString::new(name).map_err(|_| PrivilegeError::NoSuchUser(name.to_string()))?;
    let nix_err = |what| {
        move |e: nix::Error| PrivilegeError::Syscall {
            what,
            errno: e as i32,
        }
    };
    prctl("PR_SET_KEEPCAPS", libc::PR_SET_KEEPCAPS, 1)?;
    // The user's supplementary groups (e.g. the one owning /dev/comedi0), then gid, then uid.
    initgroups(&c_name, user.gid).map_err(nix_err("initgroups"))?;
    setresgid(user.gid, user.gid, user.gid).map_err(nix_err("setresgid"))?;
    setresuid(user.uid, user.uid, user.uid).map_err(nix_err("setresuid"))?;
    prctl("PR_SET_KEEPCAPS", libc::PR_SET_KEEPCAPS, 0)?;
    Ok((user.uid.as_raw(), user.gid.as_raw()))
}

/// Brings this process down to what rtd needs (see the module documentation). Call before
/// anything else; it affects every thread created afterwards.
pub fn drop_privileges(opts: &PrivilegeOptions) -> Result<PrivilegeReport, PrivilegeError> {
    let before = capabilities()?;
    // SAFETY: getuid/geteuid have no preconditions.
    let (uid, euid) = unsafe { (libc::getuid(), libc::geteuid()) };
    let mut switched_to = None;
    match (&opts.user, uid == 0 || euid == 0) {
        (Some(name), true) => {
            switch_user(name)?;
            switched_to = Some(name.clone());
        }
        (Some(name), false) => {
            let me = nix::unistd::User::from_name(name).ok().flatten();
            match me {
                Some(u) if u.uid.as_raw() == uid => {}
                Some(_) => {
                    return Err(PrivilegeError::NotRoot {
                        user: name.clone(),
                        uid,
                    });
                }
                None => return Err(PrivilegeError::NoSuchUser(name.clone())),
            }
        }
        (None, true) if !opts.allow_root => return Err(PrivilegeError::Root),
        (None, _) => {}
    }
    // After a user switch the effective set is empty: raise what is still permitted, so that
    // CAP_SETPCAP (if we had it) can trim the bounding set.
    let now = capabilities()?;
    set_capabilities(CapSets {
        effective: now.permitted,
        ..now
    })?;
    let mut bounding_dropped = 0;
    if now.permitted & (1 << CAP_SETPCAP) != 0 {
        for c in 0..=cap_last_cap() {
            if KEEP & (1 << c) == 0
                && prctl("PR_CAPBSET_READ", libc::PR_CAPBSET_READ, c.into())? == 1
            {
                prctl("PR_CAPBSET_DROP", libc::PR_CAPBSET_DROP, c.into())?;
                bounding_dropped |= 1 << c;
            }
        }
    }
    let keep = now.permitted & KEEP;
    set_capabilities(CapSets {
        effective: keep,
        permitted: keep,
        inheritable: 0,
    })?;
    // The ambient set needs PR_CAP_AMBIENT (Linux 4.3+); an older kernel has none to clear.
    match prctl(
        "PR_CAP_AMBIENT_CLEAR_ALL",
        libc::PR_CAP_AMBIENT,
        libc::PR_CAP_AMBIENT_CLEAR_ALL as libc::c_ulong,
    ) {
        Ok(_)
        | Err(PrivilegeError::Syscall {
            errno: libc::EINVAL,
            ..
        }) => {}
        Err(e) => return Err(e),
    }
    prctl("PR_SET_NO_NEW_PRIVS", libc::PR_SET_NO_NEW_PRIVS, 1)?;
    let after = capabilities()?;
    let extra = (after.permitted | after.effective | after.inheritable) & !KEEP;
    if extra != 0 {
        return Err(PrivilegeError::Remaining(extra));
    }
    // SAFETY: as above.
    let (uid, gid) = unsafe { (libc::getuid(), libc::getgid()) };
    Ok(PrivilegeReport {
        uid,
        gid,
        switched_to,
        before,
        after,
        bounding_dropped,
        bounding: bounding_set(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_list_the_kept_capabilities_and_flag_the_rest() {
        assert_eq!(names(KEEP), "CAP_SYS_NICE, CAP_IPC_LOCK");
        assert_eq!(names(0), "none");
        assert_eq!(names(1 << CAP_SETPCAP), "others 0x100");
        let m = PrivilegeError::Root.to_string();
        assert!(m.contains("--user") && m.contains("--allow-root"), "{m}");
    }

    #[test]
    fn capget_reads_what_the_kernel_reports_in_proc() {
        let c = capabilities().unwrap();
        let status = std::fs::read_to_string("/proc/self/status").unwrap();
        let hex = |name: &str| {
            let v = status
                .lines()
                .find_map(|l| l.strip_prefix(name))
                .unwrap()
                .trim();
            u64::from_str_radix(v, 16).unwrap()
        };
        assert_eq!(
            (c.effective, c.permitted, c.inheritable),
            (hex("CapEff:"), hex("CapPrm:"), hex("CapInh:"))
        );
        assert_eq!(bounding_set(), hex("CapBnd:"));
    }
}
