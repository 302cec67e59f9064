//! Commands from zenoh to the daemon, under the trust model (RELIABILITY.md): who may send one
//! is zenoh's to decide (user/password authentication and `access_control` on
//! `flexarm/<rig>/command`, in the bridge's configuration file, which only the service user
//! reads); the bridge then lets a stop through always, rate-limits everything else, forwards to
//! the daemon's iceoryx2 services (a stop to its own `stop` service) and records every command
//! it was given, forwarded or not, one JSON line each.

use rtd::telemetry::{Command, CommandKind};
use std::time::Instant;

/// A token bucket: `rate` commands a second, at most `burst` at once.
#[derive(Debug, Clone)]
pub struct RateLimit {
    rate: f64,
    burst: f64,
    tokens: f64,
    last: Option<Instant>,
}

impl RateLimit {
    pub fn new(rate: f64, burst: u32) -> Self {
        RateLimit {
            rate,
            burst: f64::from(burst.max(1)),
            tokens: f64::from(burst.max(1)),
            last: None,
        }
    }

    /// Whether one more command may pass at `now`.
    pub fn take(&mut self, now: Instant) -> bool {
        if let Some(last) = self.last {
            let dt = now.saturating_duration_since(last).as_secs_f64();
            self.tokens = (self.tokens + dt * self.rate).min(self.burst);
        }
        self.last = Some(now);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

/// What the bridge does with a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// To the daemon's `stop` service: always.
    Stop,
    /// To the daemon's `command` service (which validates it again).
    Forward,
    /// Not forwarded, and why.
    Refuse(&'static str),
}

/// The bridge's policy: stop always, a known kind within the rate, nothing else.
pub fn judge(c: &Command, limit: &mut RateLimit, now: Instant) -> Verdict {
    match c.kind() {
        Some(CommandKind::Stop) => Verdict::Stop,
        None => Verdict::Refuse("unknown command kind"),
        Some(_) if !limit.take(now) => Verdict::Refuse("rate limited"),
        Some(_) => Verdict::Forward,
    }
}

/// The record of one command, a JSON line.
pub fn record(c: &Command, from: &str, verdict: Verdict, unix_s: f64) -> String {
    let kind = c.kind().map_or("unknown", CommandKind::name);
    let (forwarded, why) = match verdict {
        Verdict::Stop | Verdict::Forward => (true, ""),
        Verdict::Refuse(w) => (false, w),
    };
    serde_json::json!({
        "t": unix_s, "from": from, "kind": kind, "kind_code": c.kind, "id": c.id,
        "args": c.args.map(|a| a.to_string()), "forwarded": forwarded, "refused": why,
    })
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn stop_passes_a_flood_that_the_limit_holds_back() {
        let mut l = RateLimit::new(10.0, 3);
        let t0 = Instant::now();
        let reference = Command::new(CommandKind::Reference, 1, [0.1, 0.0, 0.0, 0.0]);
        let stop = Command::new(CommandKind::Stop, 2, [0.0; 4]);
        let passed = (0..100)
            .filter(|_| judge(&reference, &mut l, t0) == Verdict::Forward)
            .count();
        assert_eq!(passed, 3, "the burst, then nothing at the same instant");
        assert_eq!(judge(&stop, &mut l, t0), Verdict::Stop);
        // 10 per second: one more after 100 ms, not before.
        assert_eq!(
            judge(&reference, &mut l, t0 + Duration::from_millis(50)),
            Verdict::Refuse("rate limited")
        );
        assert_eq!(
            judge(&reference, &mut l, t0 + Duration::from_millis(160)),
            Verdict::Forward
        );
        let unknown = Command {
            kind: 99,
            id: 3,
            args: [0.0; 4],
        };
        assert_eq!(
            judge(&unknown, &mut l, t0 + Duration::from_secs(5)),
            Verdict::Refuse("unknown command kind")
        );
        let line: serde_json::Value = serde_json::from_str(&record(
            &reference,
            "zid 1",
            Verdict::Refuse("rate limited"),
            1.5,
        ))
        .unwrap();
        assert_eq!(line["forwarded"], false);
        assert_eq!(line["refused"], "rate limited");
        assert_eq!(line["args"][0], "0.1");
    }
}
