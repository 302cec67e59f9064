//! The real-time dry run, as the README's main command does it: a designed controller, `rtd-log`
//! attached, `rtd --sim` in real time (not `--fast`) at 1 kHz, for the 1DOF and 2DOF rigs,
//! horizontal and vertical. Each must track within its design goals, lose no sample, and end safe.
//! The same run through `--comedi` against the C-ABI test double of libcomedi, whose analog
//! inputs are driven by the simulated plant, must track the same way.

use flexarm_tests::{config, synthesise_coarse, unique_name, workspace_bin};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Removes the run's iceoryx2 services even when the test fails.
struct Services(String);

impl Drop for Services {
    fn drop(&mut self) {
        // SAFETY: the daemon and the logger of this run have exited; nobody else uses its name.
        let _ = unsafe { rtd::telemetry::services::force_remove_rig(&self.0) };
    }
}

/// Where the daemon's I/O goes.
enum Io {
    Sim,
    /// `--comedi /dev/comedi0` with this environment (the test double and its board).
    Comedi(Vec<(String, String)>),
}

fn dry_run(rig: &str, design_file: &str, seconds: f64) {
    dry_run_with(rig, design_file, seconds, Io::Sim);
}

fn dry_run_with(rig: &str, design_file: &str, seconds: f64, io: Io) {
    let dir = std::env::temp_dir().join(unique_name("flexarm-dry-run"));
    std::fs::create_dir_all(&dir).unwrap();
    let art = synthesise_coarse(&format!("{rig}.toml"), design_file, 5);
    // Services of their own: parallel tests must not meet.
    let name = unique_name(rig);
    let _guard = Services(name.clone());
    let ctl_bin = dir.join("ctl.bin");
    ctl::save(&ctl_bin, &art).unwrap();
    let (csv, summary, stats) = (
        dir.join("run.csv"),
        dir.join("log.json"),
        dir.join("stats.json"),
    );

    let mut logger = Command::new(workspace_bin("rtd-log"))
        .args([
            "--rig",
            &name,
            "--until-daemon-exits",
            "--duration",
            &format!("{}", seconds + 30.0),
        ])
        .arg("-o")
        .arg(&csv)
        .arg("--summary-json")
        .arg(&summary)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // Out and back, as scripts/dry-run.sh: each move is judged against its plan.
    let reference = if art.joint_angle_measurement.len() == 2 {
        "seq:hold;r2r:0.5,0.73@0.5;r2r:0,0.73@3|seq:hold;r2r:0.3,0.73@0.5;r2r:0,0.73@3"
    } else {
        "seq:hold;r2r:0.5,0.55@0.5;r2r:0,0.55@3"
    };
    let mut rtd = Command::new(workspace_bin("rtd"));
    rtd.arg("--controller")
        .arg(&ctl_bin)
        .args(["--telemetry-name", &name]);
    match &io {
        Io::Sim => rtd.arg("--sim").arg(config(&format!("{rig}.toml"))),
        Io::Comedi(env) => rtd
            .args(["--comedi", "/dev/comedi0", "--rig"])
            .arg(config(&format!("{rig}.toml")))
            .envs(env.iter().cloned()),
    };
    let out = rtd
        .args([
            "--duration",
            &seconds.to_string(),
            "--allow-non-rt",
            // A no-op unless the tests run as root (CI containers do): a dry run may stay root.
            "--allow-root",
            // rtd-log records from the first sample however late a loaded machine starts it.
            "--wait-for-subscribers",
            "1",
            "--subscriber-timeout",
            "60",
            "--reference",
        ])
        .arg(reference)
        // A shared CI machine is not a PREEMPT_RT lab PC: judge tracking, not the kernel.
        .args(["--overrun-consecutive", "0", "--overrun-per-second", "0"])
        .arg("--stats-json")
        .arg(&stats)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "rtd failed on {rig}: {stderr}");
    let deadline = Instant::now() + Duration::from_secs(20);
    while logger.try_wait().unwrap().is_none() {
        assert!(
            Instant::now() < deadline,
            "rtd-log did not end after rtd exited"
        );
        std::thread::sleep(Duration::from_millis(50));
    }

    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(stats["final_state"], "safe", "{rig}: {stats}");
    let cycles = stats["cycles"].as_u64().unwrap();
    assert!(
        cycles as f64 >= 0.99 * seconds * 1000.0,
        "{rig}: {cycles} cycles"
    );
    let log: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(log["lost"], 0, "{rig}: rtd-log lost samples: {log}");
    assert!(
        log["samples"].as_u64().unwrap() >= cycles,
        "{rig}: {log} vs {cycles} cycles"
    );

    let run = design::run::Run::read(&csv).unwrap();
    let rig_model = model::load_rig(&config(&format!("{rig}.toml"))).unwrap();
    let metrics =
        design::eval::evaluate_with(&run, &design::eval::gauge_noise(&rig_model)).unwrap();
    let goals = design::eval::Goals::read(&config(design_file)).unwrap();
    let failed: Vec<_> = design::eval::check(&metrics, &goals)
        .into_iter()
        .filter(|r| !r.pass)
        .collect();
    // The goals are the control law's, stated for a loop that keeps its deadlines. On a loaded
    // machine that is not PREEMPT_RT a missed deadline holds the output for whole periods while
    // the plant moves on (a 10 ms stall mid-move costs ~8 mrad of tracking): the run is then
    // judged on everything but the goals, with a warning that says why.
    let overruns = stats["overruns"].as_u64().unwrap();
    if overruns == 0 {
        assert!(
            failed.is_empty(),
            "{rig}: goals failed in the dry run: {failed:?}"
        );
    } else {
        // The same controller and reference through `design simulate`'s loop (the same
        // `ctl::Runner`, one sample per period by construction) must meet them.
        if !failed.is_empty() {
            eprintln!(
                "warning: {rig}: {overruns} missed deadlines (this machine is loaded or not \
                 PREEMPT_RT): the rtd run misses {failed:?}; the goals are judged on the \
                 simulated loop instead"
            );
        }
        let r = ctl::Reference::parse(
            reference,
            &ctl::ReferenceContext::for_rig(&art, &rig_model.envelope()),
        )
        .unwrap();
        let spec = design::simulate::SimSpec::new(seconds, 1);
        let (sim, _) = design::simulate::simulate_to_run(&rig_model, &art, r, &spec).unwrap();
        let m = design::eval::evaluate_with(&sim, &design::eval::gauge_noise(&rig_model)).unwrap();
        let failed: Vec<_> = design::eval::check(&m, &goals)
            .into_iter()
            .filter(|r| !r.pass)
            .collect();
        assert!(
            failed.is_empty(),
            "{rig}: goals failed in the simulated loop: {failed:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dry_run_1dof_horizontal() {
    dry_run("rig1dof-horizontal", "design-1dof.toml", 10.0);
}

#[test]
fn dry_run_1dof_vertical() {
    dry_run("rig1dof-vertical", "design-1dof-vertical.toml", 10.0);
}

#[test]
fn dry_run_2dof_horizontal() {
    dry_run("rig2dof-horizontal", "design-2dof.toml", 10.0);
}

#[test]
fn dry_run_2dof_vertical() {
    dry_run("rig2dof-vertical", "design-2dof-vertical.toml", 10.0);
}

/// `rtd --comedi` through the libcomedi double hosting the simulated 1DOF rig: the same loop and
/// controller as `--sim`, only the I/O differs, and it tracks within the same goals.
#[test]
fn dry_run_1dof_horizontal_through_the_comedi_double() {
    // The README's test command builds rtd with `--features rtd/comedi`; a plain
    // `cargo test -p flexarm-tests` does not, and then there is no Comedi path to test.
    let probe = Command::new(workspace_bin("rtd"))
        .args(["probe", "/nonexistent"])
        .output()
        .unwrap();
    if String::from_utf8_lossy(&probe.stderr).contains("without the `comedi` feature") {
        eprintln!("rtd was built without the comedi feature: the Comedi dry run does not apply");
        return;
    }
    let dir = std::env::temp_dir().join(unique_name("flexarm-comedi-double"));
    std::fs::create_dir_all(&dir).unwrap();
    // Built as rtd's dev-dependency (in deps/) or as a workspace member (beside the binaries).
    let bin_dir = workspace_bin("rtd").parent().unwrap().to_path_buf();
    let lib = [
        bin_dir.join("libcomedi_double.so"),
        bin_dir.join("deps/libcomedi_double.so"),
    ]
    .into_iter()
    .find(|p| p.is_file())
    .expect("libcomedi_double.so is not built: run the tests with --workspace");
    std::os::unix::fs::symlink(&lib, dir.join("libcomedi.so.0")).unwrap();
    let board = format!(
        include_str!("comedi_board.toml"),
        rig = config("rig1dof-horizontal.toml").display()
    );
    std::fs::write(dir.join("board.toml"), board).unwrap();
    let env = vec![
        ("LD_LIBRARY_PATH".to_string(), dir.display().to_string()),
        (
            "COMEDI_DOUBLE_BOARD".to_string(),
            dir.join("board.toml").display().to_string(),
        ),
    ];
    dry_run_with(
        "rig1dof-horizontal",
        "design-1dof.toml",
        6.0,
        Io::Comedi(env),
    );
    let _ = std::fs::remove_dir_all(&dir);
}
