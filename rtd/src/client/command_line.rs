//! `rtd ctl`: the daemon's commands from a shell, with the answer and its reason printed
//! (or as JSON) and an exit status that says what happened ([`status`]).

use super::{Answer, Client, ClientError, CtlCommand, Status};
use crate::telemetry::{Event, EventKind, LoopState};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// `rtd ctl`'s exit statuses.
pub mod status {
    /// Accepted (a command), running (status), ended as asked (watch).
    pub const OK: i32 = 0;
    /// Refused by the daemon (or the latch), with its reason printed.
    pub const REFUSED: i32 = 1;
    /// A usage error or bad input: nothing was sent.
    pub const USAGE: i32 = 2;
    /// No daemon for the rig, or no answer within --timeout.
    pub const NO_DAEMON: i32 = 3;
    /// Anything else (iceoryx2, the state directory).
    pub const ERROR: i32 = 4;
}

pub const EXIT_HELP: &str = "\
Exit status: 0 accepted (status: a daemon runs; watch: ended by --count, --timeout or Ctrl-C),
1 refused (the daemon's reason is printed), 2 usage or bad input (nothing sent), 3 no daemon for
the rig or no answer within --timeout, 4 another error.

Examples:
  rtd --controller ctl.bin --sim configs/rig1dof-horizontal.toml --wait-for-start &
  rtd ctl start --rig rig1dof-horizontal          # armed → running
  rtd ctl reference 0.5 --rig rig1dof-horizontal  # joint 1 to 0.5 rad (0.5,0.2 for two joints)
  rtd ctl payload 0.2                             # schedule for 0.2 kg; `payload release` undoes it
  rtd ctl status --json
  rtd ctl watch --count 3 --timeout 10            # print events
  rtd ctl stop                                    # running → stopping → safe
  rtd ctl reset --rig rig1dof-horizontal --state-dir /var/lib/flexarm   # after a fault";

/// The default `--timeout` of commands and status, s.
pub const DEFAULT_TIMEOUT_S: f64 = 2.0;

/// `rtd ctl`'s options and subcommand. The ids are prefixed: `rtd` itself has `--rig`,
/// `--state-dir` and `--lock-dir` of other types, and clap keys arguments by id.
#[derive(Debug, Clone, Args)]
pub struct CtlArgs {
    #[command(subcommand)]
    pub what: CtlWhat,

    /// The rig (the name its services are published under: the controller's rig, or
    /// rtd --telemetry-name). Default: the only rig whose daemon publishes.
    #[arg(long = "rig", id = "ctl_rig", value_name = "NAME", global = true)]
    pub rig: Option<String>,

    /// Print the answer as JSON (one object per line for watch).
    #[arg(long = "json", id = "ctl_json", global = true)]
    pub json: bool,

    /// How long to wait for the daemon and its answer, s (default 2; watch: until Ctrl-C).
    #[arg(long = "timeout", id = "ctl_timeout", value_name = "S", global = true, value_parser = parse_timeout)]
    pub timeout: Option<f64>,

    /// The latch's directory (as rtd --state-dir; status and reset).
    #[arg(
        long = "state-dir",
        id = "ctl_state_dir",
        value_name = "DIR",
        global = true
    )]
    pub state_dir: Option<PathBuf>,

    /// The owner locks' directory (as rtd --lock-dir; reset).
    #[arg(long = "lock-dir", id = "ctl_lock_dir", value_name = "DIR", global = true, default_value = crate::daemon::owner::DEFAULT_LOCK_DIR)]
    pub lock_dir: PathBuf,
}

#[derive(Debug, Clone, Subcommand)]
pub enum CtlWhat {
    /// The loop's state, newest seq, scheduled payload, and the latch (exit 3: no daemon).
    Status,
    /// Armed → running (a daemon started with --wait-for-start).
    Start,
    /// Running → stopping → safe; waits for safe.
    Stop,
    /// Clear a latched fault (refused while a daemon owns the rig, or when nothing is latched).
    Reset,
    /// A new reference, rad per joint (`0.5` or `0.5,-0.2`).
    Reference {
        /// One angle per joint of the controller, rad, comma-separated.
        #[arg(value_name = "RAD[,RAD]", allow_negative_numbers = true, value_parser = parse_angles)]
        angles: Angles,
    },
    /// Override the scheduled payload (kg), or `release` it to the estimate.
    Payload {
        /// A mass inside the schedule's payload range, kg, or `release`.
        #[arg(value_name = "KG|release", allow_negative_numbers = true, value_parser = parse_payload)]
        what: PayloadArg,
    },
    /// Print the daemon's events as they come.
    Watch {
        /// End after this many events.
        #[arg(long, value_name = "N")]
        count: Option<u64>,
    },
}

/// Joint angles, rad (one argument: clap would take a `Vec` for several).
#[derive(Debug, Clone, PartialEq)]
pub struct Angles(pub Vec<f64>);

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PayloadArg {
    Kg(f64),
    Release,
}

fn parse_timeout(s: &str) -> Result<f64, String> {
    let t: f64 = s.parse().map_err(|e| format!("{s:?}: {e}"))?;
    if t.is_finite() && (0.0..=3600.0).contains(&t) {
        Ok(t)
    } else {
        Err(format!("{s}: a timeout is 0 to 3600 s"))
    }
}

fn parse_angles(s: &str) -> Result<Angles, String> {
    s.split(',')
        .map(|a| {
            let v: f64 = a
                .trim()
                .parse()
                .map_err(|_| format!("{a:?} is not an angle in rad"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("{a:?} is not a finite angle"))
            }
        })
        .collect::<Result<_, _>>()
        .map(Angles)
}

fn parse_payload(s: &str) -> Result<PayloadArg, String> {
    if s == "release" {
        return Ok(PayloadArg::Release);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(PayloadArg::Kg(v)),
        _ => Err(format!("{s:?}: expected a mass in kg or `release`")),
    }
}

/// Prints a line of text or of JSON.
fn say<T: serde::Serialize>(json: bool, value: &T, text: impl FnOnce() -> String) {
    if json {
        println!("{}", serde_json::to_string(value).unwrap_or_default());
    } else {
        println!("{}", text());
    }
}

fn fail(json: bool, e: &ClientError) -> i32 {
    let code = match e {
        ClientError::BadInput(_) => status::USAGE,
        ClientError::NoDaemon { .. } | ClientError::Timeout { .. } => status::NO_DAEMON,
        ClientError::Refused(_) => status::REFUSED,
        _ => status::ERROR,
    };
    if json {
        let v = serde_json::json!({"error": e.to_string(), "exit": code});
        println!("{v}");
    } else {
        eprintln!("rtd ctl: {e}");
    }
    code
}

/// The rig of `--rig`, else the only one publishing.
fn rig(args: &CtlArgs) -> Result<String, ClientError> {
    if let Some(r) = &args.rig {
        return Ok(r.clone());
    }
    let rigs = crate::telemetry::logger::rigs_with_telemetry()?;
    match rigs.len() {
        1 => Ok(rigs.into_iter().next().unwrap_or_default()),
        0 => Err(ClientError::NoDaemon {
            rig: "(any)".into(),
            what: "no rig publishes telemetry; name one with --rig".into(),
        }),
        _ => Err(ClientError::BadInput(format!(
            "several rigs publish ({}): choose one with --rig",
            rigs.join(", ")
        ))),
    }
}

/// Runs `rtd ctl`; returns its exit status.
pub fn run(args: &CtlArgs) -> i32 {
    match run_inner(args) {
        Ok(code) => code,
        Err(e) => fail(args.json, &e),
    }
}

fn run_inner(args: &CtlArgs) -> Result<i32, ClientError> {
    let timeout = Duration::from_secs_f64(args.timeout.unwrap_or(DEFAULT_TIMEOUT_S));
    let cmd = match &args.what {
        CtlWhat::Start => Some(CtlCommand::Start),
        CtlWhat::Stop => Some(CtlCommand::Stop),
        CtlWhat::Reference { angles } => Some(CtlCommand::Reference(angles.0.clone())),
        CtlWhat::Payload {
            what: PayloadArg::Kg(kg),
        } => Some(CtlCommand::PayloadOverride(*kg)),
        CtlWhat::Payload {
            what: PayloadArg::Release,
        } => Some(CtlCommand::PayloadRelease),
        _ => None,
    };
    // Refused here, before any port exists: nothing is sent.
    if let Some(c) = &cmd {
        c.to_wire(1)?;
    }
    let state_dir = args
        .state_dir
        .clone()
        .unwrap_or_else(crate::daemon::latch::default_state_dir);
    let rig = match (&args.what, &args.rig) {
        // The latch is the rig's, whether a daemon publishes or not.
        (CtlWhat::Reset | CtlWhat::Status, Some(r)) => r.clone(),
        _ => rig(args)?,
    };
    let mut client = Client::connect(&rig)?.with_dirs(state_dir, args.lock_dir.clone());
    if let Some(c) = cmd {
        return Ok(answer(args.json, &client.send(c, timeout)?));
    }
    match args.what {
        CtlWhat::Reset => Ok(answer(args.json, &client.reset()?)),
        CtlWhat::Status => {
            let s = client.status(timeout)?;
            say(args.json, &s, || status_text(&s));
            Ok(if s.running {
                status::OK
            } else {
                status::NO_DAEMON
            })
        }
        CtlWhat::Watch { count } => watch(
            &mut client,
            args.json,
            count,
            args.timeout.map(Duration::from_secs_f64),
        ),
        _ => Ok(status::USAGE),
    }
}

fn answer(json: bool, a: &Answer) -> i32 {
    say(json, a, || {
        let verdict = if a.accepted { "accepted" } else { "refused" };
        format!("{}: {verdict}: {}; state {}", a.command, a.reason, a.state)
    });
    if a.accepted {
        status::OK
    } else {
        status::REFUSED
    }
}

fn status_text(s: &Status) -> String {
    let mut t = format!("rig {}: ", s.rig);
    if s.running {
        t += &format!("running, state {}", s.state);
    } else {
        t += "no daemon publishes";
    }
    if let Some(seq) = s.last_seq {
        t += &format!(", seq {seq}");
    }
    if let Some(kg) = s.payload_kg {
        t += &format!(", payload {kg} kg");
    }
    match &s.latched {
        Some(l) => t + &format!("\nlatched: {l}"),
        None => t + "\nnot latched",
    }
}

/// One event as `watch --json` prints it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EventLine {
    pub seq: u64,
    pub kind: String,
    pub state: String,
    pub fault: u32,
    pub command_id: u32,
    pub reason: String,
}

impl From<&Event> for EventLine {
    fn from(e: &Event) -> Self {
        EventLine {
            seq: e.seq,
            kind: EventKind::name_of(e.kind).into(),
            state: LoopState::name_of(e.state).into(),
            fault: e.fault,
            command_id: e.command_id,
            reason: e.reason_str().into_owned(),
        }
    }
}

/// Prints events until `count` came (0), `timeout` passed (0 without a count, 3 before it
/// was reached) or Ctrl-C (0). Waits for a daemon that is not there yet, and follows the next
/// one after a daemon ends.
fn watch(
    client: &mut Client,
    json: bool,
    count: Option<u64>,
    timeout: Option<Duration>,
) -> Result<i32, ClientError> {
    crate::signals::install().map_err(ClientError::Signals)?;
    let end = timeout.map(|t| Instant::now() + t);
    let mut seen = 0;
    let mut announced = false;
    loop {
        if !announced && client.daemon_alive() {
            // On stderr, so that --json output stays one event per line.
            eprintln!(
                "rtd ctl: watching the events of rig {} (Ctrl-C ends)",
                client.rig()
            );
            announced = true;
        }
        if crate::signals::received().is_some() || count.is_some_and(|n| seen >= n) {
            return Ok(status::OK);
        }
        if end.is_some_and(|e| Instant::now() >= e) {
            return Ok(if count.is_some() {
                status::NO_DAEMON
            } else {
                status::OK
            });
        }
        let e = match client.next_event(Duration::from_millis(50)) {
            Ok(e) => e,
            Err(ClientError::NoDaemon { .. }) => None,
            Err(e) => return Err(e),
        };
        if let Some(e) = e {
            seen += 1;
            let l = EventLine::from(&e);
            say(json, &l, || event_text(&l));
        }
    }
}

fn event_text(l: &EventLine) -> String {
    let mut t = format!("seq {} {} state {}", l.seq, l.kind, l.state);
    if l.fault != 0 {
        t += &format!(" fault {:#x}", l.fault);
    }
    if l.command_id != 0 {
        t += &format!(" command {}", l.command_id);
    }
    t + ": " + &l.reason
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments_are_parsed_or_refused_with_what_is_wrong() {
        assert_eq!(parse_angles("0.5").unwrap().0, [0.5]);
        assert_eq!(parse_angles("0.5, -0.25").unwrap().0, [0.5, -0.25]);
        for bad in ["abc", "0.5,", "nan", "inf", ""] {
            assert!(parse_angles(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_payload("release").unwrap(), PayloadArg::Release);
        assert_eq!(parse_payload("0.2").unwrap(), PayloadArg::Kg(0.2));
        assert!(parse_payload("heavy").unwrap_err().contains("kg"));
        assert!(parse_timeout("-1").is_err() && parse_timeout("NaN").is_err());
    }
}
