//! Where iceoryx2 keeps its service and node files (its "root path"), the same for the
//! daemon, `rtd-log` and every subscriber, and the check that nobody else can write there.
//!
//! Why: iceoryx2's default root is `/tmp/iceoryx2`. Whoever creates that first owns it; another
//! user who pre-creates it world-writable can delete or replace the daemon's service files.
//! So the root comes from `FLEXARM_IOX2_ROOT` (the units set `/run/flexarm/iceoryx2`, in
//! the daemon's own `RuntimeDirectory=`), else iceoryx2's own configuration (`/tmp/iceoryx2`
//! unless an `iceoryx2.toml` says otherwise), and the daemon refuses a root it does not own
//! or that its group or anyone may write. Subscribers read the same variable
//! (`examples/subscriber.py` too). The shared memory itself lives in `/dev/shm`, created
//! owner-only by iceoryx2 whatever the root.

use super::TelemetryError;
use iceoryx2::prelude::*;
use std::os::unix::fs::{DirBuilderExt, MetadataExt};
use std::path::{Path as StdPath, PathBuf};
use std::sync::OnceLock;

/// The variable naming the root directory.
pub const ENV: &str = "FLEXARM_IOX2_ROOT";

/// The root this process uses: `$FLEXARM_IOX2_ROOT` if set (non-empty), else iceoryx2's.
pub fn path() -> PathBuf {
    match std::env::var_os(ENV) {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => PathBuf::from(Config::global_config().global.root_path().to_string()),
    }
}

/// iceoryx2's configuration with the root of [`path`], made once per process. Every node,
/// listing and clean-up of flexarm goes through it.
pub fn config() -> Result<&'static Config, TelemetryError> {
    static CONFIG: OnceLock<Result<Config, TelemetryError>> = OnceLock::new();
    CONFIG
        .get_or_init(|| with_root(&path()))
        .as_ref()
        .map_err(Clone::clone)
}

/// iceoryx2's global configuration with `root` as its root path.
pub fn with_root(root: &StdPath) -> Result<Config, TelemetryError> {
    let err = |what: String| TelemetryError::Root {
        path: root.display().to_string(),
        what,
    };
    if !root.is_absolute() {
        return Err(err(format!("not an absolute path (from {ENV})")));
    }
    let mut text = root
        .to_str()
        .ok_or_else(|| err("not UTF-8".into()))?
        .to_string();
    if !text.ends_with('/') {
        text.push('/');
    }
    let p = Path::new(text.as_bytes()).map_err(|e| err(format!("{e:?}")))?;
    let mut cfg = Config::global_config().clone();
    cfg.global.set_root_path(&p);
    Ok(cfg)
}

/// A node builder on [`config`] (the caller sets name and signal handling).
pub fn node_builder() -> Result<NodeBuilder, TelemetryError> {
    Ok(NodeBuilder::new().config(config()?))
}

/// A subscriber's or client's node on [`config`] (`what` names it in the error): iceoryx2's
/// signal handling off, since the process handles its own signals.
pub fn client_node(what: &str) -> Result<Node<ipc::Service>, TelemetryError> {
    node_builder()?
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| TelemetryError::NodeCreate {
            name: what.into(),
            what: format!("{e:?}"),
        })
}

/// Creates the root of [`path`] (mode 0700) if it is missing, then refuses it unless it is a
/// directory (not a symbolic link) owned by this process's user that neither its group nor
/// anyone else may write. The daemon calls this before creating its services.
pub fn ensure_private() -> Result<PathBuf, TelemetryError> {
    let root = path();
    ensure_private_at(&root)?;
    Ok(root)
}

/// [`ensure_private`] for `root`.
pub fn ensure_private_at(root: &StdPath) -> Result<(), TelemetryError> {
    let err = |what: String| TelemetryError::Root {
        path: root.display().to_string(),
        what,
    };
    match std::fs::DirBuilder::new().mode(0o700).create(root) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(err(format!("cannot create it: {e}"))),
    }
    let m = std::fs::symlink_metadata(root).map_err(|e| err(e.to_string()))?;
    if m.file_type().is_symlink() {
        return Err(err(
            "a symbolic link: whoever owns its target decides where the service files go".into(),
        ));
    }
    if !m.is_dir() {
        return Err(err("not a directory".into()));
    }
    // SAFETY: geteuid has no preconditions.
    let uid = unsafe { libc::geteuid() };
    if m.uid() != uid {
        return Err(err(format!(
            "owned by uid {}, not by this user (uid {uid}): that user could remove or replace \
             the daemon's service files; remove it, or point {ENV} at a directory of this user",
            m.uid()
        )));
    }
    let mode = m.mode() & 0o7777;
    if mode & 0o022 != 0 {
        return Err(err(format!(
            "mode {mode:04o}: {} may write it and so remove or replace the daemon's service \
             files; chmod go-w it (iceoryx2 creates it 0750), or point {ENV} elsewhere",
            if mode & 0o002 != 0 {
                "anyone"
            } else {
                "its group"
            }
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("iox2-root-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_missing_root_is_created_private_and_a_writable_one_refused() {
        let d = scratch("check");
        ensure_private_at(&d).unwrap();
        let m = std::fs::metadata(&d).unwrap();
        assert_eq!(m.mode() & 0o777, 0o700);
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o777)).unwrap();
        let e = ensure_private_at(&d).unwrap_err().to_string();
        assert!(e.contains("mode 0777: anyone may write it"), "{e}");
        assert!(e.contains(&d.display().to_string()), "{e}");
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o770)).unwrap();
        let e = ensure_private_at(&d).unwrap_err().to_string();
        assert!(e.contains("its group may write it"), "{e}");
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o750)).unwrap();
        ensure_private_at(&d).unwrap();
        let link = scratch("link");
        std::os::unix::fs::symlink(&d, &link).unwrap();
        let e = ensure_private_at(&link).unwrap_err().to_string();
        assert!(e.contains("symbolic link"), "{e}");
        let _ = std::fs::remove_file(&link);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn the_root_ends_up_in_the_config() {
        let c = with_root(StdPath::new("/run/flexarm/iceoryx2")).unwrap();
        assert_eq!(c.global.root_path().to_string(), "/run/flexarm/iceoryx2/");
        assert!(with_root(StdPath::new("relative/dir")).is_err());
    }
}
