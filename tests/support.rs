//! Helpers shared by the integration tests: paths into the repository and controllers designed
//! once per test binary.

use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// `configs/<name>`.
pub fn config(name: &str) -> PathBuf {
    root().join("configs").join(name)
}

/// Designs the controller of `rig` with `design_file` through the design tool's library.
pub fn synthesise(rig: &str, design_file: &str) -> ctl::Artifact {
    let design = design::synth::Design::load(&config(design_file)).expect("design file");
    design::synth::synth_rig(&config(rig), &design)
        .expect("synthesis")
        .artifact
}

/// A built binary of the workspace (`rtd`, `rtd-log`, `design`), next to this test's deps folder.
/// `cargo test --workspace` and `cargo nextest run --workspace` build them before the tests.
pub fn workspace_bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target profile folder");
    let bin = dir.join(name);
    assert!(
        bin.exists(),
        "{} is not built: run the tests with --workspace",
        bin.display()
    );
    bin
}

/// Designs `rig` with `design_file`, every schedule axis thinned to at most `max_points`
/// points (ends kept) so that tests stay fast in the dev profile.
pub fn synthesise_coarse(rig: &str, design_file: &str, max_points: usize) -> ctl::Artifact {
    synthesise_coarse_edited(rig, design_file, max_points, &[])
}

/// [`synthesise_coarse`] with text `edits` (from, to) applied to the design file first, e.g.
/// `("q_p = 400.0", "q_p = 4000.0")` for a weight sweep; each `from` must occur in the file.
pub fn synthesise_coarse_edited(
    rig: &str,
    design_file: &str,
    max_points: usize,
    edits: &[(&str, &str)],
) -> ctl::Artifact {
    let path = config(design_file);
    let mut text = std::fs::read_to_string(&path).expect("design file");
    for (from, to) in edits {
        assert!(text.contains(from), "{design_file} has no '{from}'");
        text = text.replace(from, to);
    }
    let mut design =
        design::synth::Design::parse(&text, &path.display().to_string()).expect("design file");
    let rig_model = model::load_rig(&config(rig)).expect("rig");
    let mut axes = design
        .axes
        .clone()
        .unwrap_or_else(|| design::synth::rig::default_axes(&rig_model));
    for a in &mut axes {
        let n = a.grid.len();
        if n > max_points {
            let (lo, hi) = (a.grid[0], a.grid[n - 1]);
            a.grid = (0..max_points)
                .map(|k| lo + (hi - lo) * k as f64 / (max_points - 1) as f64)
                .collect();
        }
    }
    design.axes = Some(axes);
    design::synth::synth_rig(&config(rig), &design)
        .expect("synthesis")
        .artifact
}

/// A name no other test (or test run) uses, for iceoryx2 services.
pub fn unique_name(prefix: &str) -> String {
    use std::sync::atomic::{AtomicU32, Ordering};
    static N: AtomicU32 = AtomicU32::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    format!(
        "{prefix}-{}-{}-{nanos}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// `rtd --controller ctl_bin --sim configs/<rig>.toml` publishing under `name` for `seconds`,
/// with locks and latch of its own under `dir` (parallel tests run the same rig file), a
/// non-RT machine allowed and overruns tolerated. The caller adds `--reference` and any more.
pub fn rtd_sim(
    dir: &Path,
    ctl_bin: &Path,
    rig: &str,
    name: &str,
    seconds: f64,
) -> std::process::Command {
    let mut c = std::process::Command::new(workspace_bin("rtd"));
    c.arg("--controller")
        .arg(ctl_bin)
        .args(["--telemetry-name", name])
        .arg("--lock-dir")
        .arg(dir.join("lock"))
        .arg("--state-dir")
        .arg(dir.join("state"))
        .arg("--sim")
        .arg(config(&format!("{rig}.toml")))
        .args([
            "--duration",
            &seconds.to_string(),
            "--allow-non-rt",
            "--allow-root",
        ])
        .args(["--overrun-consecutive", "0", "--overrun-per-second", "0"]);
    c
}
