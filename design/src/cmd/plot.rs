//! `design plot a.csv [b.csv …] -o fig.svg|fig.png [--signals …] [--labels …]`: overlay the time
//! responses of runs in one consistent style (colour per run, line pattern per signal).

use crate::plot::{self, PlotSummary};
use crate::run::Run;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  design plot sim.csv exp.csv -o compare.svg\n  \
    design plot run.csv -o run.png --signals tip,ref,u_u1"
)]
pub struct PlotArgs {
    /// Run files to overlay.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Output figure, `.svg` or `.png`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Comma-separated groups (tip, hub, ref, strain, modal, input) or column names;
    /// default: tip,hub,ref,strain (modal without strain gauges),input.
    #[arg(long, default_value = "")]
    pub signals: String,
    /// Comma-separated legend names of the runs (default: the file stems).
    #[arg(long)]
    pub labels: Option<String>,
    /// Print what was drawn as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run the command; errors are printed to stderr, exit 2.
pub fn run(args: PlotArgs) -> ExitCode {
    match plot_runs(&args) {
        Ok(s) => {
            if args.json {
                println!(
                    "{{\"output\":{},\"panels\":{},\"series\":{}}}",
                    serde_json::Value::String(args.output.display().to_string()),
                    s.panels,
                    s.series
                );
            } else {
                println!(
                    "{}: {} panels, {} series",
                    args.output.display(),
                    s.panels,
                    s.series
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => super::bad_input(e),
    }
}

fn plot_runs(args: &PlotArgs) -> Result<PlotSummary, Box<dyn std::error::Error>> {
    plot::Format::of(&args.output)?;
    let runs = args
        .runs
        .iter()
        .map(|p| super::read_run(p))
        .collect::<Result<Vec<_>, _>>()?;
    let labels: Vec<String> = match &args.labels {
        Some(l) => {
            let l: Vec<String> = l.split(',').map(|s| s.trim().to_string()).collect();
            if l.len() != runs.len() {
                return Err(format!("--labels: {} names for {} runs", l.len(), runs.len()).into());
            }
            l
        }
        None => args
            .runs
            .iter()
            .map(|p| {
                p.file_stem()
                    .map_or("run".into(), |s| s.to_string_lossy().into_owned())
            })
            .collect(),
    };
    let select = plot::parse_signals(&args.signals)?;
    let refs: Vec<&Run> = runs.iter().collect();
    let panels = plot::time_panels(&refs, &labels, &select)?;
    Ok(plot::draw_time(&panels, &args.output)?)
}
