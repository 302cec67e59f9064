//! `design simulate` writes its run file on a thread of its own ([`WriterThread`]): the same
//! bytes as the single-threaded [`RunWriter`], partial last batch included, and a writer that
//! fails or panics stops the simulation with its error instead of hanging or simulating on.

#[path = "support/shipped.rs"]
mod shipped;

use shipped::{art_1dof, cfg};

use ctl::{Reference, ReferenceContext};
use design::run::{RunError, RunRow, RunSchema, RunWriter};
use design::simulate::{
    BATCH_ROWS, RowSink, SimError, SimSpec, WriterThread, run_schema, simulate,
};
use model::Rig;
use std::io::{self, Write};
use std::path::Path;

fn rig() -> Rig {
    model::load_rig(&cfg("rig1dof-horizontal.toml")).unwrap()
}

fn reference() -> Reference {
    Reference::parse("step:0.5@0.1", &ReferenceContext::from_artifact(art_1dof())).unwrap()
}

/// A simulation of `rows` samples.
fn spec(rows: usize) -> SimSpec {
    SimSpec::new(rows as f64 * art_1dof().ts, 7)
}

/// The columns of `design simulate`: the artifact's, the unshaped reference and the truth.
fn writer<W: Write>(out: W) -> RunWriter<W> {
    RunWriter::new(out, run_schema(&rig(), art_1dof()).unwrap()).unwrap()
}

fn inline_bytes(rows: usize) -> Vec<u8> {
    let mut w = writer(Vec::new());
    simulate(&rig(), art_1dof(), reference(), &spec(rows), &mut w).unwrap();
    w.into_inner().unwrap()
}

fn threaded_bytes(rows: usize, batch_rows: usize) -> Vec<u8> {
    let mut w = WriterThread::with_batch_rows(writer(Vec::new()), batch_rows).unwrap();
    let summary = simulate(&rig(), art_1dof(), reference(), &spec(rows), &mut w).unwrap();
    assert_eq!(summary.samples, rows);
    w.finish().unwrap()
}

#[test]
fn threaded_writer_writes_the_inline_bytes_over_three_and_a_half_batches() {
    let rows = BATCH_ROWS * 7 / 2;
    let inline = inline_bytes(rows);
    assert_eq!(inline.iter().filter(|&&b| b == b'\n').count(), rows + 1);
    assert!(threaded_bytes(rows, BATCH_ROWS) == inline);
    // Small batches: many hand-overs, the writer thread behind or ahead by turns.
    assert!(threaded_bytes(rows, 5) == inline);
}

#[test]
fn design_simulate_writes_the_inline_bytes() {
    let dir = std::env::temp_dir().join(format!("flexarm-writer-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (ctl_bin, csv) = (dir.join("ctl1.bin"), dir.join("run.csv"));
    ctl::save(&ctl_bin, art_1dof()).unwrap();
    let rows = BATCH_ROWS * 7 / 2;
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_design"))
        .arg("simulate")
        .arg(cfg("rig1dof-horizontal.toml"))
        .arg("--controller")
        .arg(&ctl_bin)
        .args(["--reference", "step:0.5@0.1", "--seed", "7", "--duration"])
        .arg((rows as f64 * art_1dof().ts).to_string())
        .arg("-o")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(status.status.success(), "{status:?}");
    assert!(std::fs::read(&csv).unwrap() == inline_bytes(rows));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A disk that fills up after `left` bytes (or, with `panic`, a writer that panics there).
#[derive(Debug)]
struct FullAfter {
    left: usize,
    panic: bool,
}

impl Write for FullAfter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.left == 0 {
            assert!(!self.panic, "test writer panics at the full disk");
            return Err(io::Error::new(io::ErrorKind::StorageFull, "test disk full"));
        }
        let n = buf.len().min(self.left);
        self.left -= n;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Counts the rows `simulate` hands over before it stops.
struct Counting<S> {
    inner: S,
    rows: usize,
}

impl<S: RowSink> RowSink for Counting<S> {
    fn push(&mut self, row: &RunRow) -> Result<(), SimError> {
        self.rows += 1;
        self.inner.push(row)
    }
    fn schema(&self) -> &RunSchema {
        self.inner.schema()
    }
}

/// Simulates 1000 s (a million rows) into a writer that fails after `bytes`; returns the error
/// and the rows handed over.
fn fail_after(bytes: usize, panic: bool, batch_rows: usize) -> (SimError, usize) {
    let out = FullAfter { left: bytes, panic };
    let mut sink = Counting {
        inner: WriterThread::with_batch_rows(writer(out), batch_rows).unwrap(),
        rows: 0,
    };
    let spec = SimSpec::new(1000.0, 7);
    let err = simulate(&rig(), art_1dof(), reference(), &spec, &mut sink).unwrap_err();
    (err, sink.rows)
}

#[test]
fn a_full_disk_on_the_writer_thread_stops_the_simulation_with_its_error() {
    let batch = 16;
    let (err, rows) = fail_after(inline_bytes(100).len(), false, batch);
    assert!(
        matches!(&err, SimError::Run(RunError::Io { source, .. }) if source.kind() == io::ErrorKind::StorageFull),
        "{err:?}"
    );
    assert!(err.to_string().contains("test disk full"), "{err}");
    // Row 101 fails. Stopped at once: the failing batch, the two in flight and the one being
    // filled at most.
    assert!(rows <= 101 + 4 * batch, "{rows} rows handed over");
}

#[test]
fn a_panic_on_the_writer_thread_is_an_error_not_a_hang() {
    let (err, rows) = fail_after(inline_bytes(100).len(), true, 16);
    assert!(
        matches!(&err, SimError::WriterPanicked(m) if m.contains("test writer panics")),
        "{err:?}"
    );
    assert!(rows <= 101 + 4 * 16, "{rows} rows handed over");
}

#[test]
fn a_failure_in_the_last_partial_batch_is_returned_by_finish() {
    let out = FullAfter {
        left: inline_bytes(3).len(),
        panic: false,
    };
    let mut w = WriterThread::with_batch_rows(writer(out), 16).unwrap();
    simulate(&rig(), art_1dof(), reference(), &spec(10), &mut w).unwrap();
    let err = w.finish().unwrap_err();
    assert!(err.to_string().contains("test disk full"), "{err}");
}

#[test]
fn a_row_of_the_wrong_shape_is_refused_before_the_batch() {
    let mut w = WriterThread::spawn(writer(Vec::new())).unwrap();
    let row = RunRow {
        t: 0.0,
        refs: &[0.0, 0.0],
        unshaped: &[],
        y: &[],
        u: &[],
        xhat: &[],
        yc: &[],
        truth: &[],
        sched: &[],
        fault: 0,
        payload_est: 0.0,
        payload_conf: 0.0,
    };
    let err = w.push(&row).unwrap_err();
    assert!(
        matches!(err, SimError::Run(RunError::RowShape { group: "refs", .. })),
        "{err:?}"
    );
    let header = w.finish().unwrap();
    assert_eq!(header, writer(Vec::new()).into_inner().unwrap());
}

#[test]
fn design_simulate_to_a_full_disk_fails_with_exit_2() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("flexarm-writer-full-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ctl_bin = dir.join("ctl1.bin");
    ctl::save(&ctl_bin, art_1dof()).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_design"))
        .arg("simulate")
        .arg(cfg("rig1dof-horizontal.toml"))
        .arg("--controller")
        .arg(&ctl_bin)
        .args(["--duration", "1000", "-o", "/dev/full"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
