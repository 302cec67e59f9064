//! What a sent command is waiting for, fed with what the client receives: the publisher's
//! answer (accepted, rejected, dropped) to its id, then the loop's own verdict.
//!
//! Why two steps: the daemon's publisher thread validates a command against the controller's
//! ranges and answers `CommandAccepted` when it forwards it; the loop may still refuse it
//! (`start` when not armed, a reference the controller's law refuses) with a
//! `CommandRejected` of the same id. So an accepted command is finished only when its effect
//! is seen (`start`: the state `running`; `stop`: `safe` or `fault`) or, for the others, once
//! the loop has run a few cycles past the acceptance without refusing it.

use crate::telemetry::{CommandKind, Event, EventKind, LoopState};
use std::time::{Duration, Instant};

/// Cycles after the acceptance within which the loop takes the command (it polls its command
/// ring every cycle; a few more for a queue of several commands).
pub const CYCLES_TO_TAKE: u64 = 3;
/// How long after seeing those cycles the loop's refusal may still be in flight (the publisher
/// sends the samples of a drain before its events; it drains every 1 ms).
pub const REFUSAL_GRACE: Duration = Duration::from_millis(5);

/// The outcome of a command once it is known.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub accepted: bool,
    pub reason: String,
    pub state: LoopState,
}

/// One command in flight.
#[derive(Debug, Clone)]
pub struct Pending {
    kind: CommandKind,
    id: u32,
    /// The publisher's acceptance: its reason and the telemetry seq it was given at.
    accepted: Option<(String, u64)>,
    /// When the loop was seen past the acceptance (for kinds without a visible effect).
    taken_at: Option<Instant>,
    state: Option<LoopState>,
    verdict: Option<Verdict>,
}

impl Pending {
    /// `id` 0 follows the state only (no command has id 0).
    pub fn new(kind: CommandKind, id: u32, state: Option<LoopState>) -> Self {
        Pending {
            kind,
            id,
            accepted: None,
            taken_at: None,
            state,
            verdict: None,
        }
    }

    /// The newest state seen.
    pub fn state(&self) -> Option<LoopState> {
        self.state
    }

    /// Whether the publisher accepted it (the loop's verdict may still be pending).
    pub fn accepted(&self) -> bool {
        self.accepted.is_some()
    }

    pub fn verdict(&self) -> Option<&Verdict> {
        self.verdict.as_ref()
    }

    fn finish(&mut self, accepted: bool, reason: String) {
        if self.verdict.is_none() {
            self.verdict = Some(Verdict {
                accepted,
                reason,
                state: self.state.unwrap_or(LoopState::Idle),
            });
        }
    }

    fn accepted_reason(&self) -> String {
        self.accepted
            .as_ref()
            .map_or_else(String::new, |(r, _)| r.clone())
    }

    /// An event of the rig's `events` service.
    pub fn event(&mut self, e: &Event) {
        let state = u8::try_from(e.state).ok().and_then(LoopState::from_code);
        let kind = EventKind::from_code(e.kind);
        if kind == Some(EventKind::StateChanged) {
            self.state = state.or(self.state);
            // Only a change seen after the acceptance is the command's effect: a start sent
            // while running must not read as accepted because the state already is.
            let effect = match self.kind {
                CommandKind::Start => state == Some(LoopState::Running),
                CommandKind::Stop => matches!(state, Some(LoopState::Safe | LoopState::Fault)),
                _ => false,
            };
            if effect && self.accepted.is_some() {
                let r = self.accepted_reason();
                self.finish(true, r);
            }
        }
        if self.id != 0 && e.command_id == self.id {
            let reason = e.reason_str().into_owned();
            match kind {
                Some(EventKind::CommandAccepted) => {
                    self.accepted.get_or_insert((reason, e.seq));
                }
                Some(EventKind::CommandRejected | EventKind::CommandDropped) => {
                    if state.is_some() && self.state.is_none() {
                        self.state = state;
                    }
                    self.finish(false, reason);
                }
                _ => {}
            }
        }
    }

    /// A telemetry sample's seq and state.
    pub fn sample(&mut self, seq: u64, state: LoopState, now: Instant) {
        self.state = Some(state);
        if let Some((_, at)) = &self.accepted
            && seq >= at + CYCLES_TO_TAKE
        {
            self.taken_at.get_or_insert(now);
        }
        // Only the final sample carries safe or fault: the run ended after the stop.
        let ended = matches!(state, LoopState::Safe | LoopState::Fault);
        if self.kind == CommandKind::Stop && ended && self.accepted.is_some() {
            let r = self.accepted_reason();
            self.finish(true, r);
        }
    }

    /// Time passed: a command without a visible effect is accepted once the loop ran past it
    /// without refusing.
    pub fn tick(&mut self, now: Instant) {
        let quiet = !matches!(self.kind, CommandKind::Start | CommandKind::Stop);
        if quiet
            && let Some(t) = self.taken_at
            && now.duration_since(t) >= REFUSAL_GRACE
        {
            let r = self.accepted_reason();
            self.finish(true, r);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn answer(kind: EventKind, id: u32, seq: u64, state: LoopState, why: &str) -> Event {
        let mut e = Event::new(kind, state, 0, seq, why);
        e.command_id = id;
        e
    }

    #[test]
    fn a_start_is_accepted_only_once_the_loop_runs() {
        let mut p = Pending::new(CommandKind::Start, 7, Some(LoopState::Armed));
        let t0 = Instant::now();
        // Another client's answer changes nothing.
        p.event(&answer(
            EventKind::CommandAccepted,
            8,
            10,
            LoopState::Armed,
            "x",
        ));
        assert!(!p.accepted());
        p.event(&answer(
            EventKind::CommandAccepted,
            7,
            10,
            LoopState::Armed,
            "start accepted",
        ));
        assert!(p.accepted() && p.verdict().is_none());
        // Cycles pass, still armed: a start is not done by time alone.
        p.sample(20, LoopState::Armed, t0);
        p.tick(t0 + Duration::from_secs(1));
        assert!(p.verdict().is_none());
        let e = Event::new(
            EventKind::StateChanged,
            LoopState::Running,
            0,
            21,
            "start command",
        );
        p.event(&e);
        let v = p.verdict().unwrap();
        assert!(v.accepted);
        assert_eq!(
            (v.reason.as_str(), v.state),
            ("start accepted", LoopState::Running)
        );
    }

    #[test]
    fn the_loops_refusal_after_the_publishers_acceptance_wins() {
        let mut p = Pending::new(CommandKind::Start, 3, Some(LoopState::Running));
        p.event(&answer(
            EventKind::CommandAccepted,
            3,
            5,
            LoopState::Running,
            "start accepted",
        ));
        p.event(&answer(
            EventKind::CommandRejected,
            3,
            6,
            LoopState::Running,
            "start: not armed",
        ));
        let v = p.verdict().unwrap();
        assert!(!v.accepted);
        assert_eq!(v.reason, "start: not armed");
        // A later state change does not turn it into an acceptance.
        p.event(&Event::new(
            EventKind::StateChanged,
            LoopState::Running,
            0,
            9,
            "",
        ));
        assert!(!p.verdict().unwrap().accepted);
    }

    #[test]
    fn a_reference_is_accepted_after_the_loop_ran_past_it_and_the_grace() {
        let mut p = Pending::new(CommandKind::Reference, 1, None);
        let t0 = Instant::now();
        p.event(&answer(
            EventKind::CommandAccepted,
            1,
            100,
            LoopState::Running,
            "reference accepted",
        ));
        p.sample(100 + CYCLES_TO_TAKE - 1, LoopState::Running, t0);
        p.tick(t0 + Duration::from_secs(1));
        assert!(p.verdict().is_none(), "the loop has not taken it yet");
        p.sample(100 + CYCLES_TO_TAKE, LoopState::Running, t0);
        p.tick(t0 + REFUSAL_GRACE / 2);
        assert!(p.verdict().is_none(), "a refusal may still be in flight");
        p.tick(t0 + REFUSAL_GRACE);
        assert!(p.verdict().unwrap().accepted);
    }

    #[test]
    fn a_rejection_by_validation_is_final_and_keeps_the_reason() {
        let mut p = Pending::new(CommandKind::Reference, 2, Some(LoopState::Running));
        let why = "reference joint 0: 9 rad outside shaped range [-2, 2]";
        p.event(&answer(
            EventKind::CommandRejected,
            2,
            4,
            LoopState::Running,
            why,
        ));
        let v = p.verdict().unwrap();
        assert_eq!(
            (v.accepted, v.reason.as_str()),
            (false, &why[..why.len().min(64)])
        );
    }

    #[test]
    fn a_stop_is_done_at_safe_or_fault() {
        for end in [LoopState::Safe, LoopState::Fault] {
            let mut p = Pending::new(CommandKind::Stop, 4, Some(LoopState::Running));
            p.event(&answer(
                EventKind::CommandAccepted,
                4,
                1,
                LoopState::Running,
                "stop accepted",
            ));
            p.sample(2, LoopState::Stopping, Instant::now());
            assert!(p.verdict().is_none());
            p.sample(3, end, Instant::now());
            assert_eq!(p.verdict().unwrap().state, end);
        }
    }
}
