//! What the panel works on: the config folder it offers, the folder it writes into (the rig with
//! overrides, the design file, ctl.bin, the runs), and the current selection.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The files of the current session (paths into the work folder or the config folder).
#[derive(Debug, Clone, Default)]
pub struct Selection {
    /// The rig file the model and the design use (a config file, or the work folder's copy with
    /// parameter overrides).
    pub rig: Option<PathBuf>,
    /// Model size for the analysis views: modes per link, or FEM elements.
    pub modes: Option<usize>,
    pub elements: Option<usize>,
    /// The design file last synthesised (the work folder's `design.toml`).
    pub design: Option<PathBuf>,
    /// Its controller.
    pub controller: Option<PathBuf>,
    /// Runs by name: `sim` (the last simulation), `exp` (an uploaded experiment).
    pub runs: BTreeMap<String, PathBuf>,
}

/// The panel's folders and selection, shared by the server's workers.
pub struct Workspace {
    pub configs: PathBuf,
    pub dir: PathBuf,
    /// The daemon's telemetry name the scope and the commands go to by default.
    pub daemon_rig: Option<String>,
    pub selection: Mutex<Selection>,
    pub scope: Mutex<Option<(String, crate::daemon::scope::Scope)>>,
}

impl Workspace {
    pub fn new(configs: &Path, dir: &Path, daemon_rig: Option<String>) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        Ok(Workspace {
            configs: configs.to_path_buf(),
            dir: dir.to_path_buf(),
            daemon_rig,
            selection: Mutex::new(Selection::default()),
            scope: Mutex::new(None),
        })
    }

    /// The selection as it is now (a copy: no lock held while a request computes).
    pub fn selection(&self) -> Selection {
        self.selection
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// Change the selection.
    pub fn update(&self, f: impl FnOnce(&mut Selection)) {
        f(&mut self.selection.lock().unwrap_or_else(|p| p.into_inner()));
    }

    /// A file of the work folder.
    pub fn file(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }
}
