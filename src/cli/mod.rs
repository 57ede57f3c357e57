//! The `mrpedal` command-line tool: one module per group of subcommands.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::catalogue::possible_values;
use crate::versioned::{Document, document_json, document_schema};

pub mod effects;
pub mod measure;
pub mod output;
pub mod paper;
pub mod params;
pub mod plot;
pub mod simulate;
pub mod sweep;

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
    /// Run a design table of cases on all cores: one row of figures per case.
    Sweep(SweepArgs),
    /// List the switchable physical effects with their parameters.
    Effects(EffectsArgs),
    /// List every parameter: name (the same in files, here and in the FMU), unit, default, range.
    Params(ParamsArgs),
    /// Print the JSON Schema of a `--json` output (list them without an argument).
    Schema(SchemaArgs),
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
    /// Replace an existing --plots directory (the whole directory).
    #[arg(long)]
    pub force: bool,
}

#[derive(clap::Args)]
pub struct SimulateArgs {
    /// Scenario name (described below).
    #[arg(long, value_parser = scenario_names())]
    pub scenario: String,
    /// Controller mode (default rtzrc).
    #[arg(long, value_parser = possible_values::<crate::controller::ControllerMode>())]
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

#[derive(clap::Args)]
#[command(
    after_help = "Example design (one case per row; an empty cell keeps the default):\n  scenario,controller,pid_kp,pid_ki,friction_force\n  ramp-medium,pid,2.0,40,\n  ramp-high,rtzrc,,,9.9\n\nResult columns: case, the design's columns, mae_force, current_difference_max,\ncurrent_difference_mae, braking_time (empty without a vehicle), peak_force."
)]
pub struct SweepArgs {
    /// Design table (CSV): columns scenario (required), controller, effects,
    /// step, seed, vehicle, and any parameter by its name (`mrpedal params`).
    #[arg(value_name = "DESIGN.csv")]
    pub design: std::path::PathBuf,
    /// Result table (CSV), written row by row in the design's order.
    #[arg(long, value_name = "FILE.csv")]
    pub out: std::path::PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Overwrite the output file if it exists.
    #[arg(long)]
    pub force: bool,
}

/// `--scenario`'s values, from the scenario catalogue.
pub fn scenario_names() -> clap::builder::PossibleValuesParser {
    scenario_values(&[])
}

/// `synth --scenario`'s values: the catalogue and the scenarios only synth makes.
pub fn synth_scenario_names() -> clap::builder::PossibleValuesParser {
    scenario_values(&crate::measurement::synth::EXTRA_SCENARIOS)
}

/// The catalogue's scenarios and `extra` ones, `(name, description)`.
fn scenario_values(extra: &[(&'static str, &'static str)]) -> clap::builder::PossibleValuesParser {
    let catalogue = crate::scenario::CATALOGUE
        .iter()
        .map(|n| (n.name, n.description));
    (catalogue.chain(extra.iter().copied()))
        .map(|(name, description)| clap::builder::PossibleValue::new(name).help(description))
        .collect::<Vec<_>>()
        .into()
}

#[derive(clap::Args)]
pub struct EffectsArgs {
    /// Print one versioned JSON document (`mrpedal schema mrpedal-effects`) instead of the list.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  mrpedal params --json | jq '.parameters[] | select(.tunable) | .name'"
)]
pub struct ParamsArgs {
    /// Print one versioned JSON document (`mrpedal schema mrpedal-params`) instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
#[command(after_help = schema_help())]
pub struct SchemaArgs {
    /// The document's format, e.g. `mrpedal-compare` (or `compare`).
    pub format: Option<String>,
}

/// `mrpedal params --json`.
#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct ParamsDocument {
    pub parameters: Vec<params::ParamEntry>,
}

impl Document for ParamsDocument {
    const FORMAT: &'static str = "mrpedal-params";
    const VERSION: u32 = 1;
}

/// Every `--json` document: its format and its schema.
pub fn schemas() -> Vec<(&'static str, serde_json::Value)> {
    fn one<T: Document + 'static>() -> (&'static str, serde_json::Value) {
        (T::FORMAT, document_schema::<T>())
    }
    vec![
        one::<ParamsDocument>(),
        one::<effects::EffectsDocument>(),
        one::<crate::measurement::study::CompareDocument>(),
        one::<crate::measurement::study::DiagnoseDocument>(),
        one::<crate::measurement::study::FitDocument>(),
        one::<crate::measurement::study::CalibrateDocument>(),
        one::<crate::experiments::PaperDocument>(),
    ]
}

fn schema_help() -> String {
    let names: Vec<_> = schemas().into_iter().map(|(name, _)| name).collect();
    format!(
        "Formats: {}\nThe schemas are also in docs/schema/.\n\nExample:\n  mrpedal schema mrpedal-calibrate > calibrate.schema.json",
        names.join(", ")
    )
}

fn schema(args: SchemaArgs) -> anyhow::Result<()> {
    let all = schemas();
    let Some(wanted) = args.format else {
        for (name, _) in &all {
            println!("{name}");
        }
        return Ok(());
    };
    let full = if wanted.starts_with("mrpedal-") {
        wanted.clone()
    } else {
        format!("mrpedal-{wanted}")
    };
    let (_, schema) = (all.into_iter().find(|(name, _)| *name == full)).ok_or_else(|| {
        anyhow::anyhow!("no JSON document `{wanted}`; `mrpedal schema` lists them")
    })?;
    println!("{}", serde_json::to_string_pretty(&schema)?);
    Ok(())
}

/// The exit status of a measurement command whose verdict is `unexplained`
/// under `--fail-on-unexplained` (1 is an error, 2 a usage error).
pub const UNEXPLAINED_STATUS: u8 = 3;

/// The verdict was `unexplained` and `--fail-on-unexplained` was given.
#[derive(Debug, thiserror::Error)]
#[error("the verdict is unexplained (--fail-on-unexplained)")]
pub struct Unexplained;

/// Ok, or [`Unexplained`] when `fail` and the verdict is unexplained.
fn verdict_exit(fail: bool, verdict: crate::measurement::adequacy::Verdict) -> anyhow::Result<()> {
    if fail && verdict == crate::measurement::adequacy::Verdict::Unexplained {
        return Err(Unexplained.into());
    }
    Ok(())
}

/// Prints a command's `--json` document.
pub fn print_json<T: Document>(body: &T) -> anyhow::Result<()> {
    println!("{}", document_json(body)?);
    Ok(())
}

pub fn main() -> ExitCode {
    output::quiet_on_broken_pipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Synth(args) => measure::synth(args),
        Command::Compare(args) => measure::compare(args),
        Command::Diagnose(args) => measure::diagnose(args),
        Command::Fit(args) => measure::fit(args),
        Command::Calibrate(args) => measure::calibrate(args),
        Command::Paper(args) => paper::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Effects(args) => effects::run(args),
        Command::Params(args) => params::run(args),
        Command::Schema(args) => schema(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<Unexplained>() => {
            eprintln!("mrpedal: {e}");
            ExitCode::from(UNEXPLAINED_STATUS)
        }
        Err(e) => {
            eprintln!("mrpedal: error: {}", output::error_text(&e));
            ExitCode::FAILURE
        }
    }
}
