//! A reference table from CSV text: time, then one column per joint, linearly interpolated.

use super::spec::MAX_ABS;
use crate::error::CtlError;

/// Sampled reference r_j(t_k); held constant before the first and after the last time.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub joints: usize,
    pub times: Vec<f64>,
    /// Row-major: `values[k * joints + j]` is joint j at `times[k]`.
    pub values: Vec<f64>,
}

/// Most data rows of a table: 1000 s at 1 kHz (≈ 24 MB of samples for two joints). The file
/// itself is bounded before it is read ([`model::files::MAX_TABLE_BYTES`]).
pub const MAX_ROWS: usize = 1_000_000;

fn err(line: usize, message: String) -> CtlError {
    CtlError::Table { line, message }
}

impl Table {
    /// Parse CSV text. Blank lines and lines starting with `#` are skipped; a first line whose
    /// first field is not a number is a header. Numbers must be finite with |x| ≤ 1e6 (as in a
    /// spec); times strictly increasing.
    pub fn parse_csv(text: &str, joints: usize) -> Result<Table, CtlError> {
        let mut times = Vec::new();
        let mut values = Vec::new();
        let mut seen_data_or_header = false;
        for (i, raw) in text.lines().enumerate() {
            let line_no = i + 1;
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if !seen_data_or_header {
                seen_data_or_header = true;
                if fields[0].parse::<f64>().is_err() {
                    if fields.len() != joints + 1 {
                        return Err(err(
                            line_no,
                            format!(
                                "header has {} columns, expected {} (time and {joints} joint(s))",
                                fields.len(),
                                joints + 1
                            ),
                        ));
                    }
                    continue;
                }
            }
            if fields.len() != joints + 1 {
                return Err(err(
                    line_no,
                    format!(
                        "{} columns, expected {} (time and {joints} joint(s))",
                        fields.len(),
                        joints + 1
                    ),
                ));
            }
            let rows_before = times.len();
            if rows_before >= MAX_ROWS {
                return Err(err(
                    line_no,
                    format!("more than {MAX_ROWS} rows (the most a reference table may have)"),
                ));
            }
            for (col, f) in fields.iter().enumerate() {
                let v: f64 = f.parse().map_err(|_| {
                    // Quoted only once a row has parsed (the file is a table): the first row
                    // of a file that is not one (`table:/etc/shadow`) is not printed.
                    let what = if rows_before == 0 {
                        "is not a number (the cell is not quoted before a valid row)".to_string()
                    } else {
                        format!(
                            "{:?} is not a number",
                            model::files::cut(f, model::files::QUOTE_CHARS)
                        )
                    };
                    err(line_no, format!("column {}: {what}", col + 1))
                })?;
                // The spec grammar's bound: beyond it, v1 − v0 and t − t0 overflow and the
                // interpolation gives ±∞ or NaN (a `reference_spec` fuzz-check input; RELIABILITY.md).
                if !v.is_finite() {
                    return Err(err(
                        line_no,
                        format!("column {}: {v} is not finite", col + 1),
                    ));
                }
                if v.abs() > MAX_ABS {
                    return Err(err(
                        line_no,
                        format!("column {}: {v} is out of range (|x| ≤ {MAX_ABS})", col + 1),
                    ));
                }
                if col == 0 {
                    if let Some(&prev) = times.last()
                        && v <= prev
                    {
                        return Err(err(
                            line_no,
                            format!("time {v} s does not increase (previous {prev} s)"),
                        ));
                    }
                    times.push(v);
                } else {
                    values.push(v);
                }
            }
        }
        if times.is_empty() {
            return Err(err(0, "no data rows".to_string()));
        }
        Ok(Table {
            joints,
            times,
            values,
        })
    }

    /// The slope of the segment at t into `out` (one value per joint; 0 outside the table).
    pub fn slope(&self, t: f64, out: &mut [f64]) {
        let j = self.joints;
        let n = self.times.len();
        let k = self.times.partition_point(|&x| x <= t);
        for (c, o) in out.iter_mut().enumerate().take(j) {
            *o = if k == 0 || k >= n {
                0.0
            } else {
                let (t0, t1) = (self.times[k - 1], self.times[k]);
                (self.values[k * j + c] - self.values[(k - 1) * j + c]) / (t1 - t0)
            };
        }
    }

    /// Linear interpolation at t into `out` (one value per joint).
    pub fn sample(&self, t: f64, out: &mut [f64]) {
        let j = self.joints;
        let n = self.times.len();
        let k = self.times.partition_point(|&x| x <= t);
        for (c, o) in out.iter_mut().enumerate().take(j) {
            *o = if k == 0 {
                self.values[c]
            } else if k >= n {
                self.values[(n - 1) * j + c]
            } else {
                let (t0, t1) = (self.times[k - 1], self.times[k]);
                let (v0, v1) = (self.values[(k - 1) * j + c], self.values[k * j + c]);
                v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
            };
        }
    }
}
