//! `design panel [--port P] [--open] …`: the browser panel. It lives in the `panel` crate (a web
//! server has no place in the design library, and `panel` depends on `design`), so this command
//! runs the `panel` binary installed beside `design`, with the same arguments.

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  design panel --port 8017\n  design panel --open\n\n\
Every argument goes to the `panel` binary (see `panel --help`): --port, --bind, --allow-remote, \
--token-file, --open, --configs, --work, --daemon."
)]
pub struct PanelArgs {
    /// The panel's arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub args: Vec<String>,
}

/// The `panel` binary beside this executable.
pub fn panel_binary() -> Result<PathBuf, String> {
    let me = std::env::current_exe().map_err(|e| format!("where is design? {e}"))?;
    let path = me.with_file_name("panel");
    if path.is_file() {
        Ok(path)
    } else {
        Err(format!(
            "design panel runs the panel binary beside design, and {} does not exist: \
             build it with `cargo build -p panel` (or `cargo install --path panel`)",
            path.display()
        ))
    }
}

pub fn run(args: PanelArgs) -> ExitCode {
    use std::os::unix::process::CommandExt;
    let path = match panel_binary() {
        Ok(p) => p,
        Err(e) => return super::bad_input(e),
    };
    // exec: the panel becomes this process (its signals, its exit status).
    let e = std::process::Command::new(&path).args(&args.args).exec();
    super::bad_input(format!("{}: {e}", path.display()))
}
