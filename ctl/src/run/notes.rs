//! What a run file says beyond its columns, in `#` lines (which every reader skips, so a file
//! with them reads as before, and a file without them still reads): enough for `design replay`
//! to run the same controller over the same samples again.
//!
//! ```text
//! #replay.artifact 3f2a9c01          CRC-32C of the controller's bytes (ctl::to_bytes)
//! #replay.reference seq:hold;r2r:…   the reference spec the run was started with
//! #replay.feedforward model          or `default` (the artifact's own choice)
//! #replay.accel_max 20 20            the rig's move limit the spec was planned with (or `none`)
//! #replay.guards.reference_margin 0.1 …   the guards the run had, one line per field
//! #seq 0                             before the first row, and before any row after a gap
//! #state running                     before a row whose loop state differs from the row before
//! ```
//!
//! The `#replay.` lines follow the header; `rtd` publishes them with it and `rtd-log` copies
//! them. Numbers use Rust's shortest round-trip text, so they read back bit for bit.

use crate::guard::GuardLimits;
use crate::{Artifact, CtlError, Feedforward};

/// The `#replay.` prefix.
pub const REPLAY: &str = "replay.";

/// How the controller of a run was set up: what [`crate::Runner`] needs besides the artifact.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplaySetup {
    /// [`artifact_digest`] of the controller that ran.
    pub artifact: String,
    pub reference: String,
    /// `None`: the artifact's default ([`crate::Runner::new`]).
    pub feedforward: Option<Feedforward>,
    /// The acceleration limit of [`crate::ReferenceContext::accel_max`].
    pub accel_max: Option<Vec<f64>>,
    pub guards: GuardLimits,
}

/// The CRC-32C of the artifact's canonical bytes, 8 hex digits: which controller ran.
pub fn artifact_digest(a: &Artifact) -> Result<String, CtlError> {
    let bytes = crate::format::to_bytes_unvalidated(a)?;
    Ok(format!("{:08x}", crc32c::crc32c(&bytes)))
}

fn floats(v: &[f64]) -> String {
    v.iter().map(f64::to_string).collect::<Vec<_>>().join(" ")
}

impl ReplaySetup {
    /// The `#` lines (without the `#`), in file order. A reference spec with a line break
    /// cannot be a line: it is left out, and replay says so.
    pub fn lines(&self) -> Vec<String> {
        let g = &self.guards;
        let mut out = vec![format!("{REPLAY}artifact {}", self.artifact)];
        if !self.reference.contains(['\n', '\r']) {
            out.push(format!("{REPLAY}reference {}", self.reference));
        }
        let ff = self.feedforward.map_or("default", Feedforward::name);
        out.push(format!("{REPLAY}feedforward {ff}"));
        let accel = self.accel_max.as_deref().map_or("none".into(), floats);
        out.push(format!("{REPLAY}accel_max {accel}"));
        for (k, v) in [
            ("reference_margin", floats(&g.reference_margin)),
            ("following_error_max", floats(&g.following_error_max)),
            ("following_error_time", g.following_error_time.to_string()),
            ("divergence_time", g.divergence_time.to_string()),
            ("divergence_growth", g.divergence_growth.to_string()),
        ] {
            out.push(format!("{REPLAY}guards.{k} {v}"));
        }
        out
    }

    /// Reads the `#replay.` lines (without the `#`). `Err` names the first key missing or
    /// unreadable: what an older file lacks.
    pub fn parse(lines: &[String]) -> Result<ReplaySetup, String> {
        let get = |key: &str| -> Result<&str, String> {
            lines
                .iter()
                .find_map(|l| {
                    let rest = l.strip_prefix(REPLAY)?.strip_prefix(key)?;
                    rest.strip_prefix(' ').or((rest.is_empty()).then_some(""))
                })
                .ok_or_else(|| format!("#{REPLAY}{key}"))
        };
        let bad = |key: &str, v: &str| format!("#{REPLAY}{key} {v:?} (unreadable)");
        let list = |key: &str| -> Result<Vec<f64>, String> {
            let v = get(key)?;
            v.split_whitespace()
                .map(|x| x.parse::<f64>().map_err(|_| bad(key, v)))
                .collect()
        };
        let one = |key: &str| -> Result<f64, String> {
            let v = get(key)?;
            v.trim().parse::<f64>().map_err(|_| bad(key, v))
        };
        let artifact = get("artifact")?.trim().to_string();
        let reference = get("reference")?.to_string();
        let feedforward = match get("feedforward")? {
            "default" => None,
            f => Some(f.parse().map_err(|_| bad("feedforward", f))?),
        };
        let accel_max = match get("accel_max")? {
            "none" => None,
            _ => Some(list("accel_max")?),
        };
        Ok(ReplaySetup {
            artifact,
            reference,
            feedforward,
            accel_max,
            guards: GuardLimits {
                reference_margin: list("guards.reference_margin")?,
                following_error_max: list("guards.following_error_max")?,
                following_error_time: one("guards.following_error_time")?,
                divergence_time: one("guards.divergence_time")?,
                divergence_growth: one("guards.divergence_growth")?,
            },
        })
    }
}

/// The `#` lines of a run file, and the sequence number and loop state they give every row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Notes {
    /// The `#replay.…` lines, without the `#`.
    pub replay: Vec<String>,
    /// Every row's sequence number; `None` when the file has no `#seq` line (row k is then
    /// sample k: a simulated run, or a log written before these lines existed).
    pub seq: Option<Vec<u64>>,
    /// Every row's loop state name (`running`, `safe` …); `None` without `#state` lines.
    pub state: Option<Vec<String>>,
}

/// Reads the notes of a run file's text; rows are counted as [`super::Run::parse`] counts them
/// (the first non-blank, non-`#` line is the header). `Err` names a bad `#seq` line.
pub fn scan(text: &str) -> Result<Notes, String> {
    let mut notes = Notes::default();
    let mut header = false;
    let mut rows = 0usize;
    let (mut seq, mut state) = (Vec::new(), Vec::new());
    let (mut next_seq, mut cur_state): (Option<u64>, Option<String>) = (None, None);
    for (i, line) in text.lines().enumerate() {
        let line = line.trim_end_matches('\r');
        if let Some(c) = line.strip_prefix('#') {
            if let Some(v) = c.strip_prefix("seq ") {
                let n = v
                    .trim()
                    .parse::<u64>()
                    .map_err(|_| format!("line {}: `#seq {v}` is not a sequence number", i + 1))?;
                next_seq = Some(n);
            } else if let Some(v) = c.strip_prefix("state ") {
                cur_state = Some(v.trim().to_string());
            } else if c.starts_with(REPLAY) {
                notes.replay.push(c.to_string());
            }
            continue;
        }
        if line.trim().is_empty() {
            continue;
        }
        if !header {
            header = true;
            continue;
        }
        if let Some(n) = next_seq {
            if seq.len() < rows {
                return Err(format!(
                    "line {}: a `#seq` line after {rows} rows without one",
                    i + 1
                ));
            }
            seq.push(n);
            next_seq = Some(n + 1);
        }
        if let Some(s) = &cur_state {
            state.resize(rows, String::new());
            state.push(s.clone());
        }
        rows += 1;
    }
    notes.seq = (!seq.is_empty()).then_some(seq);
    notes.state = (!state.is_empty()).then_some(state);
    Ok(notes)
}

/// Writes the `#seq`/`#state` lines a logger owes before a row: tracks the previous row.
#[derive(Debug, Clone, Default)]
pub struct RowNotes {
    next_seq: Option<u64>,
    state: Option<u8>,
}

impl RowNotes {
    /// The lines (without `#`) to write before the row of sample `seq` in loop state `state`
    /// (`name` its name), at most two.
    pub fn before(&mut self, seq: u64, state: u8, name: &str) -> [Option<String>; 2] {
        let s = (self.next_seq != Some(seq)).then(|| format!("seq {seq}"));
        self.next_seq = Some(seq + 1);
        let st = (self.state != Some(state)).then(|| format!("state {name}"));
        self.state = Some(state);
        [s, st]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> ReplaySetup {
        ReplaySetup {
            artifact: "0badc0de".into(),
            reference: "seq:hold;r2r:0.5,0.55@0.5".into(),
            feedforward: Some(Feedforward::Zvd),
            accel_max: Some(vec![0.1 + 0.2, 1e-300]),
            guards: GuardLimits {
                reference_margin: vec![std::f64::consts::PI / 7.0, 0.3],
                following_error_max: vec![f64::INFINITY, 1.0 / 3.0],
                following_error_time: 0.02,
                divergence_time: 5e-324,
                divergence_growth: 0.15000000000000002,
            },
        }
    }

    #[test]
    fn the_setup_reads_back_bit_for_bit() {
        let s = setup();
        let back = ReplaySetup::parse(&s.lines()).unwrap();
        assert_eq!(back, s);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(back.accel_max.as_deref().unwrap()),
            bits(s.accel_max.as_deref().unwrap())
        );
        let default = ReplaySetup {
            feedforward: None,
            accel_max: None,
            ..s
        };
        assert_eq!(ReplaySetup::parse(&default.lines()).unwrap(), default);
    }

    #[test]
    fn a_missing_line_is_named() {
        let mut lines = setup().lines();
        lines.retain(|l| !l.contains("divergence_time"));
        let e = ReplaySetup::parse(&lines).unwrap_err();
        assert_eq!(e, "#replay.guards.divergence_time");
        let mut lines = setup().lines();
        lines[0] = "replay.artifact".into();
        lines.retain(|l| !l.starts_with("replay.reference"));
        assert_eq!(ReplaySetup::parse(&lines).unwrap_err(), "#replay.reference");
    }

    #[test]
    fn rows_get_their_sequence_and_state() {
        let mut rn = RowNotes::default();
        let mut text = String::from("t [s],x [1]\n#replay.artifact 1\n");
        for (seq, state, name) in [(0, 2, "running"), (1, 2, "running"), (5, 2, "running")]
            .into_iter()
            .chain([(6, 4, "safe")])
        {
            for l in rn.before(seq, state, name).into_iter().flatten() {
                text.push_str(&format!("#{l}\n"));
            }
            text.push_str(&format!("{seq},0\n"));
        }
        let n = scan(&text).unwrap();
        assert_eq!(n.seq, Some(vec![0, 1, 5, 6]));
        assert_eq!(n.state.unwrap(), ["running", "running", "running", "safe"]);
        assert_eq!(n.replay, ["replay.artifact 1"]);
        assert_eq!(text.matches("#seq").count(), 2);
        let plain = scan("t [s],x [1]\n0,1\n1,2\n").unwrap();
        assert_eq!((plain.seq, plain.state), (None, None));
    }
}
