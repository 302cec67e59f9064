//! Where [`super::simulate`] puts its rows: a [`RunWriter`] on the simulation thread (in memory,
//! for evaluation and tests), or a [`super::WriterThread`] that formats and writes them on its
//! own thread (the `design simulate` file, where the CSV is a sixth of a sample's work).

use super::SimError;
use crate::run::{RunRow, RunWriter};
use std::io::Write;

/// Takes one run row per sample, in order.
pub trait RowSink {
    fn push(&mut self, row: &RunRow) -> Result<(), SimError>;
}

impl<W: Write> RowSink for RunWriter<W> {
    fn push(&mut self, row: &RunRow) -> Result<(), SimError> {
        Ok(self.write_row(row)?)
    }
}
