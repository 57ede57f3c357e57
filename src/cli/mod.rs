//! The `mrpedal` command-line tool: one module per group of subcommands.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod measure;

#[derive(Parser)]
#[command(
    name = "mrpedal",
    version,
    about = "MR-damper brake pedal simulator: scenarios, the paper's experiments, and model-versus-measurement workflow"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Reproduce the paper's Section 2.4 and Section 4 experiments and compare with its numbers.
    Paper(PaperArgs),
    /// Run one scenario and write a CSV in the measurement format.
    Simulate(SimulateArgs),
    /// List the switchable physical effects with their parameters.
    Effects(EffectsArgs),
    /// Make measurement-like data from a model with hidden effects.
    Synth(measure::SynthArgs),
    /// Run the model on measured inputs and show where it fails.
    Compare(measure::CompareArgs),
    /// Rank the switched-off effects by how much of the residual they explain.
    Diagnose(measure::DiagnoseArgs),
    /// Switch effects on and calibrate their parameters by nonlinear least squares.
    Fit(measure::FitArgs),
    /// Compare, diagnose, add the top effect, fit; repeat until nothing significant is left.
    Calibrate(measure::CalibrateArgs),
}

#[derive(clap::Args)]
pub struct PaperArgs {
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the figures (SVG) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<std::path::PathBuf>,
}

#[derive(clap::Args)]
pub struct SimulateArgs {
    /// Scenario name (see `mrpedal simulate --help`).
    #[arg(long)]
    pub scenario: String,
    #[arg(long)]
    pub controller: Option<String>,
    /// Comma-separated effects switched on (default: the pedal as built).
    #[arg(long)]
    pub effects: Option<String>,
    #[arg(long)]
    pub seed: Option<u64>,
    #[arg(long)]
    pub out: std::path::PathBuf,
}

#[derive(clap::Args)]
pub struct EffectsArgs {
    #[arg(long)]
    pub json: bool,
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Synth(args) => measure::synth(args),
        Command::Compare(args) => measure::compare(args),
        Command::Diagnose(args) => measure::diagnose(args),
        Command::Fit(args) => measure::fit(args),
        Command::Calibrate(args) => measure::calibrate(args),
        _ => Ok(()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mrpedal: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
