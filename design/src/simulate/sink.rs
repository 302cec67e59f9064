//! Where [`super::simulate`] puts its rows: a [`RunWriter`] on the simulation thread, a
//! [`super::WriterThread`] that formats and writes them on its own thread (the `design simulate`
//! file, where the CSV is a sixth of a sample's work), or a [`RunCollector`] that keeps them as
//! the columns of a [`Run`] (in memory, for evaluation, robustness and tuning).

use super::SimError;
use crate::run::{Run, RunError, RunRow, RunSchema, RunWriter};
use std::io::Write;

/// Takes one run row per sample, in order.
pub trait RowSink {
    fn push(&mut self, row: &RunRow) -> Result<(), SimError>;
    /// The columns the rows go to: the simulation fills the unshaped reference and the truth
    /// only when they are there.
    fn schema(&self) -> &RunSchema;
}

impl<W: Write> RowSink for RunWriter<W> {
    fn push(&mut self, row: &RunRow) -> Result<(), SimError> {
        Ok(self.write_row(row)?)
    }
    fn schema(&self) -> &RunSchema {
        RunWriter::schema(self)
    }
}

/// Keeps every row as the columns of a [`Run`]: the run that writing the file and reading it
/// back gives, bit for bit (the writer's numbers round-trip exactly), without the text.
pub struct RunCollector {
    schema: RunSchema,
    data: Vec<Vec<f64>>,
}

impl RunCollector {
    /// Room for `samples` rows of `schema`'s columns.
    pub fn new(schema: RunSchema, samples: usize) -> Self {
        let data = (0..schema.columns().len())
            .map(|_| Vec::with_capacity(samples))
            .collect();
        RunCollector { schema, data }
    }

    /// The run of the rows pushed so far; `path` names it in messages.
    pub fn into_run(self, path: &str) -> Result<Run, RunError> {
        Run::from_columns(self.schema, self.data, path)
    }
}

impl RowSink for RunCollector {
    fn push(&mut self, row: &RunRow) -> Result<(), SimError> {
        row.check(&self.schema)?;
        let values = std::iter::once(row.t)
            .chain(row.groups().into_iter().flatten().copied())
            // Every u32 is exact as an f64, as the file's integer reads back.
            .chain([f64::from(row.fault), row.payload_est, row.payload_conf]);
        for (column, v) in self.data.iter_mut().zip(values) {
            column.push(v);
        }
        Ok(())
    }
    fn schema(&self) -> &RunSchema {
        &self.schema
    }
}
