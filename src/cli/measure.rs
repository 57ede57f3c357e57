//! `synth`, `compare`, `diagnose`, `fit`, `calibrate`: the model against
//! measurements. Each command parses its options, calls its one function of
//! [`crate::measurement::workflow`] and prints what comes back.

use std::path::PathBuf;

use anyhow::{Result, anyhow};

use crate::catalogue::possible_values;
use crate::controller::ControllerMode;
use crate::effects::Effect;
use crate::measurement::adequacy::Verdict;
use crate::measurement::calibrate::{Action, Round};
use crate::measurement::data;
use crate::measurement::options::ValidationOptions;
use crate::measurement::report;
use crate::measurement::study;
use crate::measurement::synth::{self, SynthSpec};
use crate::measurement::warnings::Warning;
use crate::measurement::workflow;
use crate::params::{EffectSwitches, RigNoise};

use super::output;

/// Model options shared by compare, diagnose, fit and calibrate.
pub use crate::measurement::options::ModelOptions as ModelArgs;

#[derive(clap::Args)]
pub struct SynthArgs {
    /// The driver's scenario.
    #[arg(long, value_parser = super::synth_scenario_names())]
    pub scenario: String,
    /// Controller mode of the truth (the rig that made the record).
    #[arg(long, default_value = "rtzrc", value_parser = possible_values::<ControllerMode>())]
    pub controller: String,
    /// Effects of the model the data is meant for (default: the pedal as built minus the hidden ones).
    #[arg(long)]
    pub effects: Option<String>,
    /// Effects switched on in the truth only, comma-separated.
    #[arg(long, default_value = "none")]
    pub hidden: String,
    /// A truth parameter by its name (`mrpedal params`), e.g. `spring_stiffness=150` (repeatable).
    #[arg(long = "effect-param", value_name = "NAME=VALUE")]
    pub effect_params: Vec<String>,
    /// Sensor noise: `typical`, `off`, or `FORCE_N,CURRENT_A[,FRICTION_REL]`.
    #[arg(long, default_value = "typical")]
    pub noise: String,
    /// Seed of the sensor noise and of the driver's run-to-run variation.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Sample step, s.
    #[arg(long, default_value_t = 0.001)]
    pub step: f64,
    /// The CSV to write (`-`: standard output).
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
}

pub fn synth(args: SynthArgs) -> Result<()> {
    let hidden = Effect::parse_list(&args.hidden).map_err(|e| anyhow!("--hidden: {e}"))?;
    let effects = match &args.effects {
        Some(l) => Effect::parse_list(l).map_err(|e| anyhow!("--effects: {e}"))?,
        None => EffectSwitches::default()
            .enabled()
            .into_iter()
            .filter(|e| !hidden.contains(e))
            .collect(),
    };
    let mut spec = SynthSpec::new(&args.scenario, effects, hidden);
    spec.controller = ControllerMode::from_name(&args.controller)
        .ok_or_else(|| anyhow!("unknown controller `{}`", args.controller))?;
    for kv in &args.effect_params {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| anyhow!("--effect-param `{kv}`: expected NAME=VALUE"))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| anyhow!("--effect-param `{kv}`: `{v}` is not a number"))?;
        spec.effect_params.push((k.trim().to_string(), v));
    }
    spec.noise = match args.noise.as_str() {
        "typical" => RigNoise::typical(),
        "off" => RigNoise::off(),
        other => {
            let parts: Vec<f64> = other
                .split(',')
                .map(|s| s.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| anyhow!("--noise `{other}`: expected typical, off or FORCE_N,CURRENT_A[,FRICTION_REL]"))?;
            let mut n = RigNoise::typical();
            n.force_noise = parts.first().copied().unwrap_or(n.force_noise);
            n.current_noise = parts.get(1).copied().unwrap_or(n.current_noise);
            n.friction_fluctuation = parts.get(2).copied().unwrap_or(n.friction_fluctuation);
            n
        }
    };
    spec.noise.seed = args.seed;
    spec.step = args.step;
    let mut outputs = output::Outputs::new(args.force);
    let at = outputs.file("--out", &args.out)?;
    let m = synth::synthesize(&spec)?;
    data::write_csv(&m, &synth::PEDAL_ORDER, &at, true)?;
    outputs.commit()?;
    eprintln!(
        "wrote {} samples ({:.2} s) to {}",
        m.len(),
        m.duration(),
        args.out.display()
    );
    Ok(())
}

#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  mrpedal synth --scenario ramp-medium --hidden friction --out rec.csv\n  mrpedal compare rec.csv --report compare-report"
)]
pub struct CompareArgs {
    /// The record: a CSV with a header row (columns and units: docs/measurement.md; `--column`, `--unit` map others).
    pub data: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Write a self-contained report.html (and its plots, an index.md) into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Print one versioned JSON document on stdout instead of the text (`mrpedal schema` gives its schema).
    #[arg(long)]
    pub json: bool,
    /// Overwrite existing output files and replace an existing report folder.
    #[arg(long)]
    pub force: bool,
    /// Exit with status 3 when the verdict is `unexplained` (for CI jobs that gate on the model).
    #[arg(long)]
    pub fail_on_unexplained: bool,
}

#[derive(clap::Args)]
#[command(after_help = "Example:\n  mrpedal diagnose rec.csv --json | jq .ranking")]
pub struct DiagnoseArgs {
    /// The record: a CSV with a header row (columns and units: docs/measurement.md; `--column`, `--unit` map others).
    pub data: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Write a self-contained report.html (and its plots, an index.md) into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Print one versioned JSON document on stdout instead of the text (`mrpedal schema` gives its schema).
    #[arg(long)]
    pub json: bool,
    /// Overwrite existing output files and replace an existing report folder.
    #[arg(long)]
    pub force: bool,
    /// Exit with status 3 when the verdict is `unexplained` (for CI jobs that gate on the model).
    #[arg(long)]
    pub fail_on_unexplained: bool,
}

#[derive(clap::Args)]
#[command(after_help = "Example:\n  mrpedal fit rec.csv --add friction --out cal.json")]
pub struct FitArgs {
    /// The record: a CSV with a header row (columns and units: docs/measurement.md; `--column`, `--unit` map others).
    pub data: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Effect(s) to switch on and calibrate (repeatable or comma-separated).
    #[arg(long, required = true)]
    pub add: Vec<String>,
    /// Write the calibrated parameter file here.
    #[arg(long, value_name = "params.json")]
    pub out: Option<PathBuf>,
    /// Write a self-contained report.html (and its plots, an index.md) into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Print one versioned JSON document on stdout instead of the text (`mrpedal schema` gives its schema).
    #[arg(long)]
    pub json: bool,
    /// Overwrite existing output files and replace an existing report folder.
    #[arg(long)]
    pub force: bool,
    /// Exit with status 3 when the verdict is `unexplained` (for CI jobs that gate on the model).
    #[arg(long)]
    pub fail_on_unexplained: bool,
}

#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  mrpedal calibrate rec.csv --holdout 0.25 --out cal.json --report calibrate-report\n  mrpedal simulate --scenario ramp-low --params cal.json --out model.csv"
)]
pub struct CalibrateArgs {
    /// The record: a CSV with a header row (columns and units: docs/measurement.md; `--column`, `--unit` map others).
    pub data: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub check: ValidationOptions,
    /// Write the calibrated parameter file here.
    #[arg(long, value_name = "params.json")]
    pub out: Option<PathBuf>,
    /// Write a self-contained report.html (and its plots, an index.md) into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// At most this many rounds of diagnose, add, fit.
    #[arg(long, default_value_t = 7)]
    pub max_rounds: usize,
    /// Print one versioned JSON document on stdout instead of the text (`mrpedal schema` gives its schema).
    #[arg(long)]
    pub json: bool,
    /// Overwrite existing output files and replace an existing report folder.
    #[arg(long)]
    pub force: bool,
    /// Exit with status 3 when the verdict is `unexplained` (for CI jobs that gate on the model).
    #[arg(long)]
    pub fail_on_unexplained: bool,
}

/// A spinner on a terminal while simulations run; hidden otherwise.
fn progress(message: &str, json: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if json || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} [{elapsed}] {pos} simulations")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    bar.set_message(message.to_string());
    bar
}

pub fn compare(args: CompareArgs) -> Result<()> {
    let fail = args.fail_on_unexplained;
    super::verdict_exit(fail, compare_run(args)?)
}

fn compare_run(args: CompareArgs) -> Result<Verdict> {
    let staged = output::measurement(args.force, args.json, None, args.report.as_deref())?;
    let c = workflow::compare(&args.model, &args.data, &staged.options())?;
    staged.commit()?;
    if args.json {
        super::print_json(&c.document())?;
        return Ok(c.adequacy.verdict);
    }
    println!(
        "{} with effects [{}]",
        c.comparison.source,
        c.subject.effects.join(", ")
    );
    print_warnings(&c.warnings);
    print!("{}", report::comparison_table(&c.comparison));
    println!("{}", c.adequacy.message);
    Ok(c.adequacy.verdict)
}

fn print_warnings(warnings: &[Warning]) {
    for w in warnings {
        println!("warning: {}", w.message);
    }
}

pub fn diagnose(args: DiagnoseArgs) -> Result<()> {
    let fail = args.fail_on_unexplained;
    super::verdict_exit(fail, diagnose_run(args)?)
}

fn diagnose_run(args: DiagnoseArgs) -> Result<Verdict> {
    let staged = output::measurement(args.force, args.json, None, args.report.as_deref())?;
    let bar = progress("diagnosing", args.json);
    let tick = || bar.inc(1);
    let d = workflow::diagnose(&args.model, &args.data, &staged.options(), Some(&tick))?;
    bar.finish_and_clear();
    staged.commit()?;
    if args.json {
        super::print_json(&d.document())?;
        return Ok(d.diagnosis.adequacy.verdict);
    }
    let diagnosis = &d.diagnosis;
    println!(
        "{}: model [{}], force MAE {:.3} N (RMSE {:.3} N)",
        d.subject.source,
        d.subject.effects.join(", "),
        diagnosis.baseline.mae_force,
        diagnosis.baseline.rmse_force,
    );
    print_warnings(&d.warnings);
    for p in &diagnosis.reference_parameters {
        println!(
            "    fitted: {} (was {})",
            p.display(),
            crate::params::significant(p.start)
        );
    }
    for (k, c) in diagnosis.ranking.iter().enumerate() {
        println!("{:>2}. {}", k + 1, c.explanation);
    }
    println!("{}", diagnosis.summary);
    Ok(d.diagnosis.adequacy.verdict)
}

pub fn fit(args: FitArgs) -> Result<()> {
    let fail = args.fail_on_unexplained;
    super::verdict_exit(fail, fit_run(args)?)
}

fn fit_run(args: FitArgs) -> Result<Verdict> {
    let staged = output::measurement(
        args.force,
        args.json,
        args.out.as_deref(),
        args.report.as_deref(),
    )?;
    let bar = progress("fitting", args.json);
    let tick = || bar.inc(1);
    let f = workflow::fit(
        &args.model,
        &args.data,
        &args.add,
        &staged.options(),
        Some(&tick),
    )?;
    bar.finish_and_clear();
    staged.commit()?;
    if args.json {
        super::print_json(&f.document())?;
        return Ok(f.adequacy.verdict);
    }
    println!(
        "{}: added [{}]; force MAE {:.3} → {:.3} N, RMSE {:.3} → {:.3} N ({} iterations, {} simulations)",
        f.subject.source,
        f.added.join(", "),
        f.before.force.mae,
        f.after.force.mae,
        f.before.force.rmse,
        f.after.force.rmse,
        f.outcome.iterations,
        f.outcome.simulations
    );
    for p in &f.outcome.params {
        println!(
            "  {} = {:.6} ± {:.6} {} (start {:.6})",
            p.name, p.value, p.std_error, p.unit, p.start
        );
    }
    print_warnings(&f.warnings);
    println!("after:");
    print!("{}", report::comparison_table(&f.after));
    println!("{}", f.adequacy.message);
    Ok(f.adequacy.verdict)
}

fn print_round(r: &Round) {
    let did = match r.action {
        Action::Start => r.why.clone(),
        _ => r.label(),
    };
    println!(
        "round {}: {did}: force MAE {:.3} N, RMSE {:.3} N{}",
        r.round,
        r.mae_force,
        r.rmse_force,
        r.validation_rmse_force
            .map(|v| format!(", validation RMSE {v:.3} N"))
            .unwrap_or_default()
    );
    if r.action != Action::Start {
        println!("    why: {}", r.why);
        for m in &r.moved {
            println!("    moved: {}", m.display());
        }
    }
}

pub fn calibrate(args: CalibrateArgs) -> Result<()> {
    let fail = args.fail_on_unexplained;
    super::verdict_exit(fail, calibrate_run(args)?)
}

fn calibrate_run(args: CalibrateArgs) -> Result<Verdict> {
    let staged = output::measurement(
        args.force,
        args.json,
        args.out.as_deref(),
        args.report.as_deref(),
    )?;
    let outputs = staged.options();
    let bar = progress("calibrating", args.json);
    let tick = || bar.inc(1);
    let on_round = |r: &Round| {
        if !args.json {
            bar.suspend(|| print_round(r));
        }
    };
    let c = workflow::calibrate(
        &args.model,
        &args.data,
        &args.check,
        args.max_rounds,
        &outputs,
        Some(&tick),
        on_round,
    )?;
    bar.finish_and_clear();
    staged.commit()?;
    if args.json {
        super::print_json(&c.document())?;
        return Ok(c.calibration.adequacy.verdict);
    }
    println!(
        "added [{}]; force MAE {:.3} → {:.3} N; {}",
        c.calibration.added.join(", "),
        c.before.force.mae,
        c.after.force.mae,
        study::summary(&c.calibration)
    );
    print_warnings(&c.warnings);
    if let Some(v) = &c.validation {
        println!(
            "validation {}: force MAE {:.3} N, RMSE {:.3} N",
            v.source, v.force.mae, v.force.rmse
        );
    }
    Ok(c.calibration.adequacy.verdict)
}
