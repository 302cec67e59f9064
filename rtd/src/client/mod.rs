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

use crate::daemon::latch::{self, Latch, LatchError, ResetError};
use crate::telemetry::{Command, CommandKind, Event, MAX_J, TelemetryError};
use pending::Pending;
use ports::Ports;
use std::path::PathBuf;
use std::time::{Duration, Instant};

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
    /// The loop's state from its newest sample or state event; `absent` without a daemon.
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
}

/// A client of one rig's daemon.
pub struct Client {
    rig: String,
    ports: Ports,
    state_dir: PathBuf,
    lock_dir: PathBuf,
    next_id: u32,
}

impl Client {
    /// A client of `rig` (the name its services are published under). Succeeds without a
    /// daemon (its services are opened when one appears); fails on a bad rig name or when
    /// iceoryx2 cannot make a node.
    pub fn connect(rig: &str) -> Result<Client, ClientError> {
        crate::telemetry::services::check_rig_name(rig)?;
        Ok(Client {
            rig: rig.to_string(),
            ports: Ports::new(rig)?,
            state_dir: latch::default_state_dir(),
            lock_dir: PathBuf::from(crate::daemon::owner::DEFAULT_LOCK_DIR),
            next_id: first_id(),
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

    fn id(&mut self) -> u32 {
        self.next_id = self.next_id.wrapping_add(1).max(1);
        self.next_id
    }

    /// Publishes the command and waits (bounded) for the event that answers its command_id
    /// and, when accepted, for its effect ([`pending`]). A refusal is an `Ok` answer with
    /// `accepted: false` and the daemon's reason.
    pub fn send(&mut self, cmd: CtlCommand, timeout: Duration) -> Result<Answer, ClientError> {
        let id = self.id();
        let wire = cmd.to_wire(id)?;
        let end = Instant::now() + timeout;
        self.ports.open_until(end)?;
        let mut pending = Pending::new(cmd.kind(), id, None);
        // What was queued before the command is not its answer, but it gives the state.
        self.ports.drain(&mut pending, Instant::now());
        self.ports.publish(&wire)?;
        loop {
            let now = Instant::now();
            self.ports.drain(&mut pending, now);
            pending.tick(now);
            if let Some(v) = pending.verdict() {
                return Ok(Answer {
                    command: cmd.kind().name().to_string(),
                    command_id: id,
                    accepted: v.accepted,
                    reason: v.reason.clone(),
                    state: v.state.name().to_string(),
                });
            }
            let what = if pending.accepted() {
                format!(
                    "{} accepted by the daemon (id {id}) but the loop's effect was not seen",
                    cmd.kind().name()
                )
            } else {
                format!("no answer to {} (id {id})", cmd.kind().name())
            };
            if now >= end {
                return Err(ClientError::Timeout {
                    after: timeout,
                    what,
                });
            }
            if !self.ports.daemon_alive() {
                return Err(self.no_daemon(&format!("it ended: {what}")));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// The rig's status: newest sample or state event within `timeout`, and the latch.
    pub fn status(&mut self, timeout: Duration) -> Result<Status, ClientError> {
        let latched = Latch::new(&self.state_dir, &self.rig)
            .peek()?
            .map(|r| r.to_string());
        let end = Instant::now() + timeout;
        let opened = self.ports.open_until(end).is_ok();
        let mut pending = Pending::new(CommandKind::Stop, 0, None);
        let mut newest = None;
        if opened {
            loop {
                newest = self.ports.drain(&mut pending, Instant::now()).or(newest);
                if newest.is_some() || Instant::now() >= end {
                    break;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        let running = opened && self.ports.daemon_alive();
        let state = match pending.state() {
            Some(s) if running || newest.is_some() => s.name(),
            _ => ABSENT,
        };
        Ok(Status {
            rig: self.rig.clone(),
            running,
            state: state.to_string(),
            latched,
            last_seq: newest.as_ref().map(|s: &ports::Newest| s.seq),
            payload_kg: newest.map(|s| s.payload_kg),
        })
    }

    /// The next event within `timeout` (None: none came), without the service's history.
    pub fn next_event(&mut self, timeout: Duration) -> Result<Option<Event>, ClientError> {
        let end = Instant::now() + timeout;
        self.ports.open_until(end)?;
        loop {
            if let Some(e) = self.ports.watch()? {
                return Ok(Some(e));
            }
            if Instant::now() >= end {
                return Ok(None);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Whether a daemon publishes the rig's telemetry now.
    pub fn daemon_alive(&mut self) -> bool {
        self.ports.open_until(Instant::now()).is_ok() && self.ports.daemon_alive()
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

    fn no_daemon(&self, what: &str) -> ClientError {
        ClientError::NoDaemon {
            rig: self.rig.clone(),
            what: what.to_string(),
        }
    }
}

/// A start for command ids that another client (or an earlier run of this one) is unlikely to
/// use: the answers of all clients share the `events` service.
fn first_id() -> u32 {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    (std::process::id().wrapping_mul(2_654_435_761) ^ nanos) & 0x7fff_ffff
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
