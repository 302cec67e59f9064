//! `rtd`: parse, run, map the error to an exit code (see `rtd --help`).

use clap::Parser;
use std::time::Duration;

fn main() {
    // Non-blocking: a stalled stderr must never hold up the telemetry publisher (docs/telemetry.md).
    let log = rtd::logging::init(rtd::logging::Options::new("rtd", "info"));
    let cli = rtd::cli::Cli::parse();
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
