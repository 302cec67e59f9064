//! Writing a run file row by row.

use super::float::{push_f64, push_u32};
use super::{RunError, RunSchema};
use std::io::Write;

/// One sample of a run, borrowed from the simulator's or the logger's buffers.
#[derive(Debug, Clone, Copy)]
pub struct RunRow<'a> {
    pub t: f64,
    pub refs: &'a [f64],
    /// The references before the shaper: empty, or one per joint (see [`RunSchema::unshaped`]).
    pub unshaped: &'a [f64],
    pub y: &'a [f64],
    pub u: &'a [f64],
    pub xhat: &'a [f64],
    pub yc: &'a [f64],
    /// The plant's true values ([`RunSchema::truth`]); empty in a run of the rig.
    pub truth: &'a [f64],
    pub sched: &'a [f64],
    pub fault: u32,
    pub payload_est: f64,
    pub payload_conf: f64,
}

impl<'a> RunRow<'a> {
    /// The value groups in column order, after `t`.
    pub fn groups(&self) -> [&'a [f64]; 8] {
        [
            self.refs,
            self.unshaped,
            self.y,
            self.u,
            self.xhat,
            self.yc,
            self.truth,
            self.sched,
        ]
    }

    /// Every group has `schema`'s length ([`RunError::RowShape`] names the first that does not).
    pub fn check(&self, schema: &RunSchema) -> Result<(), RunError> {
        let expected = schema.row_group_lens();
        let names = [
            "refs",
            "unshaped refs",
            "measurements",
            "inputs",
            "estimated states",
            "controlled outputs",
            "true values",
            "scheduling point",
        ];
        for ((group, values), expected) in names.into_iter().zip(self.groups()).zip(expected) {
            if values.len() != expected {
                return Err(RunError::RowShape {
                    group,
                    found: values.len(),
                    expected,
                });
            }
        }
        Ok(())
    }
}

/// Writes the header on creation, then one line per [`RunRow`]. Floats use Rust's shortest
/// round-trip formatting (byte for byte what `{}` writes, produced by the faster
/// [`super::float::push_f64`]): deterministic and exact when read back.
pub struct RunWriter<W: Write> {
    out: W,
    schema: RunSchema,
    /// The row being formatted, reused: one `write_all` per row.
    line: Vec<u8>,
    rows: u64,
    comments: u64,
}

fn io(source: std::io::Error) -> RunError {
    RunError::Io {
        path: "run writer".into(),
        source,
    }
}

impl<W: Write> RunWriter<W> {
    pub fn new(mut out: W, schema: RunSchema) -> Result<Self, RunError> {
        writeln!(out, "{}", schema.header()).map_err(io)?;
        Ok(RunWriter {
            out,
            schema,
            line: Vec::with_capacity(1024),
            rows: 0,
            comments: 0,
        })
    }

    pub fn schema(&self) -> &RunSchema {
        &self.schema
    }

    /// The underlying writer (a logger's file, to flush it by time or read its counts).
    pub fn get_mut(&mut self) -> &mut W {
        &mut self.out
    }

    pub fn get_ref(&self) -> &W {
        &self.out
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// `#` lines written so far ([`RunWriter::comment`]).
    pub fn comments(&self) -> u64 {
        self.comments
    }

    /// Append a `#` line (every reader skips it; see [`super::notes`]). A line break in
    /// `text` is refused: it would start a line that is not a comment.
    pub fn comment(&mut self, text: &str) -> Result<(), RunError> {
        if text.contains(['\n', '\r']) {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "a run-file comment must be one line",
            )));
        }
        let line = &mut self.line;
        line.clear();
        line.push(b'#');
        line.extend_from_slice(text.as_bytes());
        line.push(b'\n');
        self.out.write_all(&self.line).map_err(io)?;
        self.comments += 1;
        Ok(())
    }

    /// Append one row; every group must have the schema's length.
    pub fn write_row(&mut self, row: &RunRow) -> Result<(), RunError> {
        row.check(&self.schema)?;
        let line = &mut self.line;
        line.clear();
        push_f64(line, row.t);
        for values in row.groups() {
            for &v in values {
                line.push(b',');
                push_f64(line, v);
            }
        }
        line.push(b',');
        push_u32(line, row.fault);
        line.push(b',');
        push_f64(line, row.payload_est);
        line.push(b',');
        push_f64(line, row.payload_conf);
        line.push(b'\n');
        self.out.write_all(&self.line).map_err(io)?;
        self.rows += 1;
        Ok(())
    }

    /// Flush what was written so far to the underlying writer.
    pub fn flush(&mut self) -> Result<(), RunError> {
        self.out.flush().map_err(io)
    }

    /// Flush and hand back the writer.
    pub fn into_inner(mut self) -> Result<W, RunError> {
        self.out.flush().map_err(io)?;
        Ok(self.out)
    }
}
