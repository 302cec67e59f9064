//! The client's iceoryx2 side, owned by its own thread ([`super::Client`] is a handle to
//! it): iceoryx2's ports are single-threaded, a client of a web server is not.

use super::pending::Pending;
use super::ports::{Newest, Ports};
use super::{ABSENT, Answer, ClientError, CtlCommand};
use crate::telemetry::{CommandKind, Event, LoopState};
use std::time::{Duration, Instant};

/// What a status reads from the telemetry.
#[derive(Debug, Clone)]
pub struct Seen {
    pub running: bool,
    pub state: &'static str,
    pub newest: Option<Newest>,
}

pub struct Session {
    rig: String,
    ports: Ports,
    next_id: u32,
}

impl Session {
    pub fn new(rig: &str) -> Result<Self, ClientError> {
        Ok(Session {
            rig: rig.to_string(),
            ports: Ports::new(rig)?,
            next_id: first_id(),
        })
    }

    fn id(&mut self) -> u32 {
        self.next_id = self.next_id.wrapping_add(1).max(1);
        self.next_id
    }

    /// Publishes the command and waits (bounded) for the event that answers its command_id
    /// and, when accepted, for its effect ([`super::pending`]). A refusal is an `Ok` answer with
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

    /// The newest sample within `timeout`, and whether a daemon publishes.
    pub fn seen(&mut self, timeout: Duration) -> Seen {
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
            // Its services exist but the loop has not armed yet (--wait-for-subscribers).
            None if running => LoopState::Idle.name(),
            _ => ABSENT,
        };
        Seen {
            running,
            state,
            newest,
        }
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
