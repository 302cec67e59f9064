//! Every input of `rtd` is bounded (RELIABILITY.md, "Bounded inputs"): a controller, rig, parameter database or
//! reference table that is a device, a FIFO, huge or not of its kind, and command-line numbers
//! out of range, each end in a clear error naming the file or option, with bounded memory and
//! without quoting the file. Each case runs the real binary in a child under `RLIMIT_AS` and a
//! hang guard (`design/tests/support/child.rs`). On the code before the fix: `/dev/zero` was
//! read until memory ran out, a FIFO hung `rtd` forever, a grid product that overflowed
//! panicked the load, a 100 MB rig printed a 105 MB error, `params` pointing at a shadow-like
//! file printed its first line, `--duration 1e300` ran forever and `rtd-log --duration 1e300`
//! panicked.

#[path = "../../design/tests/support/child.rs"]
mod child;

use child::{Outcome, SECRET, fifo, sparse};
use std::path::{Path, PathBuf};
use std::process::Command;

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    child::tmp("rtd", name)
}

/// A valid controller with the 1DOF rig's dimensions, written once.
fn good_controller() -> PathBuf {
    static P: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    P.get_or_init(|| {
        // As daemon_refuse.rs builds it: a controller the rig and the load checks accept.
        let rig = model::config::load_rig(&cfg("rig1dof-horizontal.toml")).unwrap();
        let sim = model::sim::SimRig::new(&rig, 1).unwrap();
        let (p, m) = (sim.measurements().len(), sim.n_inputs());
        let mut a = ctl::testing::ArtifactBuilder::new(4, m, p, 1)
            .integral(false)
            .ts(1e-3)
            .build();
        ctl::testing::fit_to_rig(&mut a, &rig);
        let path = tmp("good.bin");
        ctl::save(&path, &a).unwrap();
        path
    })
    .clone()
}

fn rtd(controller: &Path, sim: &Path, extra: &[&str]) -> Outcome {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rtd"));
    c.arg("--controller")
        .arg(controller)
        .arg("--sim")
        .arg(sim)
        .args(["--fast", "--no-telemetry", "--allow-non-rt", "--allow-root"])
        .args(extra)
        .env("RUST_LOG", "warn");
    child::run(c)
}

/// Refused with exit 1, the message naming `names` and saying `says`, and short.
fn refused(o: &Outcome, what: &str, names: &str, says: &str) {
    o.assert_refused(1, what);
    assert!(
        o.stderr.contains(names),
        "{what}: names no {names}: {}",
        o.stderr
    );
    assert!(
        o.stderr.contains(says),
        "{what}: expected {says:?}: {}",
        o.stderr
    );
    assert!(o.stderr_len < 4096, "{what}: a {}-byte error", o.stderr_len);
}

#[test]
fn dev_zero_as_the_controller_is_refused_as_a_character_device() {
    let o = rtd(Path::new("/dev/zero"), &cfg("rig1dof-horizontal.toml"), &[]);
    refused(
        &o,
        "/dev/zero",
        "/dev/zero",
        "regular file, found a character device",
    );
}

#[test]
fn a_fifo_as_the_controller_is_refused_not_waited_on() {
    let p = tmp("ctl.fifo");
    fifo(&p);
    let o = rtd(&p, &cfg("rig1dof-horizontal.toml"), &[]);
    refused(&o, "FIFO", "ctl.fifo", "found a FIFO");
}

#[test]
fn a_200_mb_controller_is_refused_by_its_size_before_it_is_read() {
    let p = tmp("huge.bin");
    sparse(&p, b"NOTCTL\0\0", 200 << 20);
    let o = rtd(&p, &cfg("rig1dof-horizontal.toml"), &[]);
    refused(
        &o,
        "200 MB",
        "huge.bin",
        "ctl.bin is 209715200 bytes, expected at most",
    );
    assert!(o.max_rss_kib < 64 << 10, "read it: {} KiB", o.max_rss_kib);
    let _ = std::fs::remove_file(&p);
}

#[test]
fn a_bad_magic_is_refused_from_the_first_bytes_without_reading_the_body() {
    // Under the size bound: only the header decides, the 60 MB after it are never read.
    let p = tmp("badmagic.bin");
    sparse(&p, b"NOTCTL\0\0", 60 << 20);
    let o = rtd(&p, &cfg("rig1dof-horizontal.toml"), &[]);
    refused(&o, "bad magic", "badmagic.bin", "magic");
    assert!(
        o.max_rss_kib < 40 << 10,
        "read the body: {} KiB",
        o.max_rss_kib
    );
    let _ = std::fs::remove_file(&p);
}

#[test]
fn a_schedule_whose_grid_product_overflows_is_refused_not_a_panic() {
    // 2²² × 2²¹ × 2²¹ = 2⁶⁴ wraps to 0 in usize: an empty `points` matched it and the first
    // schedule lookup indexed out of bounds.
    let mut a = ctl::testing::ArtifactBuilder::new(2, 1, 2, 2)
        .ts(1e-3)
        .build();
    let grid = |n: usize| (0..n).map(|k| k as f64).collect::<Vec<f64>>();
    a.axes = vec![
        ctl::Axis {
            var: ctl::AxisVar::Theta1,
            grid: grid(1 << 22),
        },
        ctl::Axis {
            var: ctl::AxisVar::Theta2,
            grid: grid(1 << 21),
        },
        ctl::Axis {
            var: ctl::AxisVar::Payload,
            grid: grid(1 << 21),
        },
    ];
    a.points.clear();
    let p = tmp("overflow.bin");
    std::fs::write(&p, ctl::format::to_bytes_unvalidated(&a).unwrap()).unwrap();
    drop(a);
    let o = rtd(&p, &cfg("rig1dof-horizontal.toml"), &[]);
    refused(&o, "grid overflow", "overflow.bin", "expected at most");
    let _ = std::fs::remove_file(&p);
}

#[test]
fn a_100_mb_rig_file_is_refused_by_its_size_with_a_short_message() {
    let p = tmp("big-rig.toml");
    sparse(&p, b"name = \"x\"\n", 100 << 20);
    let o = rtd(&good_controller(), &p, &[]);
    refused(
        &o,
        "100 MB rig",
        "big-rig.toml",
        "rig file is 104857600 bytes",
    );
    let _ = std::fs::remove_file(&p);
}

#[test]
fn a_parameter_database_that_is_a_secret_file_is_refused_without_quoting_it() {
    let dir = tmp("secret");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("shadow"),
        format!("{SECRET}\nbin:*:19000:0:99999:7:::\n"),
    )
    .unwrap();
    let rig = std::fs::read_to_string(cfg("rig1dof-horizontal.toml"))
        .unwrap()
        .replace("params = \"params.toml\"", "params = \"shadow\"");
    assert!(
        rig.contains("params = \"shadow\""),
        "the rig names its params"
    );
    let rig_path = dir.join("rig.toml");
    std::fs::write(&rig_path, rig).unwrap();
    let o = rtd(&good_controller(), &rig_path, &[]);
    refused(&o, "params = shadow", "shadow", "line 1, column");
    assert!(
        !o.stderr.contains("S3cr3t"),
        "printed the secret: {}",
        o.stderr
    );
    assert!(
        !o.stderr.contains("root:"),
        "printed the secret: {}",
        o.stderr
    );
}

#[test]
fn a_reference_table_that_is_dev_zero_or_a_fifo_is_refused() {
    let f = tmp("table.fifo");
    fifo(&f);
    for (spec, found) in [
        ("table:/dev/zero".to_string(), "a character device"),
        (format!("table:{}", f.display()), "a FIFO"),
    ] {
        let o = rtd(
            &good_controller(),
            &cfg("rig1dof-horizontal.toml"),
            &["--reference", &spec, "--duration", "0.05"],
        );
        o.assert_refused(1, &spec);
        assert!(o.stderr.contains("reference table"), "{spec}: {}", o.stderr);
        assert!(o.stderr.contains(found), "{spec}: {}", o.stderr);
    }
}

#[test]
fn a_long_reference_spec_is_quoted_cut_short() {
    let spec = format!("bogus:{}", "x".repeat(100_000));
    let o = rtd(
        &good_controller(),
        &cfg("rig1dof-horizontal.toml"),
        &["--reference", &spec, "--duration", "0.05"],
    );
    o.assert_refused(1, "long spec");
    assert!(o.stderr.contains("… (100006 bytes)"), "{}", o.stderr);
    assert!(o.stderr_len < 4096, "a {}-byte error", o.stderr_len);
}

#[test]
fn a_duration_beyond_the_bound_is_refused_by_rtd_and_rtd_log() {
    let o = rtd(
        &good_controller(),
        &cfg("rig1dof-horizontal.toml"),
        &["--duration", "1e300"],
    );
    assert!(o.code.is_some_and(|c| c != 0), "{o:?}");
    assert!(o.stderr.contains("--duration 1e300"), "{}", o.stderr);
    assert!(o.stderr.contains("at most 1e7"), "{}", o.stderr);
    let mut c = Command::new(env!("CARGO_BIN_EXE_rtd-log"));
    c.args(["-o"])
        .arg(tmp("never.csv"))
        .args(["--duration", "1e300"]);
    let o = child::run(c);
    assert!(o.code.is_some_and(|c| c != 0), "{o:?}");
    assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    assert!(o.stderr.contains("--duration 1e300"), "{}", o.stderr);
}
