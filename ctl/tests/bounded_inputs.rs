//! The loader, the validator and the reference parser are bounded (RELIABILITY.md, "Bounded inputs"): a grid
//! product is computed with checked arithmetic and bounded, the period lies in what `rtd` runs,
//! `ctl.bin` and `table:` files must be regular files of bounded size (the header checked
//! before the body is read), and errors quote long specs cut short and never a file that is
//! not of its kind. On the code before the fix: the overflowing product panicked (debug) or
//! wrapped to 0 and let an empty schedule through, `ts = 1e-300` and 1025 points were
//! accepted, a FIFO hung the load, and the whole of a long spec was quoted.

use ctl::testing::ArtifactBuilder;
use ctl::{Axis, AxisVar, CtlError, Reference, ReferenceContext};
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ctl-bounded-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// `f` on another thread; a hang (a FIFO opened blocking) fails the test after 20 s instead of
/// hanging it (failure detection, not a speed assertion).
fn guarded<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(20))
        .expect("hung: no answer in 20 s")
}

fn grid(n: usize) -> Vec<f64> {
    (0..n).map(|k| k as f64).collect()
}

#[test]
fn a_grid_product_that_overflows_usize_is_refused_not_wrapped_to_zero() {
    let mut a = ArtifactBuilder::new(2, 1, 2, 2).build();
    a.axes = vec![
        Axis {
            var: AxisVar::Theta1,
            grid: grid(1 << 22),
        },
        Axis {
            var: AxisVar::Theta2,
            grid: grid(1 << 21),
        },
        Axis {
            var: AxisVar::Payload,
            grid: grid(1 << 21),
        },
    ];
    a.points.clear();
    let e = ctl::validate(&a).unwrap_err().to_string();
    assert!(
        e.contains("schedule grid 4194304×2097152×2097152 has more than 1024 points"),
        "{e}"
    );
    assert_eq!(
        ctl::validate::grid_points([1 << 22, 1 << 21, 1 << 21]),
        None
    );
    assert_eq!(ctl::validate::grid_points([usize::MAX, 2]), None);
    assert_eq!(ctl::validate::grid_points([8, 16, 8]), Some(1024));
    assert_eq!(ctl::validate::grid_points([]), Some(1));
}

#[test]
fn more_grid_points_than_the_bound_are_refused_even_when_complete() {
    let a = ArtifactBuilder::new(2, 1, 2, 1)
        .axis(AxisVar::Payload, &grid(1025))
        .build();
    assert_eq!(a.points.len(), 1025);
    let e = ctl::validate(&a).unwrap_err().to_string();
    assert!(
        e.contains("schedule grid 1025 has more than 1024 points"),
        "{e}"
    );
    let ok = ArtifactBuilder::new(2, 1, 2, 1)
        .axis(AxisVar::Payload, &grid(1024))
        .build();
    ctl::validate(&ok).unwrap();
}

#[test]
fn a_period_outside_what_rtd_runs_is_refused() {
    for ts in [1e-300, 9e-6, 1.5] {
        let a = ArtifactBuilder::new(2, 1, 2, 1).ts(ts).build();
        let e = ctl::validate(&a).unwrap_err().to_string();
        assert!(
            e.contains("expected a sampling period in [0.00001, 1] s"),
            "{ts}: {e}"
        );
    }
    for ts in [1e-5, 1.0] {
        ctl::validate(&ArtifactBuilder::new(2, 1, 2, 1).ts(ts).build()).unwrap();
    }
}

#[test]
fn load_refuses_a_device_a_fifo_and_a_file_over_the_bound_without_reading_them() {
    let e = guarded(|| {
        ctl::load(std::path::Path::new("/dev/zero"))
            .unwrap_err()
            .to_string()
    });
    assert!(e.contains("found a character device"), "{e}");
    let f = tmp("ctl.fifo");
    let _ = std::fs::remove_file(&f);
    let c = std::ffi::CString::new(f.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc_mkfifo(c.as_ptr(), 0o600) }, 0);
    let e = guarded(move || ctl::load(&f).unwrap_err().to_string());
    assert!(e.contains("found a FIFO"), "{e}");
    let big = tmp("big.bin");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(ctl::format::MAX_FILE_BYTES + 1)
        .unwrap();
    let e = ctl::load(&big).unwrap_err();
    assert!(matches!(e, CtlError::File(_)), "{e:?}");
    assert!(
        e.to_string()
            .contains("expected at most 67108864 bytes (64 MiB)"),
        "{e}"
    );
    let _ = std::fs::remove_file(&big);
}

unsafe extern "C" {
    #[link_name = "mkfifo"]
    fn libc_mkfifo(path: *const std::ffi::c_char, mode: u32) -> i32;
}

/// An edit of a file's bytes.
type Edit = Box<dyn Fn(&mut Vec<u8>)>;

#[test]
fn load_checks_magic_version_and_length_from_the_header() {
    let good = ctl::to_bytes(&ArtifactBuilder::new(2, 1, 2, 1).build()).unwrap();
    let p = tmp("good.bin");
    std::fs::write(&p, &good).unwrap();
    ctl::load(&p).unwrap();
    let cases: [(&str, Edit, &str); 4] = [
        ("magic", Box::new(|b| b[0] = b'X'), "not a ctl.bin file"),
        ("version", Box::new(|b| b[8] = 99), "format version 99"),
        ("short", Box::new(|b| b.truncate(b.len() - 1)), "truncated"),
        ("long", Box::new(|b| b.push(0)), "1 trailing bytes"),
    ];
    for (what, edit, expect) in cases {
        let mut b = good.clone();
        edit(&mut b);
        std::fs::write(&p, &b).unwrap();
        let e = ctl::load(&p).unwrap_err().to_string();
        assert!(e.starts_with(&p.display().to_string()), "{what}: {e}");
        assert!(e.contains(expect), "{what}: {e}");
    }
}

fn ctx() -> ReferenceContext {
    ReferenceContext::from_artifact(&ArtifactBuilder::new(2, 1, 2, 1).build())
}

#[test]
fn a_long_spec_is_quoted_cut_short() {
    let spec = format!("step:{}", "9".repeat(10_000));
    let e = Reference::parse(&spec, &ctx()).unwrap_err().to_string();
    assert!(e.contains("… (10005 bytes)"), "{e}");
    assert!(e.len() < 400, "{} bytes: {e}", e.len());
    let spec = format!("wobble:{}", "x".repeat(10_000));
    let e = Reference::parse(&spec, &ctx()).unwrap_err().to_string();
    assert!(e.contains("unknown shape"), "{e}");
    assert!(e.len() < 400, "{} bytes: {e}", e.len());
}

#[test]
fn a_table_file_that_is_a_device_or_a_secret_is_refused_without_quoting_it() {
    let e = guarded(|| {
        Reference::parse("table:/dev/zero", &ctx())
            .unwrap_err()
            .to_string()
    });
    assert!(
        e.contains("reference table") && e.contains("a character device"),
        "{e}"
    );
    let p = tmp("secret.csv");
    std::fs::write(&p, "user,password\nalice,hunter2\n").unwrap();
    let e = Reference::parse(&format!("table:{}", p.display()), &ctx())
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 2: column 1"), "{e}");
    assert!(
        !e.contains("alice") && !e.contains("hunter2"),
        "quoted it: {e}"
    );
    // Once a row has parsed the file is a table, and a bad cell is quoted to help.
    std::fs::write(&p, "t,q\n0,0.1\n1,0.2x\n").unwrap();
    let e = Reference::parse(&format!("table:{}", p.display()), &ctx())
        .unwrap_err()
        .to_string();
    assert!(e.contains("\"0.2x\" is not a number"), "{e}");
}

#[test]
fn a_table_of_more_rows_than_the_bound_is_refused() {
    let mut text = String::with_capacity(12 << 20);
    for k in 0..=ctl::reference::table::MAX_ROWS {
        text.push_str(&format!("{k},0\n"));
    }
    let e = ctl::reference::Table::parse_csv(&text, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("more than 1000000 rows"), "{e}");
}

#[test]
fn a_run_file_that_is_not_one_is_refused_without_quoting_its_first_line() {
    let p = tmp("shadow");
    std::fs::write(&p, "root:$6$S3cr3t:19000:0:99999:7:::\n").unwrap();
    let e = ctl::run::Run::read(&p).unwrap_err().to_string();
    assert!(e.contains("not a run file"), "{e}");
    assert!(!e.contains("S3cr3t"), "{e}");
    let e = guarded(|| {
        ctl::run::Run::read(std::path::Path::new("/dev/zero"))
            .unwrap_err()
            .to_string()
    });
    assert!(
        e.contains("run file") && e.contains("a character device"),
        "{e}"
    );
}
