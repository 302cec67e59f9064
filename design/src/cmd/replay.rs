//! `design replay run.csv --controller ctl.bin [--json]`: a logged run through the controller
//! again ([`crate::replay`]); exit 0 bit-identical, 1 on a divergence, 2 when it cannot replay.

use super::{bad_input, print};
use crate::replay::{Outcome, ReplayInput, replay};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  rtd-log --rig lab1 -o run.csv &\n  \
rtd --controller ctl.bin --sim configs/rig1dof-horizontal.toml --telemetry-name lab1 --duration 5\n  \
design replay run.csv --controller ctl.bin      # bit-identical over 5001 samples\n\n\
The run file's `#replay.` lines say how the controller was set up (reference, feedforward, \
guards, artifact digest), its `#seq`/`#state` lines which samples the loop stepped; the commands \
the loop applied come from run.events.jsonl beside it. Every logged input, reference, estimate, \
controlled output, scheduling point, fault word and payload estimate is compared bit for bit \
with what the same ctl::Runner computes.\n\n\
JSON keys: identical, samples, divergence {row, seq, t, signal, logged, computed} (or null).")]
pub struct ReplayArgs {
    /// The run file (from rtd-log).
    pub run: PathBuf,
    /// The controller artifact the run was made with.
    #[arg(long)]
    pub controller: PathBuf,
    /// The events file (default: <stem>.events.jsonl beside the run, when it exists).
    #[arg(long)]
    pub events: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command.
pub fn run(args: ReplayArgs) -> ExitCode {
    let art = match ctl::load(&args.controller) {
        Ok(a) => a,
        Err(e) => return bad_input(e),
    };
    let input = match ReplayInput::read(&args.run, args.events.as_deref()) {
        Ok(i) => i,
        Err(e) => return bad_input(e),
    };
    if input.events.is_none() {
        eprintln!(
            "warning: no events file beside {}: replaying without the operator's commands",
            args.run.display()
        );
    }
    let outcome = match replay(&art, &input) {
        Ok(o) => o,
        Err(e) => return bad_input(e),
    };
    let (text, code) = match &outcome {
        Outcome::Identical { samples } => (
            if args.json {
                json!({"identical": true, "samples": samples, "divergence": null}).to_string()
            } else {
                format!("bit-identical over {samples} samples")
            },
            ExitCode::SUCCESS,
        ),
        Outcome::Diverged(d) => (
            if args.json {
                json!({"identical": false, "samples": input.run.len(), "divergence": d}).to_string()
            } else {
                d.to_string()
            },
            ExitCode::from(1),
        ),
    };
    let _ = print(&text);
    code
}
