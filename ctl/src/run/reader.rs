//! Reading a run file into columns.

use super::RunError;
use super::schema::{Column, Role, RunSchema};
use std::collections::{HashMap, HashSet};
use std::path::Path;

/// A run read from a file: the schema and every column's samples, in file order.
#[derive(Debug, Clone)]
pub struct Run {
    /// Where it came from (for messages and legends).
    pub path: String,
    pub schema: RunSchema,
    /// The columns in file order.
    pub columns: Vec<Column>,
    /// `data[c][k]`: sample k of column c.
    pub data: Vec<Vec<f64>>,
    /// The last line, when [`Run::read`] left it out because it has no end of line: a row the
    /// writer never finished (a logger killed, a full disk). Callers warn with it.
    pub cut: Option<CutRow>,
    index: HashMap<String, usize>,
}

/// A last line without its newline, left out of a [`Run`] (see [`Run::read`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CutRow {
    /// Its line number (the header is line 1).
    pub line: usize,
    /// Its length, bytes.
    pub bytes: usize,
}

impl CutRow {
    /// The warning to print: file, line and what was kept.
    pub fn warning(&self, path: &str, rows: usize) -> String {
        format!(
            "{path}: line {} ({} bytes) has no end of line, a row cut short (a logger killed or a full disk?): read the {rows} whole rows before it",
            self.line, self.bytes
        )
    }
}

impl Run {
    /// Read and parse a run file. Every row a writer finishes ends with a newline, so a last
    /// data line without one is a row cut short (the writer killed, the disk full): it is left
    /// out and named in [`Run::cut`], and the whole rows before it are read.
    pub fn read(path: &Path) -> Result<Run, RunError> {
        let p = path.display().to_string();
        let text = model::files::read_bounded_string(path, model::files::MAX_RUN_BYTES, "run file")
            .map_err(|e| RunError::Io {
                path: p.clone(),
                source: std::io::Error::other(e.detail()),
            })?;
        Run::parse_whole_rows(&text, &p)
    }

    /// [`Run::parse`] of the text up to its last newline, with a last line that has none (and
    /// is not the header) left out and reported in [`Run::cut`].
    pub fn parse_whole_rows(text: &str, path: &str) -> Result<Run, RunError> {
        let whole = text.rfind('\n').map_or(0, |i| i + 1);
        let tail = &text[whole..];
        let head = &text[..whole];
        let header_seen = head
            .lines()
            .any(|l| !l.trim().is_empty() && !l.starts_with('#'));
        if tail.trim().is_empty() || !header_seen {
            return Run::parse(text, path);
        }
        let mut run = Run::parse(head, path)?;
        run.cut = Some(CutRow {
            line: head.lines().count() + 1,
            bytes: tail.len(),
        });
        Ok(run)
    }

    /// Parse the text of a run file; `path` is used in messages. Lines starting with `#` and
    /// blank lines are skipped (they still count in line numbers).
    pub fn parse(text: &str, path: &str) -> Result<Run, RunError> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
        let (_, header) = lines
            .next()
            .ok_or_else(|| RunError::Empty { path: path.into() })?;
        let (schema, columns) = header_columns(header, path)?;
        let t_col = columns
            .iter()
            .position(|c| c.role == Role::Time)
            .unwrap_or(0);
        let mut data = vec![Vec::new(); columns.len()];
        for (line, row) in lines {
            let n = row.split(',').count();
            if n != columns.len() {
                return Err(RunError::Ragged {
                    path: path.into(),
                    line,
                    found: n,
                    expected: columns.len(),
                });
            }
            for (c, cell) in row.split(',').enumerate() {
                let v: f64 = cell.trim().parse().map_err(|_| RunError::NotANumber {
                    path: path.into(),
                    line,
                    column: c + 1,
                    name: columns[c].name.clone(),
                    value: model::files::cut(cell.trim(), model::files::QUOTE_CHARS).into_owned(),
                })?;
                data[c].push(v);
            }
            let t = &data[t_col];
            // `<=` would let NaN through.
            if let [.., prev, last] = t[..]
                && last.partial_cmp(&prev) != Some(std::cmp::Ordering::Greater)
            {
                return Err(RunError::TimeNotIncreasing {
                    path: path.into(),
                    line,
                    t: last,
                    prev,
                });
            }
        }
        let index = columns
            .iter()
            .enumerate()
            .map(|(c, col)| (col.name.clone(), c))
            .collect();
        Ok(Run {
            path: path.into(),
            schema,
            columns,
            data,
            cut: None,
            index,
        })
    }

    /// A run from its schema and its samples, column by column in [`RunSchema::columns`]'
    /// order: what [`Run::parse`] gives for the file a [`super::RunWriter`] writes of them (its
    /// numbers read back bit for bit), without formatting and parsing the text. Refused with
    /// [`RunError::RowShape`] when the columns are not the schema's or not all of one length.
    pub fn from_columns(
        schema: RunSchema,
        data: Vec<Vec<f64>>,
        path: &str,
    ) -> Result<Run, RunError> {
        let columns = schema.columns();
        if data.len() != columns.len() {
            return Err(RunError::RowShape {
                group: "columns",
                found: data.len(),
                expected: columns.len(),
            });
        }
        let n = data.first().map_or(0, Vec::len);
        if let Some(short) = data.iter().find(|c| c.len() != n) {
            return Err(RunError::RowShape {
                group: "samples of a column",
                found: short.len(),
                expected: n,
            });
        }
        let index = columns
            .iter()
            .enumerate()
            .map(|(c, col)| (col.name.clone(), c))
            .collect();
        Ok(Run {
            path: path.into(),
            schema,
            columns,
            data,
            cut: None,
            index,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The samples of the column with this full header name (`"u_motor1"`), if present.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.index.get(name).map(|&c| self.data[c].as_slice())
    }

    /// The column of this role, if present.
    pub fn by_role(&self, role: Role) -> Option<(&Column, &[f64])> {
        self.columns
            .iter()
            .position(|c| c.role == role)
            .map(|c| (&self.columns[c], self.data[c].as_slice()))
    }

    /// Time, s.
    pub fn time(&self) -> &[f64] {
        self.by_role(Role::Time).map_or(&[], |(_, d)| d)
    }
}

impl RunSchema {
    /// The schema of a header row that [`RunSchema::header`] wrote (what `rtd-log` receives
    /// from the daemon). Stricter than [`Run::parse`]: the columns must be in the writer's
    /// order, so that a signal name that looks like another group's (a measurement `u_x`)
    /// is refused instead of silently moving to that group.
    pub fn from_header(header: &str, path: &str) -> Result<RunSchema, RunError> {
        let header = header.trim_end_matches(['\r', '\n']);
        let (schema, columns) = header_columns(header, path)?;
        let canonical = schema.columns();
        for (c, (found, expected)) in columns.iter().zip(&canonical).enumerate() {
            if found.name != expected.name || found.unit != expected.unit {
                return Err(RunError::NotCanonical {
                    path: path.into(),
                    column: c + 1,
                    found: format!("{} [{}]", found.name, found.unit),
                    expected: format!("{} [{}]", expected.name, expected.unit),
                });
            }
        }
        Ok(schema)
    }
}

/// Parse and classify a header row, refusing duplicate names.
fn header_columns(header: &str, path: &str) -> Result<(RunSchema, Vec<Column>), RunError> {
    let cells = parse_header(header, path)?;
    let (schema, roles) = RunSchema::classify(&cells, path)?;
    let mut seen = HashSet::with_capacity(cells.len());
    for (c, (name, _)) in cells.iter().enumerate() {
        if !seen.insert(name.as_str()) {
            return Err(RunError::Duplicate {
                path: path.into(),
                column: c + 1,
                name: name.clone(),
            });
        }
    }
    let columns = cells
        .into_iter()
        .zip(roles)
        .map(|((name, unit), role)| Column { name, unit, role })
        .collect();
    Ok((schema, columns))
}

fn parse_header(header: &str, path: &str) -> Result<Vec<(String, String)>, RunError> {
    header
        .split(',')
        .enumerate()
        .map(|(c, cell)| {
            let cell = cell.trim();
            // The first cell decides whether this is a run file at all: if not, nothing of the
            // line is quoted (`design evaluate /etc/shadow` must not print its first line).
            let bad = || match c {
                0 => RunError::NotARunFile { path: path.into() },
                _ => RunError::BadHeader {
                    path: path.into(),
                    column: c + 1,
                    cell: model::files::cut(cell, model::files::QUOTE_CHARS).into_owned(),
                },
            };
            let inner = cell.strip_suffix(']').ok_or_else(bad)?;
            let open = inner.rfind('[').ok_or_else(bad)?;
            let name = inner[..open].trim();
            let unit = inner[open + 1..].trim();
            if name.is_empty() || unit.is_empty() || name.contains(char::is_whitespace) {
                return Err(bad());
            }
            Ok((name.to_string(), unit.to_string()))
        })
        .collect()
}
