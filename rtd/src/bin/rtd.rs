//! `rtd`: parse, run, map the error to an exit code (see `rtd --help`).

use clap::Parser;

fn main() {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .init();
    let cli = rtd::cli::Cli::parse();
    match rtd::cli::run(&cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("rtd: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
