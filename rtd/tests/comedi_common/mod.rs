//! Shared by the comedi_*.rs tests: running a test body in a child process that loads the C-ABI
//! test double (ffi/double) in place of libcomedi, and reading the double's record.
//!
//! The test binary is linked against libcomedi.so.0; the loader resolves it before `main`, so the
//! swap needs a new process: the test re-runs itself (`--exact <name>`) with `LD_LIBRARY_PATH`
//! pointing at a directory where `libcomedi.so.0` is the double.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const CHILD: &str = "COMEDI_DOUBLE_TEST";

/// The double's shared library, built by cargo as a dev-dependency of rtd.
pub fn double_library() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let deps = exe.parent().expect("deps dir").to_path_buf();
    let candidates = [
        deps.join("libcomedi_double.so"),
        deps.parent()
            .map(|p| p.join("libcomedi_double.so"))
            .unwrap_or_default(),
    ];
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .unwrap_or_else(|| {
            panic!(
                "libcomedi_double.so not found near {}: build comedi-double",
                deps.display()
            )
        })
}

/// A scratch directory holding `libcomedi.so.0` → the double, the board file and the record.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rtd-comedi-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    std::os::unix::fs::symlink(double_library(), dir.join("libcomedi.so.0"))
        .expect("symlink the double");
    dir
}

/// Environment for a process that should run against the double with `board`.
pub fn double_env(dir: &Path, board: &str) -> Vec<(String, String)> {
    std::fs::write(dir.join("board.toml"), board).expect("write board");
    let ld = match std::env::var("LD_LIBRARY_PATH") {
        Ok(old) if !old.is_empty() => format!("{}:{old}", dir.display()),
        _ => dir.display().to_string(),
    };
    vec![
        ("LD_LIBRARY_PATH".into(), ld),
        (
            "COMEDI_DOUBLE_BOARD".into(),
            dir.join("board.toml").display().to_string(),
        ),
        (
            "COMEDI_DOUBLE_RECORD".into(),
            dir.join("record.json").display().to_string(),
        ),
    ]
}

/// In the child: `Some(record path)`, run the body. In the parent: spawns the child running
/// only test `name` against the double with `board`, asserts it passed, returns `None`.
pub fn under_double(name: &str, board: &str) -> Option<PathBuf> {
    if std::env::var(CHILD).as_deref() == Ok(name) {
        return Some(PathBuf::from(
            std::env::var("COMEDI_DOUBLE_RECORD").expect("record path"),
        ));
    }
    let dir = scratch(name);
    let out = Command::new(std::env::current_exe().expect("current_exe"))
        .args([name, "--exact", "--nocapture", "--test-threads=1"])
        .envs(double_env(&dir, board))
        .env(CHILD, name)
        .output()
        .expect("spawn the test under the double");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "child test {name} failed:\n{text}");
    assert!(
        text.contains("1 passed"),
        "child did not run {name}:\n{text}"
    );
    assert!(
        dir.join("record.json").is_file(),
        "the double wrote no record: was it loaded?\n{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    None
}

/// The double's record as JSON (written at every comedi_close).
pub fn record(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("record is JSON")
}

/// The instruction lists of a record.
pub fn lists(rec: &Value) -> Vec<Value> {
    rec["insnlists"].as_array().cloned().unwrap_or_default()
}

pub fn insns(list: &Value) -> Vec<Value> {
    list["insns"].as_array().cloned().unwrap_or_default()
}

pub fn kind(insn: &Value) -> &str {
    insn["insn"].as_str().unwrap_or("")
}

pub fn word(insn: &Value, k: usize) -> u64 {
    insn["data"][k].as_u64().unwrap_or(u64::MAX)
}

/// (subdevice, channel, range, aref) of an instruction.
pub fn spec(insn: &Value) -> (u64, u64, u64, u64) {
    let f = |k: &str| insn[k].as_u64().unwrap_or(u64::MAX);
    (f("subdevice"), f("channel"), f("range"), f("aref"))
}

/// The AO writes of a record: (subdevice, channel, code, list returned).
pub fn dac_writes(rec: &Value) -> Vec<(u64, u64, u64, i64)> {
    let mut out = Vec::new();
    for l in lists(rec) {
        let ret = l["returned"].as_i64().unwrap_or(-2);
        for i in insns(&l) {
            if kind(&i) == "write" {
                let (s, c, _, _) = spec(&i);
                out.push((s, c, word(&i, 0), ret));
            }
        }
    }
    out
}

/// A 16-bit card: subdevice 0 AI (16 ch; ±10 V, ±5 V, 0..10 V), 1 AO (2 ch; ±10 V, 0..5 V),
/// 2 DIO (8 lines), 3 DO (4 lines). `extra` is appended (inputs, faults, calibration).
pub fn board(extra: &str) -> String {
    format!(
        r#"board = "test-card"
driver = "comedi_double"
[[subdevices]]
type = "ai"
channels = 16
maxdata = 65535
ranges = [{{ min = -10.0, max = 10.0 }}, {{ min = -5.0, max = 5.0 }}, {{ min = 0.0, max = 10.0 }}]
[[subdevices]]
type = "ao"
channels = 2
maxdata = 65535
ranges = [{{ min = -10.0, max = 10.0 }}, {{ min = 0.0, max = 5.0 }}]
[[subdevices]]
type = "dio"
channels = 8
[[subdevices]]
type = "do"
channels = 4
{extra}
"#
    )
}

/// A rig file with an `[io]` section of four inputs, two outputs and a heartbeat on DIO line 3.
pub const RIG_IO: &str = r#"
name = "rig-under-test"   # other tables are the model's; the backend ignores them
[io]
device = "/dev/comedi0"
[[io.inputs]]
name = "theta_m"
subdevice = 0
channel = 3
range = 0
scale = 0.5
offset = 0.1
[[io.inputs]]
name = "tacho"
subdevice = 0
channel = 1
range = 1
aref = "diff"
scale = 2.0
[[io.inputs]]
name = "strain_1"
subdevice = 0
channel = 7
range = 2
[[io.inputs]]
name = "strain_2"
subdevice = 0
channel = 0
range = 0
aref = "common"
[[io.outputs]]
name = "u1"
subdevice = 1
channel = 1
range = 0
[[io.outputs]]
name = "u2"
subdevice = 1
channel = 0
range = 1
scale = 2.0
offset = 1.0
[io.heartbeat]
subdevice = 2
channel = 3
"#;

/// RIG_IO's channel map on a whole rig, as `rtd` needs it (it verifies the controller against
/// the rig's model and envelope): the 2DOF horizontal arm without its strain gauges, so that its
/// 4 measurements (pots, tachos) and 2 inputs match the map, named "rig-under-test".
#[allow(dead_code)]
pub fn rig_io_full() -> String {
    let configs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let text = std::fs::read_to_string(configs.join("rig2dof-horizontal.toml")).unwrap();
    let mut rig: toml::Table = toml::from_str(&text).unwrap();
    rig.remove("io");
    rig.insert("name".into(), "rig-under-test".into());
    let params = configs.join("params.toml").canonicalize().unwrap();
    rig.insert("params".into(), params.display().to_string().into());
    for link in rig["links"].as_array_mut().unwrap() {
        link.as_table_mut().unwrap().remove("strain_gauges");
    }
    let io = &RIG_IO[RIG_IO.find("[io]").unwrap()..];
    format!("{}\n{io}", toml::to_string(&rig).unwrap())
}

/// A constant-output controller of u = `u0` for [`rig_io_full`], bound to it.
#[allow(dead_code)]
pub fn rig_io_controller(rig_file: &std::path::Path, u0: [f64; 2]) -> ctl::Artifact {
    let rig = model::load_rig(rig_file).expect("rig_io_full loads");
    let mut a = ctl::testing::ArtifactBuilder::new(4, 2, 4, 2)
        .ts(1e-3)
        .integral(false)
        .point(move |_, p| p.u0 = u0.to_vec())
        .build();
    ctl::testing::fit_to_rig(&mut a, &rig);
    a
}
