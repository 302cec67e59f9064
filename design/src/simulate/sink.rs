//! Where [`super::simulate`] puts its rows: a [`RunWriter`] on the simulation thread (in memory,
//! for evaluation and tests), or a [`super::WriterThread`] that formats and writes them on its
//! own thread (the `design simulate` file, where the CSV is a sixth of a sample's work).

use super::SimError;
use crate::run::{RunRow, RunSchema, RunWriter};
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
