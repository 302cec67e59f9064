//! `design completions SHELL` and `design man -o DIR`: shell completions and man pages, generated
//! from the same clap definitions that parse the command line, so they cannot drift from it.

use clap::{Args, Command};
use clap_complete::Shell;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  design completions bash > design.bash\n  \
    design completions zsh > _design")]
pub struct CompletionsArgs {
    /// The shell to complete for.
    pub shell: Shell,
}

#[derive(Debug, Args)]
#[command(after_help = "Example:\n  design man -o man/   # then: man -l man/design-synth.1")]
pub struct ManArgs {
    /// Directory for the pages (`design.1`, `design-<command>.1`); created if missing.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Prints the completion script of `cmd` for `shell`.
pub fn completions(mut cmd: Command, args: &CompletionsArgs) -> ExitCode {
    let name = cmd.get_name().to_string();
    clap_complete::generate(args.shell, &mut cmd, name, &mut std::io::stdout());
    ExitCode::SUCCESS
}

/// Writes the man page of `cmd` and of each of its subcommands into `args.output`.
pub fn man(cmd: Command, args: &ManArgs) -> ExitCode {
    match write_pages(cmd, &args.output) {
        Ok(n) => {
            println!("{}: {n} pages", args.output.display());
            ExitCode::SUCCESS
        }
        Err(e) => super::bad_input(format!("{}: {e}", args.output.display())),
    }
}

fn write_pages(cmd: Command, dir: &Path) -> std::io::Result<usize> {
    std::fs::create_dir_all(dir)?;
    let cmd = cmd.disable_help_subcommand(true);
    let name = cmd.get_name().to_string();
    let mut pages = vec![(name.clone(), cmd.clone())];
    for sub in cmd.get_subcommands() {
        let page = format!("{name}-{}", sub.get_name());
        pages.push((page.clone(), sub.clone().name(page)));
    }
    for (page, c) in &pages {
        let mut out = Vec::new();
        clap_mangen::Man::new(c.clone()).render(&mut out)?;
        std::fs::write(dir.join(format!("{page}.1")), out)?;
    }
    Ok(pages.len())
}
