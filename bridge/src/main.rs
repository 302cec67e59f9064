//! `rtd-bridge`: a rig's telemetry on zenoh (`serve`), a remote logger of it (`log`), and a
//! zenoh router for a lab without zenohd (`router`).

use bridge::remote::{RemoteLogOptions, log};
use bridge::serve::{ServeOptions, serve};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use zenoh::Wait;

#[derive(Parser)]
#[command(
    name = "rtd-bridge",
    version,
    about = "A rig's telemetry, events and schema on zenoh (flexarm/<rig>/…)",
    after_help = "Examples:\n  rtd-bridge serve --rig lab1 --listen tcp/0.0.0.0:7447\n  \
rtd-bridge log --rig lab1 --connect tcp/10.0.0.2:7447 -o run.csv   # on another machine\n  \
rtd-bridge router --listen tcp/0.0.0.0:7447 --config /etc/flexarm/zenoh-router.json5\n\n\
--config is a zenoh configuration file (JSON5, zenoh's own format: mode, connect, listen, \
transport/auth/usrpwd, access_control); --connect and --listen add endpoints to it."
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Args, Debug, Clone)]
struct Zenoh {
    /// A zenoh configuration file (JSON5).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Endpoints to connect to (`tcp/10.0.0.1:7447`), repeatable.
    #[arg(long)]
    connect: Vec<String>,
    /// Endpoints to listen on, repeatable.
    #[arg(long)]
    listen: Vec<String>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Republish the rig's iceoryx2 telemetry, events and schema on zenoh.
    Serve {
        #[arg(long)]
        rig: String,
        #[command(flatten)]
        zenoh: Zenoh,
        /// Stop after S seconds.
        #[arg(long, value_name = "S")]
        duration: Option<f64>,
        /// Print what was forwarded as JSON at the end.
        #[arg(long)]
        json: bool,
        /// Record every command received here (JSON lines, appended).
        #[arg(long, value_name = "FILE")]
        audit: Option<PathBuf>,
        /// Commands other than stop allowed per second.
        #[arg(long, default_value_t = 20.0)]
        rate: f64,
        /// Of those, at most this many at once.
        #[arg(long, default_value_t = 5)]
        burst: u32,
    },
    /// Write a rig's zenoh telemetry to run files, as rtd-log does from shared memory.
    Log {
        #[arg(long)]
        rig: String,
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
        #[command(flatten)]
        zenoh: Zenoh,
        #[arg(long, value_name = "S")]
        duration: Option<f64>,
        /// End S seconds after a run's final sample (state safe or fault).
        #[arg(long, value_name = "S")]
        after_final: Option<f64>,
        #[arg(long, value_name = "FILE")]
        summary_json: Option<PathBuf>,
    },
    /// Send one command to a rig through its bridge; prints the bridge's answer (exit 1: refused).
    Command {
        #[arg(long)]
        rig: String,
        #[command(flatten)]
        zenoh: Zenoh,
        /// start, stop, reference, payload_override or payload_release.
        #[arg(long)]
        kind: String,
        /// Its arguments (reference: one angle per joint, rad; payload_override: kg).
        #[arg(long, num_args = 0..=4, allow_negative_numbers = true)]
        args: Vec<f64>,
        /// Who is asking, for the bridge's record (not a credential: those are zenoh's).
        #[arg(long, default_value = "rtd-bridge")]
        from: String,
        #[arg(long, default_value_t = 1)]
        id: u32,
    },
    /// Run a zenoh router (for a network without zenohd).
    Router {
        #[command(flatten)]
        zenoh: Zenoh,
        #[arg(long, value_name = "S")]
        duration: Option<f64>,
    },
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::Relaxed);
}

fn secs(s: Option<f64>, what: &str) -> Result<Option<Duration>, String> {
    match s {
        Some(v) if !(v.is_finite() && v > 0.0 && v < 1e9) => {
            Err(format!("--{what} {v:?}: expected seconds > 0"))
        }
        v => Ok(v.map(Duration::from_secs_f64)),
    }
}

fn open(z: &Zenoh, mode: &str) -> Result<zenoh::Session, String> {
    let cfg = bridge::zenoh_config(z.config.as_deref(), &z.connect, &z.listen, Some(mode))
        .map_err(|e| e.to_string())?;
    zenoh::open(cfg)
        .wait()
        .map_err(|e| format!("opening the zenoh session: {e}"))
}

fn run(cli: Cli) -> Result<(), String> {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
    match cli.command {
        Cmd::Serve {
            rig,
            zenoh,
            duration,
            json,
            audit,
            rate,
            burst,
        } => {
            if !(rate.is_finite() && rate > 0.0) {
                return Err(format!("--rate {rate}: expected commands a second > 0"));
            }
            let session = open(&zenoh, "peer")?;
            let opts = ServeOptions {
                rig,
                poll_period: Duration::from_micros(200),
                duration: secs(duration, "duration")?,
                audit,
                rate,
                burst,
            };
            let stats = serve(&opts, &session, &STOP).map_err(|e| e.to_string())?;
            if json {
                println!("{}", serde_json::to_string(&stats).unwrap_or_default());
            }
        }
        Cmd::Log {
            rig,
            output,
            zenoh,
            duration,
            after_final,
            summary_json,
        } => {
            let session = open(&zenoh, "peer")?;
            let opts = RemoteLogOptions {
                rig,
                output,
                duration: secs(duration, "duration")?,
                after_final: secs(after_final, "after-final")?,
                schema_wait: Duration::from_millis(500),
            };
            let (summary, stats) = log(&opts, &session, &STOP).map_err(|e| e.to_string())?;
            let mut v = serde_json::to_value(&summary).map_err(|e| e.to_string())?;
            v["undecodable"] = stats.undecodable.into();
            v["delay_above_min_us"] = serde_json::json!(stats.delay_above_min_us);
            if let Some(p) = summary_json {
                std::fs::write(&p, format!("{v:#}\n"))
                    .map_err(|e| format!("{}: {e}", p.display()))?;
            }
            println!("{}", summary.text());
            if let Some(e) = summary.write_error {
                return Err(e);
            }
        }
        Cmd::Command {
            rig,
            zenoh,
            kind,
            args,
            from,
            id,
        } => {
            use rtd::telemetry::{Command, CommandKind};
            let k = (1..=5)
                .filter_map(CommandKind::from_code)
                .find(|k| k.name() == kind)
                .ok_or_else(|| format!("--kind {kind:?}: expected start, stop, reference, payload_override or payload_release"))?;
            let mut a = [0.0; 4];
            a[..args.len()].copy_from_slice(&args);
            let c = Command::new(k, id, a);
            let session = open(&zenoh, "peer")?;
            let leaf = if k == CommandKind::Stop {
                bridge::keys::STOP
            } else {
                bridge::keys::COMMAND
            };
            let key = bridge::keys::key(&rig, leaf).map_err(|e| e.to_string())?;
            let replies = session
                .get(key)
                .payload(bridge::wire::bytes_of(&c).to_vec())
                .attachment(from.into_bytes())
                .timeout(Duration::from_secs(5))
                .wait()
                .map_err(|e| e.to_string())?;
            let reply = replies
                .recv()
                .map_err(|_| format!("no bridge answered for rig {rig}"))?;
            match reply.result() {
                Ok(s) => println!("{}", s.payload().try_to_string().unwrap_or_default()),
                Err(e) => {
                    return Err(e.payload().try_to_string().unwrap_or_default().into_owned());
                }
            }
        }
        Cmd::Router { zenoh, duration } => {
            let _session = open(&zenoh, "router")?;
            let d = secs(duration, "duration")?;
            let start = std::time::Instant::now();
            while !STOP.load(Ordering::Relaxed) && d.is_none_or(|d| start.elapsed() < d) {
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rtd-bridge: {e}");
            ExitCode::from(2)
        }
    }
}
