//! Replay: a logged run through the controller again, offline, compared bit for bit.
//!
//! The run's measurements, its loop states and the commands the loop applied go through
//! [`ctl::Runner`], the code `rtd`'s loop runs (`rtd::looping::CtlLaw`), set up as the run file's
//! `#replay.` lines say (reference, feedforward, guards); every sample's logged inputs,
//! reference, estimate, controlled outputs, scheduling point, fault word and payload estimate
//! are compared with what it computes, as the bits of the `f64`s (the files hold shortest
//! round-trip text, so they read back exactly). Replay mirrors one cycle of the loop:
//!
//! ```text
//! commands applied at this sample → start (the first running sample) → step (running samples,
//! and a final `fault` sample whose fault is the controller's) → what the loop publishes
//! ```
//!
//! ```no_run
//! # fn demo(a: &ctl::Artifact) -> Result<(), Box<dyn std::error::Error>> {
//! let input = design::replay::ReplayInput::read("run.csv".as_ref(), None)?;
//! match design::replay::replay(a, &input)? {
//!     design::replay::Outcome::Identical { samples } => println!("bit-identical over {samples}"),
//!     design::replay::Outcome::Diverged(d) => println!("{d}"),
//! }
//! # Ok(()) }
//! ```

mod input;

pub use input::{Applied, ReplayInput, ReplayInputError, events_path, parse_applied};

use ctl::run::{Role, artifact_digest};
use ctl::{Artifact, Reference, ReferenceContext, Runner};

/// Controller fault bits (`ctl::fault_bits`); the daemon's own start at bit 16.
const CONTROLLER_FAULTS: u32 = 0xffff;

/// The first sample where the log and the replay differ.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Divergence {
    /// Row of the file (0 = first data row) and the loop's sample number.
    pub row: usize,
    pub seq: u64,
    pub t: f64,
    /// The column's header name.
    pub signal: String,
    pub logged: f64,
    pub computed: f64,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "diverges at sample {} (row {}, t = {} s): {} logged {:?}, computed {:?}",
            self.seq, self.row, self.t, self.signal, self.logged, self.computed
        )
    }
}

/// What replay found.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Identical { samples: usize },
    Diverged(Divergence),
}

/// Why a run cannot be replayed with this controller.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(
        "{path} was logged with controller {logged}, this one is {given}: another controller \
         (replay needs the artifact that ran)"
    )]
    OtherController {
        path: String,
        logged: String,
        given: String,
    },
    #[error("{path}: {what}")]
    Unreplayable { path: String, what: String },
    #[error("{path}: setting up the controller as the run did: {source}")]
    Setup {
        path: String,
        #[source]
        source: ctl::CtlError,
    },
}

/// The loop state of a row (the name `rtd-log` writes), `running` when the file has none.
fn state_of(input: &ReplayInput, row: usize) -> &str {
    match &input.notes.state {
        Some(s) => s.get(row).map_or("running", String::as_str),
        None => "running",
    }
}

/// The sample number of a row: its `#seq`, or the row itself without them.
fn seq_of(input: &ReplayInput, row: usize) -> u64 {
    match &input.notes.seq {
        Some(s) => s[row],
        None => row as u64,
    }
}

/// Builds the runner as the run's `#replay.` lines say.
fn runner_for(a: &Artifact, input: &ReplayInput) -> Result<Runner, ReplayError> {
    let path = input.run.path.clone();
    let setup_err = |source| ReplayError::Setup {
        path: path.clone(),
        source,
    };
    let s = &input.setup;
    let ctx = ReferenceContext {
        accel_max: s.accel_max.clone(),
        ..ReferenceContext::from_artifact(a)
    };
    let reference = Reference::parse(&s.reference, &ctx).map_err(setup_err)?;
    let mut runner = Runner::new(a, reference).map_err(setup_err)?;
    runner.set_guards(&s.guards).map_err(setup_err)?;
    if let Some(f) = s.feedforward {
        runner.set_feedforward(f).map_err(setup_err)?;
    }
    Ok(runner)
}

/// Checks that the run is this controller's and that its rows can be replayed in order.
fn check(a: &Artifact, input: &ReplayInput) -> Result<(), ReplayError> {
    let path = input.run.path.clone();
    let unreplayable = |what: String| ReplayError::Unreplayable {
        path: path.clone(),
        what,
    };
    let given = artifact_digest(a).map_err(|source| ReplayError::Setup {
        path: path.clone(),
        source,
    })?;
    if given != input.setup.artifact {
        return Err(ReplayError::OtherController {
            path: path.clone(),
            logged: input.setup.artifact.clone(),
            given,
        });
    }
    let mine = ctl::run::RunSchema::from_artifact(a);
    let s = &input.run.schema;
    if (
        &s.measurements,
        &s.inputs,
        &s.states,
        &s.controlled,
        &s.sched,
    ) != (
        &mine.measurements,
        &mine.inputs,
        &mine.states,
        &mine.controlled,
        &mine.sched,
    ) {
        return Err(unreplayable(format!(
            "its columns are not this controller's (expected {})",
            mine.header()
        )));
    }
    if let Some(seq) = &input.notes.seq {
        if seq.first().is_some_and(|&s| s != 0) {
            return Err(unreplayable(format!(
                "the log starts at sample {}: the controller's state before it is unknown",
                seq[0]
            )));
        }
        if let Some(k) = (1..seq.len()).find(|&k| seq[k] != seq[k - 1] + 1) {
            return Err(unreplayable(format!(
                "the log lost samples {}..{} (before row {k}): the controller's state after \
                 them is unknown",
                seq[k - 1] + 1,
                seq[k] - 1
            )));
        }
    }
    Ok(())
}

/// The controller time the loop passed for a row's `t`: `t_ns / 1e9` is written, the loop
/// computed `ctl::runner::controller_time(t_ns)`.
fn controller_time(t: f64) -> Option<f64> {
    let t_ns = (t * 1e9).round();
    if !(0.0..9e15).contains(&t_ns) {
        return None;
    }
    let t_ns = t_ns as u64;
    (t_ns as f64 / 1e9 == t).then(|| ctl::runner::controller_time(t_ns))
}

/// Replays `input` through `a`: the first divergence, or how many samples were identical.
pub fn replay(a: &Artifact, input: &ReplayInput) -> Result<Outcome, ReplayError> {
    check(a, input)?;
    let mut runner = runner_for(a, input)?;
    let run = &input.run;
    let (ny, nu) = (a.measurements.len(), a.inputs.len());
    let mut y = vec![0.0; ny];
    let mut u = vec![0.0; nu];
    let mut commands = input.commands.iter().peekable();
    let mut running = false;
    let col = |role: Role| run.columns.iter().position(|c| c.role == role);
    let y_cols: Vec<usize> = (0..ny)
        .map(|i| col(Role::Measurement(i)).expect("checked schema"))
        .collect();
    let fault_col = col(Role::Fault).expect("required column");
    let t_col = col(Role::Time).expect("required column");
    for row in 0..run.len() {
        let seq = seq_of(input, row);
        let t = run.data[t_col][row];
        for (k, &c) in y_cols.iter().enumerate() {
            y[k] = run.data[c][row];
        }
        while let Some((_, cmd)) = commands.next_if(|(s, _)| *s == seq) {
            // As rtd's CtlLaw::command; a refused one changes nothing there either.
            let _ = match cmd {
                Applied::Reference(r) => runner.set_target(r),
                Applied::PayloadOverride(kg) => runner.controller_mut().set_payload(*kg),
                Applied::PayloadRelease => {
                    runner.controller_mut().release_payload();
                    Ok(())
                }
            };
        }
        let state = state_of(input, row);
        let logged_fault = run.data[fault_col][row] as u32;
        let steps = state == "running"
            || (state == "fault" && logged_fault & CONTROLLER_FAULTS != 0 && running);
        let mut fault = if state == "running" { 0 } else { logged_fault };
        u.fill(0.0);
        if steps {
            if !running {
                runner.start(&y);
                running = true;
            }
            let tc = controller_time(t).ok_or_else(|| ReplayError::Unreplayable {
                path: run.path.clone(),
                what: format!(
                    "row {row}: t = {t} s is not a whole number of nanoseconds as rtd-log \
                     writes it"
                ),
            })?;
            if let Err(f) = runner.step(tc, &y, &mut u) {
                // The loop publishes the fault's bit with the daemon's own (safe output …).
                fault = f.bit() | (logged_fault & !CONTROLLER_FAULTS);
                u.fill(0.0);
            }
        }
        if let Some(d) = compare(&runner, input, row, seq, &u, fault) {
            return Ok(Outcome::Diverged(d));
        }
    }
    Ok(Outcome::Identical { samples: run.len() })
}

/// The first column of `row` whose logged value is not what the loop would have published.
fn compare(
    runner: &Runner,
    input: &ReplayInput,
    row: usize,
    seq: u64,
    u: &[f64],
    fault: u32,
) -> Option<Divergence> {
    let ctl = runner.controller();
    let run = &input.run;
    let mut t = 0.0;
    for (c, column) in run.columns.iter().enumerate() {
        let computed = match column.role {
            Role::Ref(j) => runner.reference()[j],
            Role::Unshaped(j) => runner.reference_unshaped()[j],
            Role::Input(i) => u[i],
            Role::State(i) => ctl.estimate()[i],
            Role::Controlled(i) => ctl.controlled()[i],
            Role::Sched(i) => ctl.scheduling_point()[i],
            Role::Fault => fault as f64,
            Role::PayloadEst => ctl.payload_estimate(),
            Role::PayloadConf => ctl.payload_confidence(),
            Role::Time => {
                t = run.data[c][row];
                continue;
            }
            // Inputs to the replay, or what only the plant knows.
            Role::Measurement(_) | Role::Truth(_) => continue,
        };
        let logged = run.data[c][row];
        if logged.to_bits() != computed.to_bits() {
            return Some(Divergence {
                row,
                seq,
                t,
                signal: column.name.clone(),
                logged,
                computed,
            });
        }
    }
    None
}
