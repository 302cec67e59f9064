//! `rtd`: parse, run, map the error to an exit code (see `rtd --help`).

use clap::Parser;
use std::time::Duration;

fn main() {
    let cli = rtd::cli::Cli::parse();
    // Non-blocking: a stalled stderr must never hold up the telemetry publisher (docs/telemetry.md).
    // `rtd ctl` prints its answers itself: only errors of the libraries beside them.
    let mut opts = rtd::logging::Options::new("rtd", "info");
    if matches!(cli.command, Some(rtd::cli::Command::Ctl(_))) {
        opts.default_filter = "error".into();
        opts.iceoryx2_level = iceoryx2::prelude::LogLevel::Error;
    }
    let log = rtd::logging::init(opts);
    let code = match rtd::cli::run(&cli) {
        Ok(code) => code,
        Err(e) => {
            rtd::logging::print_line(&format!("rtd: {e}"));
            e.exit_code()
        }
    };
    // Bounded: what stderr has not taken by then is lost (and was counted).
    log.finish(Duration::from_millis(500));
    std::process::exit(code);
}
