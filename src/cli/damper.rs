//! `--rig damper`: the calibrate and compare workflow on a bare MR damper on
//! a test machine (issue 5), on the generic machinery of `crate::measurement`.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use serde_json::json;

use crate::damper_rig::DamperRigModel;
use crate::measurement::data::{ReadOptions, read_csv};
use crate::measurement::diagnose::{self, Calibration, Options, Round};
use crate::measurement::{Drive, Measurement, ModelUnderTest};

use super::plot::{Panel, Series, write_svg};

/// What the damper commands need to know.
pub struct DamperJob<'a> {
    pub file: &'a Path,
    pub columns: &'a [String],
    pub units: &'a [String],
    /// `A` or `V`.
    pub command_unit: &'a str,
    /// A saved damper parameter file to start from (compare) or instead of the Bingham start.
    pub params: Option<&'a Path>,
    pub validate: Option<&'a Path>,
    /// Hold out this final fraction of `file` as validation data.
    pub holdout: Option<f64>,
    pub report: Option<&'a Path>,
    pub out: Option<&'a Path>,
    pub force: bool,
    pub json: bool,
    pub max_rounds: usize,
}

fn read(job: &DamperJob, path: &Path, model: &DamperRigModel) -> Result<Measurement> {
    let mut options = ReadOptions::new(model.columns());
    options.rename = ReadOptions::parse_mapping(job.columns, "column").map_err(|e| anyhow!(e))?;
    options.units = ReadOptions::parse_mapping(job.units, "unit").map_err(|e| anyhow!(e))?;
    // The command's unit is the rig's: `--command-unit V` reads volts unless mapped otherwise.
    options
        .units
        .entry("command".into())
        .or_insert_with(|| job.command_unit.to_string());
    Ok(read_csv(path, &options)?)
}

fn start_model(job: &DamperJob) -> Result<DamperRigModel> {
    match job.params {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            DamperRigModel::from_json(&text, &path.display().to_string()).map_err(|e| anyhow!(e))
        }
        None => DamperRigModel::bingham(job.command_unit).map_err(|e| anyhow!(e)),
    }
}

/// The data to fit and the data to validate on.
fn split(job: &DamperJob, model: &DamperRigModel) -> Result<(Measurement, Option<Measurement>)> {
    let data = read(job, job.file, model)?;
    match (job.validate, job.holdout) {
        (Some(_), Some(_)) => bail!("--validate and --holdout exclude each other"),
        (Some(path), None) => Ok((data, Some(read(job, path, model)?))),
        (None, Some(fraction)) => {
            if !(fraction > 0.0 && fraction < 0.9) {
                bail!("--holdout {fraction}: must be between 0 and 0.9");
            }
            let cut = ((1.0 - fraction) * data.len() as f64).round() as usize;
            if cut < 10 || data.len() - cut < 10 {
                bail!("--holdout {fraction}: too few samples on one side of the split");
            }
            let mut held = data.slice(cut..data.len());
            held.source = format!("{} (last {:.0} %)", data.source, 100.0 * fraction);
            Ok((data.slice(0..cut), Some(held)))
        }
        (None, None) => Ok((data, None)),
    }
}

fn options() -> Options {
    Options {
        drive: Drive::OpenLoop,
        ..Options::default()
    }
}

/// `mrpedal calibrate FILE --rig damper ...`
pub fn calibrate(job: &DamperJob) -> Result<()> {
    let start = start_model(job)?;
    let (data, validation) = split(job, &start)?;
    let options = options();
    // The simplest model a user writes first, fitted: round 0 is a fitted Bingham model.
    let (bingham, _) = diagnose::refit(&start, &data, &options, None).map_err(|e| anyhow!(e))?;
    let verbose = !job.json;
    let calibration = diagnose::calibrate(
        bingham.as_ref(),
        &data,
        validation.as_ref(),
        &options,
        job.max_rounds,
        None,
        |round: &Round| {
            if verbose {
                print_round(round);
            }
        },
    )
    .map_err(|e| anyhow!(e))?;
    if verbose {
        println!("{}", calibration.final_diagnosis.summary);
    }
    if let Some(out) = job.out {
        let file =
            crate::measurement::data::create_output(out, job.force).map_err(|e| anyhow!(e))?;
        let text = calibration.model.parameter_file(Some(format!(
            "calibrated on {} by mrpedal calibrate --rig damper",
            data.source
        )));
        std::io::Write::write_all(&mut std::io::BufWriter::new(file), text.as_bytes())?;
        if verbose {
            println!("parameters written to {}", out.display());
        }
    }
    if let Some(dir) = job.report {
        write_report(
            dir,
            bingham.as_ref(),
            &calibration,
            &data,
            validation.as_ref(),
        )?;
        if verbose {
            println!("report written to {}", dir.join("index.md").display());
        }
    }
    if job.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&calibration_json(&calibration))?
        );
    }
    Ok(())
}

fn print_round(r: &Round) {
    let validation = r
        .validation_rmse_force
        .map(|v| format!(", validation RMSE {v:.1} N"))
        .unwrap_or_default();
    println!(
        "round {}: {:<20} RMSE {:.1} N, MAE {:.1} N{validation}",
        r.round,
        r.added.as_deref().unwrap_or("bingham (fitted)"),
        r.rmse_force,
        r.mae_force
    );
    if r.added.is_some() {
        println!("    why: {}", r.why);
    }
}

fn calibration_json(c: &Calibration) -> serde_json::Value {
    let first = &c.rounds[0];
    let last = c.rounds.last().unwrap_or(first);
    let mut parameters = BTreeMap::new();
    for r in &c.rounds {
        for p in &r.parameters {
            parameters.insert(
                p.name.clone(),
                json!({"value": p.value, "std_error": p.std_error, "unit": p.unit}),
            );
        }
    }
    json!({
        "rig": "damper",
        "rounds": c.rounds.iter().map(|r| json!({
            "round": r.round,
            "added": r.added,
            "why": r.why,
            "rmse_force": r.rmse_force,
            "mae_force": r.mae_force,
            "validation_rmse_force": r.validation_rmse_force,
            "validation_mae_force": r.validation_mae_force,
        })).collect::<Vec<_>>(),
        "before": {"rmse_force": first.rmse_force, "mae_force": first.mae_force},
        "after": {"rmse_force": last.rmse_force, "mae_force": last.mae_force},
        "added": c.added,
        "validation": last.validation_rmse_force.map(|rmse| json!({
            "rmse_force": rmse,
            "mae_force": last.validation_mae_force,
        })),
        "parameters": parameters,
        "summary": c.final_diagnosis.summary,
    })
}

/// The model of each round, rebuilt from the fitted parameters the round reports.
fn models_by_round(
    start: &dyn ModelUnderTest,
    c: &Calibration,
) -> Result<Vec<Box<dyn ModelUnderTest>>> {
    let mut model = start.clone_box();
    let mut out = vec![model.clone_box()];
    for r in &c.rounds[1..] {
        for effect in r.added.iter().flat_map(|a| a.split('+')) {
            model.set_enabled(effect, true).map_err(|e| anyhow!(e))?;
        }
        let handles = model.fitted_parameters();
        for p in &r.parameters {
            if let Some(h) = handles.iter().find(|h| h.name == p.name) {
                model.set(h, p.value);
            }
        }
        out.push(model.clone_box());
    }
    Ok(out)
}

/// Force–velocity and force–displacement loops, measured and model, over a
/// short window after each round, and the error per round.
fn write_report(
    dir: &Path,
    start: &dyn ModelUnderTest,
    c: &Calibration,
    data: &Measurement,
    validation: Option<&Measurement>,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let shown = validation.unwrap_or(data);
    // A 0.15 s window in the middle of the shown record: a few loops, legible.
    let mid = shown.len() / 2;
    let span = shown
        .time
        .iter()
        .skip(mid)
        .take_while(|&&t| t - shown.time[mid] < 0.15)
        .count()
        .max(2);
    let window = shown.slice(mid..(mid + span).min(shown.len()));
    let x = window.require("displacement").map_err(|e| anyhow!(e))?;
    let f = window.require("force").map_err(|e| anyhow!(e))?;
    let v: Vec<f64> = match window.channel("velocity") {
        Some(v) => v.to_vec(),
        None => crate::measurement::regimes::local_slope(&window.time, x, 0.002),
    };
    let measured_fv: Vec<(f64, f64)> = v.iter().zip(f).map(|(a, b)| (a * 100.0, *b)).collect();
    let measured_fx: Vec<(f64, f64)> = x.iter().zip(f).map(|(a, b)| (a * 100.0, *b)).collect();
    let models = models_by_round(start, c)?;
    let mut page = String::from("# Damper calibration\n\n");
    page.push_str(&format!(
        "Fitted on `{}`{}. Loops: a 0.15 s window of `{}` starting at t = {:.2} s.\n\n",
        data.source,
        validation
            .map(|v| format!(", validated on `{}`", v.source))
            .unwrap_or_default(),
        shown.source,
        window.time[0]
    ));
    page.push_str("| round | added | RMSE (N) | validation RMSE (N) |\n|---|---|---|---|\n");
    for (round, model) in c.rounds.iter().zip(&models) {
        let label = round
            .added
            .clone()
            .unwrap_or_else(|| "bingham (fitted)".into());
        page.push_str(&format!(
            "| {} | {} | {:.1} | {} |\n",
            round.round,
            label,
            round.rmse_force,
            round
                .validation_rmse_force
                .map(|v| format!("{v:.1}"))
                .unwrap_or_else(|| "-".into())
        ));
        let predicted = model
            .simulate(&window, Drive::OpenLoop)
            .map_err(|e| anyhow!(e))?
            .force;
        let model_fv: Vec<(f64, f64)> = v
            .iter()
            .zip(&predicted)
            .map(|(a, b)| (a * 100.0, *b))
            .collect();
        let model_fx: Vec<(f64, f64)> = x
            .iter()
            .zip(&predicted)
            .map(|(a, b)| (a * 100.0, *b))
            .collect();
        let name = format!("round{}_loops.svg", round.round);
        let title_v = format!("round {}: {} - force against velocity", round.round, label);
        let title_x = format!("round {}: force against displacement", round.round);
        write_svg(
            &dir.join(&name),
            &[
                Panel {
                    title: &title_v,
                    x_label: "velocity (cm/s)",
                    y_label: "force (N)",
                    series: vec![
                        Series::reference("measured", measured_fv.clone()),
                        Series::new("model", model_fv),
                    ],
                },
                Panel {
                    title: &title_x,
                    x_label: "displacement (cm)",
                    y_label: "force (N)",
                    series: vec![
                        Series::reference("measured", measured_fx.clone()),
                        Series::new("model", model_fx),
                    ],
                },
            ],
        )?;
        page.push_str(&format!("\n![round {}]({name})\n", round.round));
    }
    let rounds: Vec<(f64, f64)> = c
        .rounds
        .iter()
        .map(|r| (r.round as f64, r.rmse_force))
        .collect();
    let mut series = vec![Series::new("fitted data", rounds)];
    let held: Vec<(f64, f64)> = c
        .rounds
        .iter()
        .filter_map(|r| r.validation_rmse_force.map(|v| (r.round as f64, v)))
        .collect();
    if !held.is_empty() {
        series.push(Series::new("validation data", held));
    }
    write_svg(
        &dir.join("error_by_round.svg"),
        &[Panel {
            title: "force RMSE after each round",
            x_label: "round",
            y_label: "RMSE (N)",
            series,
        }],
    )?;
    page.push_str("\n![error by round](error_by_round.svg)\n");
    std::fs::write(dir.join("index.md"), page)
        .with_context(|| format!("cannot write {}", dir.display()))?;
    Ok(())
}
