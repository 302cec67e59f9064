//! Rig files and parameter databases are read bounded (RELIABILITY.md, "Bounded inputs"): regular files of at
//! most 1 MiB, checked before reading, and a file that is not TOML never has its content
//! printed. On the code before the fix: `params = "/etc/shadow"` printed its first line, a
//! 100 MB rig took 5 GB and printed a 105 MB error, `/dev/zero` was read until memory ran out
//! and a FIFO hung the load.

use model::ModelError;
use model::files::FileError;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("model-bounded-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn shipped_rig() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/rig1dof-horizontal.toml"),
    )
    .unwrap()
}

/// `f` on another thread; a hang fails the test after 20 s (failure detection only).
fn guarded<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(20))
        .expect("hung: no answer in 20 s")
}

const SECRET: &str = "root:$6$S3cr3tHashN0tToBePrinted$abcdef:19000:0:99999:7:::";

#[test]
fn params_naming_a_secret_file_is_refused_without_printing_a_line_of_it() {
    let d = dir().join("secret");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("shadow"), format!("{SECRET}\n")).unwrap();
    let rig = shipped_rig().replace("params = \"params.toml\"", "params = \"shadow\"");
    std::fs::write(d.join("rig.toml"), rig).unwrap();
    let e = model::load_rig(&d.join("rig.toml")).unwrap_err();
    assert!(matches!(e, ModelError::Syntax { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains("shadow: TOML parse error at line 1, column"),
        "{msg}"
    );
    assert!(
        !msg.contains("S3cr3t") && !msg.contains("root"),
        "printed it: {msg}"
    );
}

#[test]
fn a_rig_file_that_is_not_toml_has_no_source_line_in_its_error() {
    let p = dir().join("garbage.toml");
    std::fs::write(&p, "name = \"r\"\nthis is { not toml SECRETWORD\n").unwrap();
    let msg = model::load_rig(&p).unwrap_err().to_string();
    assert!(msg.contains("line 2, column"), "{msg}");
    assert!(!msg.contains("SECRETWORD"), "{msg}");
    assert!(!msg.contains('|'), "the snippet frame is printed: {msg}");
}

#[test]
fn a_100_mb_rig_file_is_refused_by_its_size_with_a_short_error() {
    let p = dir().join("big.toml");
    std::fs::write(&p, "name = \"").unwrap();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&p)
        .unwrap()
        .set_len(100 << 20)
        .unwrap();
    let e = model::load_rig(&p).unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::File(FileError::TooLarge {
                found: 104_857_600,
                max: 1_048_576,
                ..
            })
        ),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(msg.contains("rig file is 104857600 bytes"), "{msg}");
    assert!(msg.len() < 300, "{} bytes", msg.len());
    let _ = std::fs::remove_file(&p);
}

#[test]
fn a_device_or_a_fifo_as_rig_or_database_is_refused_without_reading_or_waiting() {
    let e = guarded(|| model::load_rig(Path::new("/dev/zero")).unwrap_err());
    assert!(
        matches!(
            e,
            ModelError::File(FileError::NotRegular {
                found: "a character device",
                ..
            })
        ),
        "{e:?}"
    );
    let d = dir().join("fifo");
    std::fs::create_dir_all(&d).unwrap();
    let fifo = d.join("params.fifo");
    let _ = std::fs::remove_file(&fifo);
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    unsafe extern "C" {
        fn mkfifo(path: *const std::ffi::c_char, mode: u32) -> i32;
    }
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { mkfifo(c.as_ptr(), 0o600) }, 0);
    let rig = shipped_rig().replace("params = \"params.toml\"", "params = \"params.fifo\"");
    std::fs::write(d.join("rig.toml"), rig).unwrap();
    let p = d.join("rig.toml");
    let msg = guarded(move || model::load_rig(&p).unwrap_err().to_string());
    assert!(
        msg.contains(
            "params.fifo: expected the parameter database as a regular file, found a FIFO"
        ),
        "{msg}"
    );
}

#[test]
fn a_long_field_value_is_quoted_cut_short() {
    let rig = shipped_rig().replace(
        "mounting = \"horizontal\"",
        &format!("mounting = \"{}\"", "m".repeat(5000)),
    );
    assert!(rig.contains("mmmm"), "the rig has a mounting");
    let db = model::config::ParamDb::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/params.toml"),
    )
    .unwrap();
    let msg = model::parse_rig(&rig, Path::new("r.toml"), &db)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("mounting"), "{msg}");
    assert!(msg.len() < 600, "{} bytes: {msg}", msg.len());
}
