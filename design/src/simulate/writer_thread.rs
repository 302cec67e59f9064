//! A [`RowSink`] that formats and writes on a thread of its own, which owns the [`RunWriter`].
//!
//! The simulation thread only copies each row's numbers into a flat batch. Full batches go to the
//! writer over a bounded channel (the simulation waits when the writer falls behind, so memory
//! stays bounded) and come back empty to be reused: once the few buffers exist, nothing is
//! allocated. A writer that fails or panics drops its end of the channel, so the simulation's next
//! hand-over fails and returns the writer's own error instead of simulating on.

use super::SimError;
use super::sink::RowSink;
use crate::run::{RunError, RunRow, RunSchema, RunWriter};
use std::any::Any;
use std::io::Write;
use std::sync::mpsc::{Receiver, SyncSender, channel, sync_channel};
use std::thread::JoinHandle;

/// Rows per batch: enough that the hand-over costs nothing per row, few enough that a writer
/// failure stops a 1 kHz simulation within about a simulated second.
pub const BATCH_ROWS: usize = 1024;

/// Full batches that may wait for the writer before the simulation waits.
const IN_FLIGHT: usize = 2;

/// Where a row's values sit in its stretch of a batch: t, the eight groups of
/// [`RunRow::groups`], then the fault word, the payload estimate and its confidence.
#[derive(Debug, Clone, Copy)]
struct Layout {
    lens: [usize; 8],
}

impl Layout {
    fn row_len(&self) -> usize {
        1 + self.lens.iter().sum::<usize>() + 3
    }

    /// Appends `row`, whose groups have this layout's lengths ([`RunRow::check`]).
    fn push(&self, batch: &mut Vec<f64>, row: &RunRow) {
        batch.push(row.t);
        for values in row.groups() {
            batch.extend_from_slice(values);
        }
        // Every u32 is exact as an f64.
        batch.extend_from_slice(&[f64::from(row.fault), row.payload_est, row.payload_conf]);
    }

    /// The row stored in `flat` (one `row_len` stretch).
    fn row<'a>(&self, flat: &'a [f64]) -> RunRow<'a> {
        let (&t, mut rest) = flat.split_first().expect("a row starts with t");
        let [refs, unshaped, y, u, xhat, yc, truth, sched] = self.lens.map(|n| {
            let (values, tail) = rest.split_at(n);
            rest = tail;
            values
        });
        let &[fault, payload_est, payload_conf] = rest else {
            unreachable!("a row ends with the fault word and the payload estimate")
        };
        RunRow {
            t,
            refs,
            unshaped,
            y,
            u,
            xhat,
            yc,
            truth,
            sched,
            fault: fault as u32,
            payload_est,
            payload_conf,
        }
    }
}

/// Hands rows to a thread that writes them with a [`RunWriter`]; [`WriterThread::finish`]
/// writes the last rows and returns the writer's output. Dropped without `finish` (the
/// simulation failed), it still writes the rows pushed so far, as a dropped `BufWriter` would.
pub struct WriterThread<W> {
    schema: RunSchema,
    layout: Layout,
    /// Values in a full batch.
    batch_len: usize,
    batch: Vec<f64>,
    /// None once the writer is joined.
    full: Option<SyncSender<Vec<f64>>>,
    empty: Receiver<Vec<f64>>,
    thread: Option<JoinHandle<Result<W, RunError>>>,
}

impl<W: Write + Send + 'static> WriterThread<W> {
    /// Moves `writer` to a new thread, with batches of [`BATCH_ROWS`] rows.
    pub fn spawn(writer: RunWriter<W>) -> Result<Self, SimError> {
        Self::with_batch_rows(writer, BATCH_ROWS)
    }

    /// As [`WriterThread::spawn`], with batches of `rows` rows (at least 1).
    pub fn with_batch_rows(mut writer: RunWriter<W>, rows: usize) -> Result<Self, SimError> {
        let schema = writer.schema().clone();
        let layout = Layout {
            lens: schema.row_group_lens(),
        };
        let batch_len = rows.max(1) * layout.row_len();
        let (full, full_rx) = sync_channel::<Vec<f64>>(IN_FLIGHT);
        let (empty_tx, empty) = channel();
        let thread = std::thread::Builder::new()
            .name("run writer".into())
            .spawn(move || {
                // Ends when the simulation drops its sender; an error drops the receiver.
                for mut batch in full_rx {
                    for flat in batch.chunks_exact(layout.row_len()) {
                        writer.write_row(&layout.row(flat))?;
                    }
                    batch.clear();
                    // The simulation may have stopped: the buffer is then simply dropped.
                    let _ = empty_tx.send(batch);
                }
                writer.into_inner()
            })
            .map_err(|source| RunError::Io {
                path: "run writer thread".into(),
                source,
            })?;
        Ok(WriterThread {
            schema,
            layout,
            batch_len,
            batch: Vec::with_capacity(batch_len),
            full: Some(full),
            empty,
            thread: Some(thread),
        })
    }

    /// Writes the rows not yet handed over, waits for the writer and returns its output
    /// (flushed), or the first error the writer met.
    pub fn finish(mut self) -> Result<W, SimError> {
        if !self.batch.is_empty() {
            self.send()?;
        }
        self.join()
    }

    /// Hands the current batch over and takes an empty one (a returned buffer if there is one).
    fn send(&mut self) -> Result<(), SimError> {
        let next = self
            .empty
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(self.batch_len));
        let batch = std::mem::replace(&mut self.batch, next);
        if self.full.as_ref().is_some_and(|tx| tx.send(batch).is_ok()) {
            return Ok(());
        }
        // The writer has stopped: its error is the one to report.
        Err(self.join().err().unwrap_or(SimError::WriterStopped))
    }

    fn join(&mut self) -> Result<W, SimError> {
        // Closing the channel ends the writer's loop after the batches already sent.
        self.full = None;
        let thread = self.thread.take().ok_or(SimError::WriterStopped)?;
        match thread.join() {
            Ok(written) => Ok(written?),
            Err(panic) => Err(SimError::WriterPanicked(panic_message(&*panic))),
        }
    }
}

impl<W: Write + Send + 'static> RowSink for WriterThread<W> {
    fn push(&mut self, row: &RunRow) -> Result<(), SimError> {
        // Checked here: a row of the wrong shape would shift every row after it in the batch.
        row.check(&self.schema)?;
        self.layout.push(&mut self.batch, row);
        if self.batch.len() >= self.batch_len {
            self.send()?;
        }
        Ok(())
    }
    fn schema(&self) -> &RunSchema {
        &self.schema
    }
}

impl<W> Drop for WriterThread<W> {
    fn drop(&mut self) {
        if let Some(tx) = self.full.take() {
            if !self.batch.is_empty() {
                let _ = tx.send(std::mem::take(&mut self.batch));
            }
            drop(tx);
        }
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// The text of a panic's payload (`panic!` gives a `&str` or a `String`).
fn panic_message(payload: &(dyn Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}
