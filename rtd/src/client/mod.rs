//! The daemon's command and event services as a client sees them: send a command and wait
//! (bounded) for its answer, read the rig's status, watch its events, reset its latch. An
//! ordinary process, never the real-time loop: everything here may allocate and sleep.
//!
//! Commands go on `flexarm/<rig>/command` (a stop on the `stop` service, whose publisher
//! budget is its own); the answer is the event carrying the command's id ([`pending`]).
//! Status comes from the newest sample (or state event) and the latch file: the daemon has no
//! status command. `rtd ctl` ([`command_line`]) is this module on the command line.

pub mod command_line;
pub mod pending;
mod ports;
mod session;

use crate::daemon::latch::{self, Latch, LatchError, ResetError};
use crate::telemetry::{Command, CommandKind, Event, MAX_J, TelemetryError};
use session::Session;
use std::path::PathBuf;
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

/// A command of the daemon, in a client's terms.
#[derive(Debug, Clone, PartialEq)]
pub enum CtlCommand {
    Start,
    Stop,
    /// Rad per joint.
    Reference(Vec<f64>),
    /// Kg.
    PayloadOverride(f64),
    PayloadRelease,
}

impl CtlCommand {
    pub fn kind(&self) -> CommandKind {
        match self {
            CtlCommand::Start => CommandKind::Start,
            CtlCommand::Stop => CommandKind::Stop,
            CtlCommand::Reference(_) => CommandKind::Reference,
            CtlCommand::PayloadOverride(_) => CommandKind::PayloadOverride,
            CtlCommand::PayloadRelease => CommandKind::PayloadRelease,
        }
    }

    /// The wire command; refuses what the daemon could only reject (a non-finite number, more
    /// joints than a sample carries), so that it is never sent.
    pub fn to_wire(&self, id: u32) -> Result<Command, ClientError> {
        let mut args = [0.0; crate::telemetry::sample::N_ARGS];
        match self {
            CtlCommand::Reference(r) => {
                if r.is_empty() || r.len() > MAX_J {
                    return Err(ClientError::BadInput(format!(
                        "a reference has 1 to {MAX_J} joint angles, got {}",
                        r.len()
                    )));
                }
                for (j, &v) in r.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(ClientError::BadInput(format!(
                            "reference joint {j}: {v} is not a finite angle in rad"
                        )));
                    }
                    args[j] = v;
                }
            }
            CtlCommand::PayloadOverride(kg) => {
                if !kg.is_finite() {
                    return Err(ClientError::BadInput(format!(
                        "payload {kg}: not a finite mass in kg"
                    )));
                }
                args[0] = *kg;
            }
            _ => {}
        }
        Ok(Command::new(self.kind(), id, args))
    }
}

/// The daemon's answer to one command.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Answer {
    /// The command kind's name (`start`, `reference`, `payload_override`, …; `reset`).
    pub command: String,
    pub command_id: u32,
    pub accepted: bool,
    /// The daemon's text (why it refused; `… accepted`).
    pub reason: String,
    /// The loop's state when the answer was known.
    pub state: String,
}

/// What a rig is doing.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Status {
    pub rig: String,
    /// A daemon publishes the rig's telemetry.
    pub running: bool,
    /// The loop's state from its newest sample; `idle` before the loop armed, `absent`
    /// without a daemon.
    pub state: String,
    /// The latch's text, if the rig is held ([`latch::Record`]'s display).
    pub latched: Option<String>,
    pub last_seq: Option<u64>,
    /// The scheduled payload (the schedule's payload axis), else the estimate, kg.
    pub payload_kg: Option<f64>,
}

/// The state word of a [`Status`] without a daemon.
pub const ABSENT: &str = "absent";

/// Why a client call failed.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error("no daemon for rig {rig:?}: {what}")]
    NoDaemon { rig: String, what: String },
    #[error("timeout after {after:?}: {what}")]
    Timeout { after: Duration, what: String },
    #[error("refused: {0}")]
    Refused(String),
    #[error("bad input: {0}")]
    BadInput(String),
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
    #[error(transparent)]
    Latch(#[from] LatchError),
    #[error("installing the Ctrl-C handler: {0}")]
    Signals(std::io::Error),
    #[error("the client's thread: {0}")]
    Thread(String),
}

/// A client of one rig's daemon: a handle to a thread of its own that holds the iceoryx2
/// ports (which are single-threaded), so that a `Client` may move between threads.
pub struct Client {
    rig: String,
    state_dir: PathBuf,
    lock_dir: PathBuf,
    jobs: Option<mpsc::Sender<Job>>,
    thread: Option<JoinHandle<()>>,
}

type Job = Box<dyn FnOnce(&mut Session) + Send>;

impl Client {
    /// A client of `rig` (the name its services are published under). Succeeds without a
    /// daemon (its services are opened when one appears); fails on a bad rig name or when
    /// iceoryx2 cannot make a node.
    pub fn connect(rig: &str) -> Result<Client, ClientError> {
        crate::telemetry::services::check_rig_name(rig)?;
        let (jobs, inbox) = mpsc::channel::<Job>();
        let (ready_tx, ready_rx) = mpsc::channel();
        let r = rig.to_string();
        let thread = std::thread::Builder::new()
            .name("rtd-client".into())
            .spawn(move || {
                let mut session = match Session::new(&r) {
                    Ok(s) => {
                        let _ = ready_tx.send(Ok(()));
                        s
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                // Until the handle is dropped.
                while let Ok(job) = inbox.recv() {
                    job(&mut session);
                }
            })
            .map_err(|e| ClientError::Thread(e.to_string()))?;
        ready_rx
            .recv()
            .map_err(|_| ClientError::Thread("ended before it started".into()))??;
        Ok(Client {
            rig: rig.to_string(),
            state_dir: latch::default_state_dir(),
            lock_dir: PathBuf::from(crate::daemon::owner::DEFAULT_LOCK_DIR),
            jobs: Some(jobs),
            thread: Some(thread),
        })
    }

    /// Where the latch and the owner locks are (as `rtd --state-dir/--lock-dir`).
    pub fn with_dirs(mut self, state_dir: PathBuf, lock_dir: PathBuf) -> Self {
        self.state_dir = state_dir;
        self.lock_dir = lock_dir;
        self
    }

    pub fn rig(&self) -> &str {
        &self.rig
    }

    /// Runs `f` on the client's thread and returns its result.
    fn on_thread<T: Send + 'static>(
        &self,
        f: impl FnOnce(&mut Session) -> T + Send + 'static,
    ) -> Result<T, ClientError> {
        let (tx, rx) = mpsc::channel();
        let gone = || ClientError::Thread("it ended (a panic?)".into());
        self.jobs
            .as_ref()
            .ok_or_else(gone)?
            .send(Box::new(move |s| {
                let _ = tx.send(f(s));
            }))
            .map_err(|_| gone())?;
        rx.recv().map_err(|_| gone())
    }

    /// Publishes the command and waits (bounded) for the event that answers its command_id
    /// and, when accepted, for its effect ([`pending`]). A refusal is an `Ok` answer with
    /// `accepted: false` and the daemon's reason.
    pub fn send(&mut self, cmd: CtlCommand, timeout: Duration) -> Result<Answer, ClientError> {
        self.on_thread(move |s| s.send(cmd, timeout))?
    }

    /// The rig's status: its newest sample within `timeout`, and the latch.
    pub fn status(&mut self, timeout: Duration) -> Result<Status, ClientError> {
        let latched = Latch::new(&self.state_dir, &self.rig)
            .peek()?
            .map(|r| r.to_string());
        let seen = self.on_thread(move |s| s.seen(timeout))?;
        Ok(Status {
            rig: self.rig.clone(),
            running: seen.running,
            state: seen.state.to_string(),
            latched,
            last_seq: seen.newest.map(|n| n.seq),
            payload_kg: seen.newest.map(|n| n.payload_kg),
        })
    }

    /// The next event within `timeout` (None: none came), without the service's history.
    pub fn next_event(&mut self, timeout: Duration) -> Result<Option<Event>, ClientError> {
        self.on_thread(move |s| s.next_event(timeout))?
    }

    /// Whether a daemon publishes the rig's telemetry now.
    pub fn daemon_alive(&mut self) -> bool {
        self.on_thread(|s| s.daemon_alive()).unwrap_or(false)
    }

    /// Clears the rig's latch (`rtd reset`): refused while a daemon owns the rig, and when
    /// nothing is latched.
    pub fn reset(&mut self) -> Result<Answer, ClientError> {
        let answer = |accepted, reason: String| Answer {
            command: "reset".into(),
            command_id: 0,
            accepted,
            reason,
            state: ABSENT.into(),
        };
        match latch::reset(&self.state_dir, &self.lock_dir, &self.rig) {
            Ok(Some(r)) => Ok(answer(
                true,
                format!(
                    "cleared the latch of {r} (kept in {} as {}.cleared)",
                    self.state_dir.display(),
                    self.rig
                ),
            )),
            Ok(None) => Ok(answer(
                false,
                format!(
                    "rig {:?} is not latched in {}: nothing to reset",
                    self.rig,
                    self.state_dir.display()
                ),
            )),
            Err(ResetError::Owner(e)) => Ok(answer(false, e.to_string())),
            Err(ResetError::State(e)) => Err(e.into()),
        }
    }
}

impl Drop for Client {
    fn drop(&mut self) {
        // Its inbox closed, the thread ends after the job at hand (each is bounded).
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_numbers_never_reach_the_wire() {
        for bad in [
            CtlCommand::Reference(vec![]),
            CtlCommand::Reference(vec![0.1, 0.2, 0.3]),
            CtlCommand::Reference(vec![f64::NAN]),
            CtlCommand::Reference(vec![0.0, f64::INFINITY]),
            CtlCommand::PayloadOverride(f64::NAN),
        ] {
            let e = bad.to_wire(1).unwrap_err();
            assert!(matches!(e, ClientError::BadInput(_)), "{bad:?}: {e}");
        }
        let c = CtlCommand::Reference(vec![0.5, -0.25]).to_wire(9).unwrap();
        assert_eq!(
            (c.kind(), c.id, c.args),
            (Some(CommandKind::Reference), 9, [0.5, -0.25, 0.0, 0.0])
        );
        let c = CtlCommand::PayloadOverride(0.2).to_wire(1).unwrap();
        assert_eq!(c.args, [0.2, 0.0, 0.0, 0.0]);
        assert_eq!(
            CtlCommand::PayloadRelease.to_wire(1).unwrap().args,
            [0.0; 4]
        );
    }

    #[test]
    fn a_bad_rig_name_is_refused_before_any_port() {
        let e = Client::connect("a/b").err().expect("refused");
        assert!(e.to_string().contains("rig name"), "{e}");
    }
}
