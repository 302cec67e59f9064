//! `rtd-log`: writes a rig's telemetry to the run CSV and prints a summary.

use clap::Parser;
use rtd::telemetry::logger::{self, LogOptions};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Subscribes to `flexarm/<rig>/telemetry` and writes every sample as a CSV row (the columns of
/// `design simulate`), and the daemon's events (faults, state changes, command answers) as JSON
/// lines beside it. Never overwrites a file: when `-o run.csv` exists, or the daemon restarts,
/// the next run goes to `run.1.csv` (`run.1.events.jsonl`), `run.2.csv`, … Lost samples are
/// counted from gaps in the sequence numbers. SIGINT or SIGTERM flush and fsync the files and
/// end cleanly; a file that cannot be written (a full disk) ends at its last whole row, and
/// rtd-log reports the rows it could not write and exits 1.
#[derive(Parser, Debug)]
#[command(
    name = "rtd-log",
    version,
    after_help = "Examples:\n  rtd-log --rig rig1dof-horizontal -o run.csv --summary-json summary.json\n  \
                  rtd-log -o run.csv --duration 10 --json   # the only running rig, 10 s\n  \
                  rtd-log --rig lab1 --source zenoh:tcp/10.0.0.2:7447 -o run.csv   # another machine's rig"
)]
struct Args {
    /// Rig name (the daemon's services live under flexarm/<rig>/); default: the only rig
    /// running, waiting for one to appear.
    #[arg(long)]
    rig: Option<String>,
    /// Output CSV of the first run (events beside it in <stem>.events.jsonl); taken names and
    /// later daemon runs get <stem>.1.<ext>, <stem>.2.<ext>, …
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
    /// Stop after S seconds (from the start of rtd-log).
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Stop once the daemon's publisher has gone (after one was seen).
    #[arg(long)]
    until_daemon_exits: bool,
    /// Write {"samples", "lost", "first_seq", "last_seq", …} to FILE at exit.
    #[arg(long, value_name = "FILE")]
    summary_json: Option<PathBuf>,
    /// Print the summary as JSON on stdout instead of text.
    #[arg(long)]
    json: bool,
    /// Where the telemetry comes from: `iceoryx2` (this machine's shared memory, the default)
    /// or `zenoh:<endpoint>` (a remote rig's rtd-bridge; run by `rtd-bridge log`, beside this
    /// binary, so that rtd-log itself never links zenoh).
    #[arg(long, default_value = "iceoryx2")]
    source: String,
}

/// `--source zenoh:<endpoint>`: this process becomes `rtd-bridge log` with the same request.
fn exec_bridge(args: &Args, endpoint: &str) -> Result<(), String> {
    use std::os::unix::process::CommandExt;
    let Some(rig) = &args.rig else {
        return Err("--source zenoh: needs --rig (zenoh keys are per rig)".into());
    };
    if args.json {
        return Err("--source zenoh: --json is not supported; use --summary-json".into());
    }
    let beside = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(|d| d.join("rtd-bridge")))
        .filter(|b| b.exists());
    let mut c = std::process::Command::new(beside.unwrap_or_else(|| "rtd-bridge".into()));
    c.args(["log", "--rig", rig, "--connect", endpoint, "-o"])
        .arg(&args.output);
    if let Some(d) = args.duration {
        c.arg("--duration").arg(d.to_string());
    }
    if args.until_daemon_exits {
        // Over the network the daemon's end is its final sample.
        c.args(["--after-final", "0.5"]);
    }
    if let Some(p) = &args.summary_json {
        c.arg("--summary-json").arg(p);
    }
    Err(format!(
        "running rtd-bridge for --source zenoh: {}",
        c.exec()
    ))
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::Relaxed);
}

fn install_signal_handlers() -> Result<(), String> {
    use nix::sys::signal::{SaFlags, SigAction, SigHandler, SigSet, Signal, sigaction};
    let action = SigAction::new(
        SigHandler::Handler(on_signal),
        SaFlags::SA_RESTART,
        SigSet::empty(),
    );
    for sig in [Signal::SIGINT, Signal::SIGTERM] {
        // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
        unsafe { sigaction(sig, &action) }
            .map_err(|e| format!("installing the {sig} handler: {e}"))?;
    }
    Ok(())
}

fn run(args: Args) -> Result<(), String> {
    match args.source.split_once(':') {
        _ if args.source == "iceoryx2" => {}
        Some(("zenoh", endpoint)) if !endpoint.is_empty() => return exec_bridge(&args, endpoint),
        _ => {
            return Err(format!(
                "--source {:?}: expected iceoryx2 or zenoh:<endpoint>",
                args.source
            ));
        }
    }
    let duration = match args.duration {
        Some(s) if !(s.is_finite() && s > 0.0 && s <= rtd::cli::MAX_DURATION_S) => {
            return Err(format!(
                "--duration {s:?}: expected seconds > 0, at most {:e}",
                rtd::cli::MAX_DURATION_S
            ));
        }
        Some(s) => Some(Duration::from_secs_f64(s)),
        None => None,
    };
    install_signal_handlers()?;
    let opts = LogOptions {
        rig: args.rig,
        duration,
        until_daemon_exits: args.until_daemon_exits,
        ..LogOptions::new(&args.output)
    };
    let summary = logger::run(&opts, &STOP).map_err(|e| e.to_string())?;
    // Said first: writing the summary below may fail on the same full disk.
    let failed = summary.write_error.as_ref().map(|e| {
        format!(
            "{e}: {} rows and {} events not written; the files end at their last whole line ({} rows)",
            summary.rows_unwritten, summary.events_unwritten, summary.rows
        )
    });
    if let Some(f) = &failed {
        eprintln!("rtd-log: {f}");
    }
    let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    if let Some(path) = &args.summary_json {
        std::fs::write(path, format!("{json}\n"))
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if args.json {
        println!("{json}");
    } else {
        println!("{}", summary.text());
    }
    if failed.is_some() {
        return Err("stopped: a file could not be written (above)".into());
    }
    // Ended by its own --duration (not by a signal) without a single sample: a wrong rig name
    // or no daemon, which an exit 0 would hide from a script.
    if summary.samples == 0 && !STOP.load(Ordering::Relaxed) {
        return Err(format!(
            "no sample arrived from {}: no daemon published on that name while rtd-log ran \
             (the name is the controller's rig, or rtd --telemetry-name); nothing was logged",
            opts.rig
                .as_deref()
                .map_or("any rig".to_string(), |r| format!("rig {r:?}"))
        ));
    }
    Ok(())
}

fn main() -> ExitCode {
    // Non-blocking and rate-limited; iceoryx2's own log (IOX2_LOG_LEVEL) only errors by default.
    let _log = rtd::logging::init(rtd::logging::Options {
        iceoryx2_level: iceoryx2::prelude::LogLevel::Error,
        ..rtd::logging::Options::new("rtd-log", "warn")
    });
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rtd-log: {e}");
            ExitCode::FAILURE
        }
    }
}
