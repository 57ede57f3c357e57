//! `synth`, `compare`, `diagnose`, `fit`, `calibrate`: the model against measurements.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use serde_json::{Value, json};

use crate::controller::ControllerMode;
use crate::damper_rig::DamperRigModel;
use crate::effects::Effect;
use crate::measurement::data::{self, ReadOptions};
use crate::measurement::diagnose::{self, Comparison, Options};
use crate::measurement::fit::{self, FittedParam, Problem};
use crate::measurement::pedal::PedalModel;
use crate::measurement::report;
use crate::measurement::synth::{self, SynthSpec};
use crate::measurement::{Drive, Measurement, ModelUnderTest};
use crate::params::{EffectSwitches, RigNoise};

/// Model options shared by compare, diagnose, fit and calibrate.
#[derive(clap::Args, Clone, Debug)]
pub struct ModelArgs {
    /// The rig the record comes from: `pedal` (the pedal simulator) or
    /// `damper` (a bare MR damper on a test machine).
    #[arg(long, default_value = "pedal")]
    pub rig: String,
    /// Unit of the damper's command: `A` (coil current) or `V` (driver voltage).
    #[arg(long, default_value = "A", value_name = "A|V")]
    pub command_unit: String,
    /// Effects the model has switched on, comma-separated (`none`, `all`); default: the pedal as built.
    #[arg(long)]
    pub effects: Option<String>,
    /// Controller mode the rig ran (open-loop, rtzrc, pid, rtz-only, tracking-only).
    #[arg(long)]
    pub controller: Option<String>,
    /// Drive the plant with the measured coil current instead of the model's controller.
    #[arg(long)]
    pub open_loop: bool,
    /// Start from this parameter file (JSON, `mrpedal-parameters`).
    #[arg(long, value_name = "FILE.json")]
    pub params: Option<PathBuf>,
    /// Column mapping `CANONICAL=NAME_IN_FILE`, e.g. `pedal_force=F` (repeatable).
    #[arg(long = "column", value_name = "NAME=COL")]
    pub columns: Vec<String>,
    /// Unit of a column in the file, e.g. `pedal_displacement=cm` (repeatable).
    #[arg(long = "unit", value_name = "NAME=UNIT")]
    pub units: Vec<String>,
    /// Also fit a constant force-sensor offset (nuisance parameter).
    #[arg(long)]
    pub offset: bool,
    /// Maximum Levenberg–Marquardt iterations per fit.
    #[arg(long, default_value_t = 25)]
    pub max_iterations: usize,
}

#[derive(clap::Args)]
pub struct SynthArgs {
    /// Scenario name (ramp-low, ramp-medium, ramp-high, intermittent, emergency, normal, stepped, static).
    #[arg(long)]
    pub scenario: String,
    #[arg(long, default_value = "rtzrc")]
    pub controller: String,
    /// Effects of the model the data is meant for (default: the pedal as built minus the hidden ones).
    #[arg(long)]
    pub effects: Option<String>,
    /// Effects switched on in the truth only, comma-separated.
    #[arg(long, default_value = "none")]
    pub hidden: String,
    /// A truth parameter, e.g. `spring.stiffness=150` (repeatable).
    #[arg(long = "effect-param", value_name = "NAME=VALUE")]
    pub effect_params: Vec<String>,
    /// Sensor noise: `typical`, `off`, or `FORCE_N,CURRENT_A[,FRICTION_REL]`.
    #[arg(long, default_value = "typical")]
    pub noise: String,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Sample step, s.
    #[arg(long, default_value_t = 0.001)]
    pub step: f64,
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
}

#[derive(clap::Args)]
pub struct CompareArgs {
    pub data: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Write plots and an index.md into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
    /// Overwrite an existing report.
    #[arg(long)]
    pub force: bool,
}

#[derive(clap::Args)]
pub struct DiagnoseArgs {
    pub data: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
    #[arg(long)]
    pub force: bool,
}

#[derive(clap::Args)]
pub struct FitArgs {
    pub data: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Effect(s) to switch on and calibrate (repeatable or comma-separated).
    #[arg(long, required = true)]
    pub add: Vec<String>,
    /// Write the calibrated parameter file here.
    #[arg(long, value_name = "params.json")]
    pub out: Option<PathBuf>,
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
}

#[derive(clap::Args)]
pub struct CalibrateArgs {
    pub data: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Held-out record to check the calibrated model on (nothing is fitted to it).
    #[arg(long, value_name = "OTHER.csv")]
    pub validate: Option<PathBuf>,
    /// Write the calibrated parameter file here.
    #[arg(long, value_name = "params.json")]
    pub out: Option<PathBuf>,
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    #[arg(long, default_value_t = 7)]
    pub max_rounds: usize,
    /// Hold out this final fraction of the record as validation data (instead of --validate).
    #[arg(long, value_name = "FRACTION")]
    pub holdout: Option<f64>,
    #[arg(long)]
    pub json: bool,
    #[arg(long)]
    pub force: bool,
}

/// The model the options describe. Other rigs plug in here.
pub fn build_model(
    args: &ModelArgs,
    data: Option<&Measurement>,
) -> Result<Box<dyn ModelUnderTest>> {
    match args.rig.as_str() {
        "pedal" => {
            // The controller the rig ran: from the options, else from the record's metadata.
            let mode = args
                .controller
                .as_deref()
                .or_else(|| data.and_then(|d| d.meta("controller")));
            let mut params = super::simulate::model_params(
                args.params.as_deref(),
                mode,
                args.effects.as_deref(),
            )?;
            params.noise = RigNoise::off();
            Ok(Box::new(PedalModel::new(params)))
        }
        "damper" => {
            let model = match &args.params {
                Some(p) => {
                    let text = std::fs::read_to_string(p)
                        .with_context(|| format!("cannot read {}", p.display()))?;
                    DamperRigModel::from_json(&text, &p.display().to_string())
                }
                None => DamperRigModel::bingham(&args.command_unit),
            }
            .map_err(|e| anyhow!(e))?;
            if args.effects.is_some() || args.controller.is_some() {
                bail!(
                    "--effects and --controller are pedal options; a damper model starts from --params or from Bingham"
                );
            }
            Ok(Box::new(model))
        }
        other => bail!("unknown rig `{other}`; this build has: pedal, damper"),
    }
}

fn read_options(args: &ModelArgs, model: &dyn ModelUnderTest) -> Result<ReadOptions> {
    let mut o = ReadOptions::new(model.columns());
    o.rename = ReadOptions::parse_mapping(&args.columns, "column").map_err(|e| anyhow!(e))?;
    o.units = ReadOptions::parse_mapping(&args.units, "unit").map_err(|e| anyhow!(e))?;
    Ok(o)
}

/// Reads the record and builds the model for it.
fn load(args: &ModelArgs, path: &Path) -> Result<(Box<dyn ModelUnderTest>, Measurement)> {
    let probe = build_model(args, None)?;
    let data = data::read_csv(path, &read_options(args, probe.as_ref())?)?;
    let model = build_model(args, Some(&data))?;
    Ok((model, data))
}

fn options(args: &ModelArgs) -> Options {
    Options {
        // A test machine imposes motion and command: there is no loop to close.
        drive: if args.open_loop || args.rig == "damper" {
            Drive::OpenLoop
        } else {
            Drive::ClosedLoop
        },
        force_offset: args.offset,
        max_iterations: args.max_iterations,
        weights: None,
    }
}

/// Refuses to touch an existing report without --force, before any work is done.
fn guard_report(dir: &Option<PathBuf>, force: bool) -> Result<()> {
    if let Some(d) = dir
        && d.join("index.md").exists()
        && !force
    {
        bail!(
            "{}: a report already exists there; pass --force to overwrite it",
            d.display()
        );
    }
    Ok(())
}

fn guard_file(path: &Option<PathBuf>, force: bool) -> Result<()> {
    if let Some(p) = path
        && p.exists()
        && !force
    {
        bail!(
            "{}: already exists; pass --force to overwrite it",
            p.display()
        );
    }
    Ok(())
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

fn stats_json(c: &Comparison) -> Value {
    json!({
        "mae_force": c.force.mae,
        "rmse_force": c.force.rmse,
        "max_force": c.force.max_abs,
        "mae_current": c.current.map(|s| s.mae),
        "regimes": c.regimes,
    })
}

fn params_json(params: &[FittedParam]) -> Value {
    let mut m = serde_json::Map::new();
    for p in params {
        m.insert(
            p.name.clone(),
            json!({"value": p.value, "std_error": p.std_error, "unit": p.unit, "start": p.start, "effect": p.effect}),
        );
    }
    Value::Object(m)
}

fn print_comparison(title: &str, c: &Comparison) {
    println!("{title}");
    print!("{}", report::comparison_table(c));
}

fn report_plots(
    dir: &Path,
    prefix: &str,
    model: &dyn ModelUnderTest,
    data: &Measurement,
    c: &Comparison,
) -> Result<String> {
    let (fc, cc) = fit::channels_of(model);
    let disp = model
        .columns()
        .iter()
        .find(|c| c.quantity == crate::measurement::Quantity::Length)
        .map(|c| c.name)
        .unwrap_or("displacement");
    report::comparison_plots(dir, prefix, data, c, fc, disp, cc).map_err(|e| anyhow!(e))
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
    guard_file(&Some(args.out.clone()), args.force)?;
    let m = synth::synthesize(&spec).map_err(|e| anyhow!(e))?;
    data::write_csv(&m, &synth::PEDAL_ORDER, &args.out, args.force).map_err(|e| anyhow!(e))?;
    eprintln!(
        "wrote {} samples ({:.2} s) to {}",
        m.len(),
        m.duration(),
        args.out.display()
    );
    Ok(())
}

pub fn compare(args: CompareArgs) -> Result<()> {
    guard_report(&args.report, args.force)?;
    let (model, data) = load(&args.model, &args.data)?;
    let o = options(&args.model);
    let c = diagnose::compare(model.as_ref(), &data, o.drive, 0.0).map_err(|e| anyhow!(e))?;
    if let Some(dir) = &args.report {
        let mut body = report::comparison_table(&c);
        body.push_str(&report_plots(dir, "", model.as_ref(), &data, &c)?);
        report::write_page(dir, &format!("Compare: {}", data.source), &body, args.force)
            .map_err(|e| anyhow!(e))?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "source": c.source, "drive": c.drive, "effects": model.enabled(),
                "samples": c.samples,
                "mae_force": c.force.mae, "rmse_force": c.force.rmse, "max_force": c.force.max_abs,
                "current": c.current, "estimated_force_noise": c.estimated_force_noise,
                "regimes": c.regimes, "worst_windows": c.worst_windows,
            }))?
        );
    } else {
        print_comparison(
            &format!(
                "{} with effects [{}]",
                data.source,
                model.enabled().join(", ")
            ),
            &c,
        );
    }
    Ok(())
}

fn diagnosis_json(d: &diagnose::Diagnosis) -> Value {
    json!({
        "baseline": {"mae_force": d.baseline.mae_force, "rmse_force": d.baseline.rmse_force},
        "refit_existing": {"mae_force": d.refit.mae_force, "rmse_force": d.refit.rmse_force},
        "ranking": d.ranking,
        "pairs": d.pairs,
        "summary": d.summary,
    })
}

pub fn diagnose(args: DiagnoseArgs) -> Result<()> {
    guard_report(&args.report, args.force)?;
    let (model, data) = load(&args.model, &args.data)?;
    let o = options(&args.model);
    let bar = progress("diagnosing", args.json);
    let tick = || bar.inc(1);
    let d = diagnose::diagnose(model.as_ref(), &data, &o, Some(&tick)).map_err(|e| anyhow!(e))?;
    bar.finish_and_clear();
    if let Some(dir) = &args.report {
        let c = diagnose::compare(model.as_ref(), &data, o.drive, 0.0).map_err(|e| anyhow!(e))?;
        let mut body = report::diagnosis_section(&d);
        body.push_str("\n## The model as given\n\n");
        body.push_str(&report::comparison_table(&c));
        body.push_str(&report_plots(dir, "", model.as_ref(), &data, &c)?);
        report::write_page(
            dir,
            &format!("Diagnose: {}", data.source),
            &body,
            args.force,
        )
        .map_err(|e| anyhow!(e))?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&diagnosis_json(&d))?);
    } else {
        println!(
            "{}: model [{}], force MAE {:.3} N (RMSE {:.3} N); existing parameters refitted: MAE {:.3} N",
            data.source,
            model.enabled().join(", "),
            d.baseline.mae_force,
            d.baseline.rmse_force,
            d.refit.mae_force
        );
        for (k, c) in d.ranking.iter().enumerate() {
            println!("{:>2}. {}", k + 1, c.explanation);
        }
        println!("{}", d.summary);
    }
    Ok(())
}

fn write_params(
    path: &Option<PathBuf>,
    model: &dyn ModelUnderTest,
    comment: String,
    force: bool,
) -> Result<()> {
    if let Some(p) = path {
        use std::io::Write;
        let mut f = data::create_output(p, force).map_err(|e| anyhow!(e))?;
        f.write_all(model.parameter_file(Some(comment)).as_bytes())
            .with_context(|| p.display().to_string())?;
    }
    Ok(())
}

pub fn fit(args: FitArgs) -> Result<()> {
    guard_file(&args.out, args.force)?;
    guard_report(&args.report, args.force)?;
    let (model, data) = load(&args.model, &args.data)?;
    let o = options(&args.model);
    let mut add = Vec::new();
    for a in &args.add {
        for e in a.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            add.push(e.to_string());
        }
    }
    let before = diagnose::compare(model.as_ref(), &data, o.drive, 0.0).map_err(|e| anyhow!(e))?;
    let mut m = model.clone_box();
    for e in &add {
        m.set_enabled(e, true).map_err(|e| anyhow!("--add: {e}"))?;
    }
    let bar = progress("fitting", args.json);
    let tick = || bar.inc(1);
    let problem = Problem {
        data: &data,
        drive: o.drive,
        params: m.fitted_parameters(),
        force_offset: o.force_offset,
        weights: fit::Weights::estimate(&data, m.as_ref()),
        max_iterations: o.max_iterations,
    };
    let (fitted, outcome) = fit::fit(m.as_ref(), &problem, Some(&tick)).map_err(|e| anyhow!(e))?;
    bar.finish_and_clear();
    let offset = outcome
        .params
        .iter()
        .find(|p| p.name == fit::FORCE_OFFSET)
        .map(|p| p.value)
        .unwrap_or(0.0);
    let after =
        diagnose::compare(fitted.as_ref(), &data, o.drive, offset).map_err(|e| anyhow!(e))?;
    write_params(
        &args.out,
        fitted.as_ref(),
        format!("mrpedal fit {} --add {}", data.source, add.join(",")),
        args.force,
    )?;
    if let Some(dir) = &args.report {
        let mut body = String::from("## Before\n\n");
        body.push_str(&report::comparison_table(&before));
        body.push_str(&report_plots(
            dir,
            "before_",
            model.as_ref(),
            &data,
            &before,
        )?);
        body.push_str("\n## After\n\n");
        body.push_str(&report::comparison_table(&after));
        body.push_str(&report_plots(
            dir,
            "after_",
            fitted.as_ref(),
            &data,
            &after,
        )?);
        report::write_page(dir, &format!("Fit: {}", data.source), &body, args.force)
            .map_err(|e| anyhow!(e))?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "before": stats_json(&before),
                "after": stats_json(&after),
                "added": add,
                "parameters": params_json(&outcome.params),
                "warnings": outcome.warnings,
                "iterations": outcome.iterations,
                "simulations": outcome.simulations,
            }))?
        );
    } else {
        println!(
            "{}: added [{}]; force MAE {:.3} → {:.3} N, RMSE {:.3} → {:.3} N ({} iterations, {} simulations)",
            data.source,
            add.join(", "),
            before.force.mae,
            after.force.mae,
            before.force.rmse,
            after.force.rmse,
            outcome.iterations,
            outcome.simulations
        );
        for p in &outcome.params {
            println!(
                "  {} = {:.6} ± {:.6} {} (start {:.6})",
                p.name, p.value, p.std_error, p.unit, p.start
            );
        }
        for w in &outcome.warnings {
            println!("  warning: {w}");
        }
        print_comparison("after:", &after);
    }
    Ok(())
}

pub fn calibrate(args: CalibrateArgs) -> Result<()> {
    guard_file(&args.out, args.force)?;
    guard_report(&args.report, args.force)?;
    if args.model.rig == "damper" {
        return super::damper::calibrate(&super::damper::DamperJob {
            file: &args.data,
            columns: &args.model.columns,
            units: &args.model.units,
            command_unit: &args.model.command_unit,
            params: args.model.params.as_deref(),
            validate: args.validate.as_deref(),
            holdout: args.holdout,
            report: args.report.as_deref(),
            out: args.out.as_deref(),
            force: args.force,
            json: args.json,
            max_rounds: args.max_rounds,
        });
    }
    if args.holdout.is_some() {
        bail!(
            "--holdout is implemented for --rig damper; for pedal records pass --validate OTHER.csv"
        );
    }
    let (model, data) = load(&args.model, &args.data)?;
    let validation = match &args.validate {
        Some(p) => {
            let o = read_options(&args.model, model.as_ref())?;
            Some(data::read_csv(p, &o)?)
        }
        None => None,
    };
    let o = options(&args.model);
    let bar = progress("calibrating", args.json);
    let tick = || bar.inc(1);
    let json = args.json;
    let cal = diagnose::calibrate(
        model.as_ref(),
        &data,
        validation.as_ref(),
        &o,
        args.max_rounds,
        Some(&tick),
        |r| {
            if !json {
                bar.suspend(|| {
                    println!(
                        "round {}: {}: force MAE {:.3} N, RMSE {:.3} N{}",
                        r.round,
                        r.added.as_deref().unwrap_or("model as given"),
                        r.mae_force,
                        r.rmse_force,
                        r.validation_rmse_force
                            .map(|v| format!(", validation RMSE {v:.3} N"))
                            .unwrap_or_default()
                    );
                    if r.added.is_some() {
                        println!("    why: {}", r.why);
                    }
                });
            }
        },
    )
    .map_err(|e| anyhow!(e))?;
    bar.finish_and_clear();
    let before = diagnose::compare(model.as_ref(), &data, o.drive, 0.0).map_err(|e| anyhow!(e))?;
    let after = diagnose::compare(cal.model.as_ref(), &data, o.drive, cal.offset)
        .map_err(|e| anyhow!(e))?;
    let val = match &validation {
        Some(v) => Some(
            diagnose::compare(cal.model.as_ref(), v, o.drive, cal.offset)
                .map_err(|e| anyhow!(e))?,
        ),
        None => None,
    };
    write_params(
        &args.out,
        cal.model.as_ref(),
        format!(
            "mrpedal calibrate {}: added {}",
            data.source,
            cal.added.join(",")
        ),
        args.force,
    )?;
    if let Some(dir) = &args.report {
        let mut body = report::rounds_plot(dir, &cal.rounds).map_err(|e| anyhow!(e))?;
        body.push_str("\n## Before\n\n");
        body.push_str(&report::comparison_table(&before));
        body.push_str(&report_plots(
            dir,
            "before_",
            model.as_ref(),
            &data,
            &before,
        )?);
        body.push_str("\n## After\n\n");
        body.push_str(&report::comparison_table(&after));
        body.push_str(&report_plots(
            dir,
            "after_",
            cal.model.as_ref(),
            &data,
            &after,
        )?);
        if let (Some(v), Some(vd)) = (&val, &validation) {
            body.push_str("\n## Validation\n\n");
            body.push_str(&report::comparison_table(v));
            body.push_str(&report_plots(
                dir,
                "validation_",
                cal.model.as_ref(),
                vd,
                v,
            )?);
        }
        body.push_str("\n## What is left\n\n");
        body.push_str(&report::diagnosis_section(&cal.final_diagnosis));
        report::write_page(
            dir,
            &format!("Calibrate: {}", data.source),
            &body,
            args.force,
        )
        .map_err(|e| anyhow!(e))?;
    }
    let final_params = cal
        .rounds
        .last()
        .map(|r| r.parameters.clone())
        .unwrap_or_default();
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "before": stats_json(&before),
                "after": stats_json(&after),
                "added": cal.added,
                "parameters": params_json(&final_params),
                "rounds": cal.rounds.iter().map(|r| json!({
                    "round": r.round, "added": r.added, "why": r.why,
                    "mae_force": r.mae_force, "rmse_force": r.rmse_force,
                    "validation_mae_force": r.validation_mae_force,
                    "validation_rmse_force": r.validation_rmse_force,
                })).collect::<Vec<_>>(),
                "validation": val.as_ref().map(|v| json!({"mae_force": v.force.mae, "rmse_force": v.force.rmse})),
                "remaining": cal.final_diagnosis.summary,
            }))?
        );
    } else {
        println!(
            "added [{}]; force MAE {:.3} → {:.3} N; {}",
            cal.added.join(", "),
            before.force.mae,
            after.force.mae,
            cal.final_diagnosis.summary
        );
        if let Some(v) = &val {
            println!(
                "validation {}: force MAE {:.3} N, RMSE {:.3} N",
                v.source, v.force.mae, v.force.rmse
            );
        }
    }
    Ok(())
}
