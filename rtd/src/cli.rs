//! The command line of `rtd` (clap), and `run`, which the binary's `main` calls.

use crate::daemon::{self, DaemonOptions, Plant, RtOptions};
use crate::state::State;
use clap::{ArgGroup, Parser, Subcommand};
use std::path::PathBuf;

const EXAMPLES: &str = "\
Examples:
  # 10 s real-time dry run against the simulated rig, statistics to a file:
  rtd --controller ctl.bin --sim configs/rig1.toml --duration 10 --stats-json stats.json
  # CI: as fast as possible, normal priority, no privileges needed:
  rtd --controller ctl.bin --sim configs/rig1.toml --duration 5 --fast --seed 7 --allow-non-rt
  # The simulated rig carries 0.2 kg, which the controller's payload estimator must find:
  rtd --controller ctl.bin --sim configs/rig1.toml --plant-payload 0.2 --duration 5 --allow-non-rt
  # On the lab PC, loop on isolated CPU 3 at priority 85:
  rtd --controller ctl.bin --comedi /dev/comedi0 --rig configs/rig1.toml --cpu 3 --priority 85
  # Started by root: become the daemon's user, keeping only CAP_SYS_NICE and CAP_IPC_LOCK:
  rtd --controller ctl.bin --comedi /dev/comedi0 --rig configs/rig1.toml --user flexarm
  # Held armed until `rtd ctl start`; then command it from another shell:
  rtd --controller ctl.bin --sim configs/rig1.toml --wait-for-start --allow-non-rt &
  rtd ctl start --rig rig1dof-horizontal; rtd ctl reference 0.5; rtd ctl stop
  # After a fault (exit 3) or a crash the rig is held (exit 4) until the latch is cleared:
  rtd reset --rig rig1dof-horizontal --state-dir /var/lib/flexarm
  # How ready is this machine?
  rtd check
  # What does this Comedi card offer? (prints a starting [io] section for the rig file)
  rtd probe /dev/comedi0";

/// The flexarm real-time daemon: runs a controller (ctl.bin) at its sampling period against
/// the simulated rig or a Comedi card, publishing telemetry over iceoryx2.
#[derive(Debug, Parser)]
#[command(name = "rtd", version, after_help = EXAMPLES, subcommand_negates_reqs = true, args_conflicts_with_subcommands = true)]
#[command(group(ArgGroup::new("plant").required(true).args(["sim", "comedi"])))]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,

    /// The controller artifact (refused on any defect before the backend is opened).
    #[arg(long, value_name = "ctl.bin", required = true)]
    pub controller: Option<PathBuf>,

    /// Run against the simulated rig described by this file.
    #[arg(long, value_name = "RIG.toml")]
    pub sim: Option<PathBuf>,

    /// Run against the Comedi device (its signal map comes from --rig).
    #[arg(long, value_name = "DEV", requires = "rig")]
    pub comedi: Option<PathBuf>,

    /// The rig file holding the `[io]` map for --comedi.
    #[arg(long, value_name = "RIG.toml")]
    pub rig: Option<PathBuf>,

    /// Stop after this many seconds (default: until SIGINT/SIGTERM or a stop command).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,

    /// Run cycles back to back without waiting, at normal priority (never SCHED_FIFO).
    #[arg(long)]
    pub fast: bool,

    /// Seed of the simulated sensor noise.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,

    /// True payload on the simulated rig, kg, unknown to the controller (--sim only).
    #[arg(long, value_name = "KG", allow_negative_numbers = true)]
    pub plant_payload: Option<f64>,

    /// CPU for the loop thread (default: the first isolated CPU, if any).
    #[arg(long, value_name = "N")]
    pub cpu: Option<usize>,

    /// SCHED_FIFO priority of the loop thread.
    #[arg(long, value_name = "P", default_value_t = 80, value_parser = clap::value_parser!(i32).range(1..=99))]
    pub priority: i32,

    /// Warn and continue where a real-time privilege is missing (tests, CI).
    #[arg(long)]
    pub allow_non_rt: bool,

    /// Started as root: become this user (its groups, gid and uid), keeping only CAP_SYS_NICE
    /// and CAP_IPC_LOCK.
    #[arg(long, value_name = "NAME")]
    pub user: Option<String>,

    /// Stay root when started as root (tests, dry runs; capabilities are still dropped to
    /// CAP_SYS_NICE and CAP_IPC_LOCK). Without it or --user, rtd refuses to run as root.
    #[arg(long)]
    pub allow_root: bool,

    /// Operator override: run a controller designed for another rig or from a user's own model
    /// (`design synth --model`). Its rig name, physics digest and signal names are then not
    /// compared with the rig file (the override is logged); dimensions, joint-angle channels,
    /// the envelope and the recomputed certificate still are.
    #[arg(long)]
    pub foreign_controller: bool,

    /// Fault when a measurement reads bit-identical for this many samples in a row (a frozen
    /// sensor or converter; 0: off). Needs sensor noise of at least ~1 ADC step (docs/faults.md).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub stuck_samples: u32,

    /// At exit, write {cycles, overruns, final_state, latency_ns, compute_ns} here.
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,

    /// Reference spec (ctl grammar: step:0.5@1, move:0.5, r2r:0.5,0.6@1, seq:…, table:ref.csv).
    #[arg(long, value_name = "SPEC", default_value = "hold")]
    pub reference: String,

    /// How the reference is fed forward: model (the planned motion through the model's inverse;
    /// the default when the controller has it), static, zv or zvd (input shaping).
    #[arg(long, value_name = "MODE")]
    pub feedforward: Option<ctl::Feedforward>,

    /// Do not create the iceoryx2 services.
    #[arg(long)]
    pub no_telemetry: bool,

    /// Publish under flexarm/NAME/ instead of the rig's name (tests and dry runs that must not
    /// meet another daemon's services; `rtd-log --rig NAME` follows it).
    #[arg(long, value_name = "NAME", conflicts_with = "no_telemetry")]
    pub telemetry_name: Option<String>,

    /// Stay armed (safe output) until a start command arrives.
    #[arg(long)]
    pub wait_for_start: bool,

    /// Before running, wait until N telemetry subscribers (rtd-log) are connected, so they
    /// record from the first sample; after --subscriber-timeout, warn and run anyway.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub wait_for_subscribers: usize,

    /// How long --wait-for-subscribers waits, s.
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = parse_timeout)]
    pub subscriber_timeout: f64,

    /// Fault after this many overruns in a row (0: never).
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub overrun_consecutive: u32,

    /// Fault after this many overruns within one second (0: never).
    #[arg(long, value_name = "M", default_value_t = 10, value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub overrun_per_second: u32,

    #[command(flatten)]
    pub dirs: Dirs,
}

/// Where the latch and the owner locks live (the daemon and `rtd reset` must agree).
#[derive(Debug, Clone, clap::Args)]
pub struct Dirs {
    /// Where a fault's latch is kept (default: /var/lib/flexarm if it exists, else
    /// $XDG_STATE_HOME/flexarm or ~/.local/state/flexarm).
    #[arg(long, value_name = "DIR")]
    pub state_dir: Option<PathBuf>,

    /// Where the one-owner-per-rig-and-device locks are; every rtd on a machine must share it.
    #[arg(long, value_name = "DIR", default_value = crate::daemon::owner::DEFAULT_LOCK_DIR)]
    pub lock_dir: PathBuf,
}

impl Dirs {
    pub fn state_dir(&self) -> PathBuf {
        self.state_dir
            .clone()
            .unwrap_or_else(daemon::latch::default_state_dir)
    }
}

/// `rtd`'s exit statuses (docs/faults.md; rtd.service restarts on none of 3, 4 and 5).
pub mod status {
    /// The run ended safe (a stop, the end of --duration, a signal).
    pub const SAFE: i32 = 0;
    /// Refused at start-up (a bad controller, rig, privilege, …) or an error.
    pub const ERROR: i32 = 1;
    /// A usage error (clap).
    pub const USAGE: i32 = 2;
    /// The run ended in a fault, a stall or a dead loop thread: latched.
    pub const FAULT: i32 = 3;
    /// Held: a latched fault or an unclean end of the previous run; cleared by `rtd reset`.
    pub const HELD: i32 = 4;
    /// Another daemon owns the rig or the device.
    pub const BUSY: i32 = 5;
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Report the machine's real-time readiness and what to change.
    Check {
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// List a Comedi card's subdevices, channels, ranges and calibration, and print a starting
    /// [io] section for a rig file (needs the `comedi` feature; see docs/comedi.md).
    Probe {
        /// The Comedi device.
        #[arg(value_name = "DEV", default_value = "/dev/comedi0")]
        device: PathBuf,
        /// Print the board description as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Command a running daemon and read its state: status, start, stop, reset, reference,
    /// payload, watch (exit 0 accepted, 1 refused, 2 bad input, 3 no daemon or no answer).
    #[command(after_help = crate::client::command_line::EXIT_HELP)]
    Ctl(crate::client::command_line::CtlArgs),
    /// Clear a rig's latch after a fault or a crash (refused while a daemon owns the rig), so
    /// that the next start runs; prints the reason it cleared.
    Reset {
        /// The rig name (the controller's, as in the held message).
        #[arg(long, value_name = "NAME")]
        rig: String,
        #[command(flatten)]
        dirs: Dirs,
    },
}

/// Longest `--duration` of `rtd` and `rtd-log`, s (≈ 116 days; without it, run until stopped):
/// the loop's clock counts nanoseconds in a u64 (1e7 s = 1e16 ns, far inside it), and
/// `Duration::from_secs_f64` panics on what does not fit.
pub const MAX_DURATION_S: f64 = 1e7;

/// Errors of the command line as a whole.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Daemon(#[from] daemon::DaemonError),
    #[error(
        "--duration {0:?}: expected a positive finite number of seconds, at most {MAX_DURATION_S:e}"
    )]
    Duration(f64),
    #[error("--plant-payload {0}: expected a finite mass ≥ 0 kg")]
    PlantPayload(f64),
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Privilege(#[from] crate::rt::privilege::PrivilegeError),
    #[error(transparent)]
    Reset(#[from] daemon::latch::ResetError),
}

impl CliError {
    /// The exit status of this error ([`status`]).
    pub fn exit_code(&self) -> i32 {
        use daemon::DaemonError as D;
        use daemon::owner::OwnerError;
        match self {
            CliError::Daemon(D::Held { .. }) => status::HELD,
            CliError::Daemon(D::Owner(OwnerError::Busy { .. }))
            | CliError::Reset(daemon::latch::ResetError::Owner(OwnerError::Busy { .. })) => {
                status::BUSY
            }
            CliError::Daemon(D::Stalled(_) | D::LoopDied(_)) => status::FAULT,
            _ => status::ERROR,
        }
    }
}

impl Cli {
    /// The daemon options these arguments describe.
    pub fn options(&self) -> Result<DaemonOptions, CliError> {
        let controller = self
            .controller
            .clone()
            .ok_or_else(|| CliError::Usage("--controller is required".into()))?;
        let plant = match (&self.sim, &self.comedi, &self.rig) {
            (Some(s), None, _) => Plant::Sim(s.clone()),
            (None, Some(d), Some(r)) => Plant::Comedi {
                dev: d.clone(),
                rig: r.clone(),
            },
            (None, Some(_), None) => {
                return Err(CliError::Usage("--comedi needs --rig RIG.toml".into()));
            }
            _ => {
                return Err(CliError::Usage(
                    "exactly one of --sim and --comedi is required".into(),
                ));
            }
        };
        if let Some(d) = self.duration
            && !(d.is_finite() && d > 0.0 && d <= MAX_DURATION_S)
        {
            return Err(CliError::Duration(d));
        }
        if let Some(m) = self.plant_payload {
            if self.sim.is_none() {
                return Err(CliError::Usage(
                    "--plant-payload sets the simulated rig's payload: it needs --sim".into(),
                ));
            }
            if !(m.is_finite() && m >= 0.0) {
                return Err(CliError::PlantPayload(m));
            }
        }
        Ok(DaemonOptions {
            controller,
            plant,
            reference: self.reference.clone(),
            seed: self.seed,
            plant_payload: self.plant_payload,
            foreign_controller: self.foreign_controller,
            feedforward: self.feedforward,
            state_dir: self.dirs.state_dir(),
            lock_dir: self.dirs.lock_dir.clone(),
            rt: RtOptions {
                duration: self.duration,
                fast: self.fast,
                cpu: self.cpu,
                priority: self.priority,
                allow_non_rt: self.allow_non_rt,
                stats_json: self.stats_json.clone(),
                telemetry_rig: None,
                wait_for_start: self.wait_for_start,
                wait_for_subscribers: self.wait_for_subscribers,
                subscriber_timeout: std::time::Duration::from_secs_f64(self.subscriber_timeout),
                stuck_samples: self.stuck_samples,
                overrun: crate::looping::OverrunPolicy {
                    max_consecutive: self.overrun_consecutive,
                    max_per_second: self.overrun_per_second,
                },
                guards: None,
            },
        })
    }
}

/// Runs the parsed command line; returns the process exit code ([`status`]: 0 ended safe, 3
/// ended in a latched fault; `rtd check`: 3 when it found something to change).
pub fn run(cli: &Cli) -> Result<i32, CliError> {
    if let Some(Command::Check { json }) = &cli.command {
        let r = crate::rt::check::check();
        if *json {
            println!(
                "{}",
                serde_json::to_string_pretty(&r).map_err(|e| CliError::Usage(e.to_string()))?
            );
        } else {
            print!("{}", r.render());
        }
        return Ok(if r.ready() { 0 } else { 3 });
    }
    if let Some(Command::Probe { device, json }) = &cli.command {
        return probe(device, *json);
    }
    if let Some(Command::Ctl(args)) = &cli.command {
        return Ok(crate::client::command_line::run(args));
    }
    if let Some(Command::Reset { rig, dirs }) = &cli.command {
        return reset(rig, dirs);
    }
    let mut opts = cli.options()?;
    // Before anything else: never root, only CAP_SYS_NICE and CAP_IPC_LOCK, no_new_privs.
    let privs = crate::rt::privilege::drop_privileges(&crate::rt::privilege::PrivilegeOptions {
        user: cli.user.clone(),
        allow_root: cli.allow_root,
    })?;
    tracing::info!("[ 0/10] {:<34} ok: {privs}", "drop privileges");
    if !cli.no_telemetry {
        // Services live under flexarm/<rig>/, the rig the artifact names (resolved in run()),
        // unless given a name of their own.
        opts.rt.telemetry_rig = Some(cli.telemetry_name.clone().unwrap_or_default());
    }
    let summary = daemon::run(&opts)?;
    let o = &summary.outcome;
    // Through the log queue: a stalled stderr must not keep the daemon from exiting.
    crate::logging::print_line(&format!(
        "rtd: {} after {} cycles ({}), {} overruns; latency p99 {} ns, compute p99 {} ns{}",
        o.final_state.name(),
        o.cycles,
        if o.fault != 0 { "fault" } else { o.stop.name() },
        summary.stats.overruns,
        summary.stats.latency_ns.p99,
        summary.stats.compute_ns.p99,
        if o.fault != 0 {
            format!("; fault: {}", crate::state::fault::describe(o.fault))
        } else {
            String::new()
        }
    ));
    Ok(if o.final_state == State::Safe {
        status::SAFE
    } else {
        status::FAULT
    })
}

/// `rtd reset --rig NAME`: clears the latch, saying what it was.
fn reset(rig: &str, dirs: &Dirs) -> Result<i32, CliError> {
    let state_dir = dirs.state_dir();
    match daemon::latch::reset(&state_dir, &dirs.lock_dir, rig)? {
        Some(r) => println!(
            "rtd: rig {rig:?} reset; cleared the latch of {r} (kept in {} as {rig}.cleared)",
            state_dir.display()
        ),
        None => println!(
            "rtd: rig {rig:?} is not latched in {}: nothing to reset",
            state_dir.display()
        ),
    }
    Ok(status::SAFE)
}

/// `rtd probe DEV`: the board listing and a starting `[io]` section (or the board as JSON).
#[cfg(feature = "comedi")]
fn probe(device: &std::path::Path, json: bool) -> Result<i32, CliError> {
    use crate::io::comedi;
    let board = comedi::probe_board(device).map_err(|e| CliError::Usage(e.to_string()))?;
    if json {
        let text =
            serde_json::to_string_pretty(&board).map_err(|e| CliError::Usage(e.to_string()))?;
        println!("{text}");
    } else {
        print!("{}", comedi::render(&board));
    }
    Ok(0)
}

#[cfg(not(feature = "comedi"))]
fn probe(device: &std::path::Path, _json: bool) -> Result<i32, CliError> {
    Err(CliError::Usage(format!(
        "cannot probe {}: rtd was built without the `comedi` feature (cargo build -p rtd --features comedi)",
        device.display()
    )))
}

/// `--subscriber-timeout`: finite, 0 to one hour.
fn parse_timeout(s: &str) -> Result<f64, String> {
    let t: f64 = s.parse().map_err(|e| format!("{s:?}: {e}"))?;
    if (0.0..=3600.0).contains(&t) {
        Ok(t)
    } else {
        Err(format!("{s}: a timeout is 0 to 3600 s"))
    }
}
