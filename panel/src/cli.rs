//! `panel [--port P] [--bind ADDR] [--allow-remote --token-file F] [--open]`: serve the panel.

use crate::server::serve;
use crate::trust::Trust;
use crate::work::Workspace;
use clap::Parser;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Parser)]
#[command(
    name = "panel",
    version,
    about = "flexarm's main panel in the browser (model, design, reference, plots, commands, animation, scope)",
    after_help = "Examples:\n  panel --port 8017                      # http://127.0.0.1:8017/\n  \
design panel --port 8017 --open         # the same through the design tool, opening a browser\n  \
panel --bind 0.0.0.0 --allow-remote --token-file ~/.flexarm-token   # then http://HOST:8017/?token=…\n\n\
Bound to 127.0.0.1 unless --allow-remote; a remote bind needs --token-file (a file of mode 0600 \
holding one token of at least 16 characters) and every request but stop carries it. The panel \
writes its rig copy, design.toml, ctl.bin and runs into --work."
)]
pub struct PanelArgs {
    /// TCP port (0: any free port, printed).
    #[arg(long, default_value_t = 8017)]
    pub port: u16,
    /// Address to bind.
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::LOCALHOST))]
    pub bind: IpAddr,
    /// Allow a bind to an address other than the loopback (needs --token-file).
    #[arg(long)]
    pub allow_remote: bool,
    /// The token every request but stop must carry.
    #[arg(long, value_name = "FILE")]
    pub token_file: Option<PathBuf>,
    /// Open the page in the desktop's browser (xdg-open).
    #[arg(long)]
    pub open: bool,
    /// The folder of rig and design files the panel offers.
    #[arg(long, default_value = "configs")]
    pub configs: PathBuf,
    /// The folder the panel writes into.
    #[arg(long, default_value = "panel-work")]
    pub work: PathBuf,
    /// The daemon's telemetry name for the scope and the commands (default: asked on the page).
    #[arg(long, value_name = "NAME")]
    pub daemon: Option<String>,
}

pub fn main() -> ExitCode {
    run(PanelArgs::parse())
}

pub fn run(args: PanelArgs) -> ExitCode {
    let trust = match Trust::new(args.bind, args.allow_remote, args.token_file.as_deref()) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if !args.configs.is_dir() {
        eprintln!("error: --configs {}: not a folder", args.configs.display());
        return ExitCode::from(2);
    }
    let ws = match Workspace::new(&args.configs, &args.work, args.daemon.clone()) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: --work {}: {e}", args.work.display());
            return ExitCode::from(2);
        }
    };
    let running = match serve(SocketAddr::new(args.bind, args.port), trust, ws) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let url = format!("http://{}/", running.addr);
    println!("panel: serving {url}");
    if args.open
        && let Err(e) = std::process::Command::new("xdg-open").arg(&url).spawn()
    {
        eprintln!("warning: --open: xdg-open: {e}; open {url} by hand");
    }
    running.wait();
    ExitCode::SUCCESS
}
