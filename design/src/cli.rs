//! The `design` command line: parse, dispatch to a `cmd` module, map errors to exit codes.

use crate::cmd;
use clap::{CommandFactory, Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "design", version, about = "flexarm offline design tool")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Natural frequencies of the links and of the linearised arm.
    Modes(cmd::modes::ModesArgs),
    /// Equilibrium and continuous state space (A, B, C_m, C_c) at an operating point.
    Linearize(cmd::linearize::LinearizeArgs),
    /// Metrics of a run and the pass/fail table against design goals (exit 1 if one fails).
    Evaluate(cmd::evaluate::EvaluateArgs),
    /// A run file in another tool's format (`.mat` for MATLAB and Octave).
    Export(cmd::export::ExportArgs),
    /// Overlay the time responses of runs in one figure (SVG or PNG).
    Plot(cmd::plot::PlotArgs),
    /// LQG synthesis over the gain schedule, stability certificate, and ctl.bin.
    Synth(cmd::synth::SynthArgs),
    /// Closed-loop simulation of the nonlinear plant under a controller, written as a run CSV.
    Simulate(cmd::simulate::SimulateArgs),
    /// Everything in a controller artifact (ctl.bin), as text or JSON.
    Inspect(cmd::inspect::InspectArgs),
    /// Monte Carlo robustness of a controller: payload, parameters, initial conditions.
    Robustness(cmd::robustness::RobustnessArgs),
    /// A Markdown and HTML report of a design (model, certificate, figures, evaluation, robustness).
    Report(cmd::report::ReportArgs),
    /// Search the design weights against the design file's goals, robustly; write the tuned file.
    Tune(cmd::tune::TuneArgs),
    /// The classic lab figures: `servo` (friction on/off) and `flex` (one vs two modes).
    Example(cmd::example::ExampleArgs),
    /// Transmission zeros of the plant at an operating point (MIMO and per channel, NMP flagged).
    Zeros(cmd::zeros::ZerosArgs),
    /// Bode plot of the open-loop plant for one input/output pair at an operating point.
    Bode(cmd::bode::BodeArgs),
    /// Reduced-order model (modal or balanced truncation), its error bound and measured error.
    Reduce(cmd::reduce::ReduceArgs),
    /// Pole–zero map in the s-plane (log-polar, ζ/ωₙ grid): plant, and a controller's closed loop.
    Pzmap(cmd::pzmap::PzmapArgs),
    /// Mode shapes of each link: clamped basis functions and the arm's coupled modes.
    Shapes(cmd::shapes::ShapesArgs),
    /// Fit the rig's physical parameters to excitation runs; write a calibrated overrides file.
    Identify(cmd::identify::IdentifyArgs),
    /// A shell completion script for `design` (bash, zsh, fish, elvish, powershell).
    Completions(cmd::shell::CompletionsArgs),
    /// Man pages of `design` and each of its commands.
    Man(cmd::shell::ManArgs),
    /// The arm of a run drawn with its bending shapes and payload, as an animated GIF.
    Animate(cmd::animate::AnimateArgs),
    /// The main panel in the browser (runs the `panel` binary installed beside design).
    Panel(cmd::panel::PanelArgs),
    /// A logged run through the controller again, compared bit for bit (exit 1 on a divergence).
    Replay(cmd::replay::ReplayArgs),
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Modes(a) => cmd::modes::run(a),
        Command::Linearize(a) => cmd::linearize::run(a),
        Command::Evaluate(a) => cmd::evaluate::run(a),
        Command::Export(a) => cmd::export::run(a),
        Command::Plot(a) => cmd::plot::run(a),
        Command::Synth(a) => cmd::synth::run(a),
        Command::Inspect(a) => cmd::inspect::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Robustness(a) => cmd::robustness::run(a),
        Command::Report(a) => cmd::report::run(a),
        Command::Example(a) => cmd::example::run(a),
        Command::Tune(a) => cmd::tune::run(a),
        Command::Zeros(a) => cmd::zeros::run(a),
        Command::Bode(a) => cmd::bode::run(a),
        Command::Reduce(a) => cmd::reduce::run(a),
        Command::Pzmap(a) => cmd::pzmap::run(a),
        Command::Shapes(a) => cmd::shapes::run(a),
        Command::Identify(a) => cmd::identify::run(a),
        Command::Completions(a) => cmd::shell::completions(Cli::command(), &a),
        Command::Man(a) => cmd::shell::man(Cli::command(), &a),
        Command::Animate(a) => cmd::animate::run(a),
        Command::Panel(a) => cmd::panel::run(a),
        Command::Replay(a) => cmd::replay::run(a),
    }
}
