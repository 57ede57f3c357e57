//! The `mrpedal` command-line tool: one module per group of subcommands.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod effects;
pub mod measure;
pub mod paper;
pub mod plot;
pub mod simulate;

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
#[command(after_help = scenario_help())]
pub struct SimulateArgs {
    /// Scenario name (listed below).
    #[arg(long)]
    pub scenario: String,
    /// Controller mode: open-loop, rtzrc, pid, rtz-only, tracking-only (default rtzrc).
    #[arg(long)]
    pub controller: Option<String>,
    /// Comma-separated effects switched on, `all` or `none` (default: all but thermal).
    #[arg(long)]
    pub effects: Option<String>,
    /// Parameter file (JSON, see docs/measurement.md); --controller and --effects apply on top.
    #[arg(long, value_name = "FILE.json")]
    pub params: Option<std::path::PathBuf>,
    /// Measurement-like run: sensor noise and friction fluctuation of a typical rig.
    #[arg(long)]
    pub noise: bool,
    /// Seed of the rig noise and of the driver's run-to-run variation.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Sample step, s (default 0.001).
    #[arg(long)]
    pub step: Option<f64>,
    /// Braking side for braking scenarios: bench (flywheel, Table 1) or quarter-car.
    #[arg(long, default_value = "bench")]
    pub vehicle: String,
    /// Output CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: std::path::PathBuf,
    /// Overwrite the output file if it exists.
    #[arg(long)]
    pub force: bool,
}

fn scenario_help() -> String {
    let mut text = String::from("Scenarios:\n");
    for (name, description) in crate::scenario::CATALOGUE {
        text.push_str(&format!("  {name:<13} {description}\n"));
    }
    text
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
        Command::Paper(args) => paper::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Effects(args) => effects::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mrpedal: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
