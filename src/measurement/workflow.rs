//! The four commands as library functions, for every rig alike: each reads
//! the record, builds the rig's model, does the work, writes the report and
//! the parameter file if asked to, and returns what the command prints.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::adequacy::{self, Adequacy};
use super::calibrate::{Calibration, Round, calibrate as calibration_loop};
use super::data::{self, Measurement, ReadOptions};
use super::diagnose::{self, Comparison, Diagnosis, Options, Validation};
use super::error::{MeasurementError, Result};
use super::fit::{self, FitOutcome, FittedParam, Problem, Weights};
use super::model::{Drive, EffectId, EffectKind, ModelUnderTest};
use super::report;
use super::rigs;
use super::sanity;
use super::screen::{self, Prepared, Screening};
use super::warnings::Warning;

/// Model options shared by compare, diagnose, fit and calibrate.
#[derive(clap::Args, Clone, Debug)]
pub struct ModelOptions {
    /// The rig the record comes from.
    #[arg(long, default_value = rigs::RIGS[0].name,
          value_parser = clap::builder::PossibleValuesParser::new(rigs::names()))]
    pub rig: String,
    /// Damper rig: unit of the command, `A` (coil current) or `V` (driver voltage); default A.
    #[arg(long, value_name = "A|V")]
    pub command_unit: Option<String>,
    /// Physical effects the model has switched on, comma-separated (`none`, `all`); default:
    /// the rig's start. Sensor faults (`sensor.*`) named here are switched on too.
    #[arg(long)]
    pub effects: Option<String>,
    /// Pedal rig: controller mode the rig ran (open-loop, rtzrc, pid, rtz-only, tracking-only).
    #[arg(long)]
    pub controller: Option<String>,
    /// Drive the plant with the measured command instead of the model's controller.
    #[arg(long)]
    pub open_loop: bool,
    /// Start from this parameter file (JSON, as `fit --out` writes it for the rig).
    #[arg(long, value_name = "FILE.json")]
    pub params: Option<PathBuf>,
    /// Column mapping `CANONICAL=NAME_IN_FILE`, e.g. `pedal_force=F` (repeatable).
    #[arg(long = "column", value_name = "NAME=COL")]
    pub columns: Vec<String>,
    /// Unit of a column in the file, e.g. `pedal_displacement=cm` (repeatable).
    #[arg(long = "unit", value_name = "NAME=UNIT")]
    pub units: Vec<String>,
    /// Start with the force-sensor offset (`sensor.force_offset`) switched on.
    #[arg(long)]
    pub offset: bool,
    /// Maximum Levenberg–Marquardt iterations per fit.
    #[arg(long, default_value_t = 25)]
    pub max_iterations: usize,
    /// Where the controller's updates fall on the record's clock, s past each
    /// PWM period (default: estimated from the record, closed loop).
    #[arg(long, value_name = "SECONDS")]
    pub control_phase: Option<f64>,
}

impl Default for ModelOptions {
    fn default() -> Self {
        Self {
            rig: rigs::RIGS[0].name.to_string(),
            command_unit: None,
            effects: None,
            controller: None,
            open_loop: false,
            params: None,
            columns: Vec::new(),
            units: Vec::new(),
            offset: false,
            max_iterations: 25,
            control_phase: None,
        }
    }
}

/// Where calibrate checks its result: another record, or the end of this one.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ValidationOptions {
    /// Held-out record to check the calibrated model on (nothing is fitted to it).
    #[arg(long, value_name = "OTHER.csv")]
    pub validate: Option<PathBuf>,
    /// Hold out this final fraction of the record as validation data (instead of --validate).
    #[arg(long, value_name = "FRACTION")]
    pub holdout: Option<f64>,
}

/// What a command writes besides what it prints.
#[derive(Clone, Copy, Debug, Default)]
pub struct Outputs<'a> {
    /// `report.html` (self-contained), plots and an `index.md` into this directory.
    pub report: Option<&'a Path>,
    /// The calibrated parameter file (fit, calibrate).
    pub params: Option<&'a Path>,
    /// Replace existing outputs.
    pub force: bool,
}

impl Outputs<'_> {
    /// Refuses existing outputs without `force` before any work is done.
    fn guard(&self) -> Result<()> {
        if let Some(p) = self.params {
            data::guard_output(p, self.force)?;
        }
        if let Some(d) = self.report {
            data::guard_output(&d.join("index.md"), self.force)?;
            data::guard_output(&d.join("report.html"), self.force)?;
        }
        Ok(())
    }

    fn write_params(&self, model: &dyn ModelUnderTest, comment: String) -> Result<()> {
        match self.params {
            Some(path) => {
                data::write_output(path, &model.parameter_file(Some(comment))?, self.force)
            }
            None => Ok(()),
        }
    }
}

/// A record and the rig's model for it, as the options describe them.
pub struct Study {
    pub model: Box<dyn ModelUnderTest>,
    pub data: Measurement,
    pub options: Options,
    /// What a glance at the record shows (units, sampling, its time base), before any model runs.
    pub warnings: Vec<Warning>,
    /// Its noise, the samples set apart, whether it excites the model.
    pub screening: Screening,
    read: ReadOptions,
}

impl Study {
    /// Reads `record` with the rig's columns and builds the rig's model for it.
    pub fn open(options: &ModelOptions, record: &Path) -> Result<Self> {
        let rig = rigs::by_name(&options.rig)?;
        // The columns come from the model, the model may need the record's metadata.
        let probe = (rig.build)(options, None)?;
        let mut read = ReadOptions::new(probe.columns());
        read.rename = ReadOptions::parse_mapping(&options.columns, "column")?;
        read.units = ReadOptions::parse_mapping(&options.units, "unit")?;
        let mut data = data::read_csv(record, &read)?;
        let mut model = (rig.build)(options, Some(&data))?;
        if let Some(list) = &options.effects {
            switch_exactly(model.as_mut(), list)?;
        }
        if options.offset {
            let offset = model.effect("sensor.force_offset")?;
            model.set_enabled(offset, true);
        }
        let drives = model.drives();
        let drive = if options.open_loop {
            Drive::OpenLoop
        } else {
            drives[0]
        };
        if !drives.contains(&drive) {
            return Err(MeasurementError::option(
                "--open-loop",
                format!("the {} rig is not driven that way", model.rig()),
            ));
        }
        let time_unit = read.units.get("time").map(String::as_str);
        let Prepared {
            screening,
            weights,
            notes,
        } = screen::prepare(
            model.as_mut(),
            &mut data,
            drive,
            time_unit,
            options.control_phase,
        )?;
        let mut warnings =
            sanity::check(&data, &read.columns, &read.units, model.input_smoothing());
        warnings.extend(notes);
        Ok(Self {
            model,
            data,
            options: Options {
                drive,
                max_iterations: options.max_iterations,
                weights: Some(weights),
            },
            warnings,
            screening,
            read,
        })
    }

    /// Another record read, its time base and samples set apart as this one's.
    fn read_other(&self, path: &Path) -> Result<Measurement> {
        let mut data = data::read_csv(path, &self.read)?;
        screen::time_base(
            &mut data,
            self.model.as_ref(),
            self.read.units.get("time").map(String::as_str),
        )?;
        screen::screen(&mut data, self.model.as_ref());
        Ok(data)
    }

    /// The record to validate on; a held-out end is taken off the fitted data.
    fn validation(&mut self, options: &ValidationOptions) -> Result<Option<Validation>> {
        match (&options.validate, options.holdout) {
            (Some(_), Some(_)) => Err(MeasurementError::option(
                "--validate and --holdout",
                "they exclude each other; pass one",
            )),
            (Some(path), None) => Ok(Some(Validation::whole(self.read_other(path)?))),
            (None, Some(fraction)) => {
                let cut = hold_out(&self.data, fraction)?;
                let whole = std::mem::take(&mut self.data);
                self.data = whole.slice(0..cut);
                Ok(Some(Validation::tail(whole, cut)))
            }
            (None, None) => Ok(None),
        }
    }

    fn compare(&self, model: &dyn ModelUnderTest) -> Result<Comparison> {
        diagnose::compare(model, &self.data, self.options.drive, 0.0)
    }
}

/// Exactly the physical effects of `list` on (`none`, `all` or names of the
/// rig's catalogue); sensor faults named in it are switched on, the others keep their state.
fn switch_exactly(model: &mut dyn ModelUnderTest, list: &str) -> Result<()> {
    let list = list.trim();
    let physical: Vec<EffectId> = (0..model.effects().len())
        .map(EffectId)
        .filter(|&e| model.effect_kind(e) == EffectKind::Physical)
        .collect();
    let on = match list {
        "" | "none" => Vec::new(),
        "all" => physical.clone(),
        _ => list
            .split(',')
            .map(|name| model.effect(name))
            .collect::<Result<Vec<_>>>()
            .map_err(|e| MeasurementError::option("--effects", e.to_string()))?,
    };
    for &e in &physical {
        model.set_enabled(e, on.contains(&e));
    }
    for e in on {
        model.set_enabled(e, true);
    }
    Ok(())
}

/// Where the last `fraction` of the record starts.
fn hold_out(data: &Measurement, fraction: f64) -> Result<usize> {
    let option = || format!("--holdout {fraction}");
    if !(fraction > 0.0 && fraction < 0.9) {
        return Err(MeasurementError::option(
            option(),
            "must be between 0 and 0.9",
        ));
    }
    let cut = ((1.0 - fraction) * data.len() as f64).round() as usize;
    if cut < 10 || data.len() - cut < 10 {
        return Err(MeasurementError::option(
            option(),
            format!(
                "too few samples on one side of the split ({} in all)",
                data.len()
            ),
        ));
    }
    Ok(cut)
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
            p.name.to_string(),
            json!({"value": p.value, "std_error": p.std_error, "unit": p.unit, "start": p.start, "effect": p.effect}),
        );
    }
    Value::Object(m)
}

/// The verdict as the JSON's `adequacy` object.
fn adequacy_json(a: &Adequacy) -> Value {
    serde_json::to_value(a).unwrap_or(Value::Null)
}

/// What a command ran on: the rig, the record, the effects the model had.
#[derive(Clone, Debug)]
pub struct Subject {
    pub rig: &'static str,
    pub source: String,
    pub effects: Vec<&'static str>,
}

impl Study {
    fn subject(&self) -> Subject {
        Subject {
            rig: self.model.rig(),
            source: self.data.source.clone(),
            effects: self.model.enabled_names(),
        }
    }
}

/// What `compare` found.
pub struct CompareOutcome {
    pub subject: Subject,
    pub comparison: Comparison,
    pub adequacy: Adequacy,
    /// The record's input warnings.
    pub warnings: Vec<Warning>,
}

impl CompareOutcome {
    pub fn to_json(&self) -> Value {
        let c = &self.comparison;
        json!({
            "rig": self.subject.rig, "source": c.source, "drive": c.drive, "effects": self.subject.effects,
            "samples": c.samples,
            "mae_force": c.force.mae, "rmse_force": c.force.rmse, "max_force": c.force.max_abs,
            "current": c.current, "estimated_force_noise": c.estimated_force_noise,
            "regimes": c.regimes, "worst_windows": c.worst_windows,
            "adequacy": adequacy_json(&self.adequacy),
            "warnings": self.warnings,
        })
    }
}

/// `mrpedal compare`: the model on the record, the error overall and by regime.
pub fn compare(options: &ModelOptions, record: &Path, outputs: &Outputs) -> Result<CompareOutcome> {
    outputs.guard()?;
    let study = Study::open(options, record)?;
    let comparison = study.compare(study.model.as_ref())?;
    let adequacy = adequacy::judge(study.model.as_ref(), &study.data, &comparison);
    let outcome = CompareOutcome {
        subject: study.subject(),
        comparison,
        adequacy,
        warnings: study.warnings.clone(),
    };
    if let Some(dir) = outputs.report {
        report::compare_page(dir, &study, &outcome, outputs.force)?;
    }
    Ok(outcome)
}

/// What `diagnose` found.
pub struct DiagnoseOutcome {
    pub subject: Subject,
    pub diagnosis: Diagnosis,
    /// The record's input warnings, then the refit's parameter warnings.
    pub warnings: Vec<Warning>,
}

impl DiagnoseOutcome {
    pub fn to_json(&self) -> Value {
        let d = &self.diagnosis;
        json!({
            "rig": self.subject.rig,
            "baseline": {"mae_force": d.baseline.mae_force, "rmse_force": d.baseline.rmse_force},
            "reference": {"parameters": params_json(&d.reference_parameters)},
            "ranking": d.ranking,
            "pairs": d.pairs,
            "decision": d.decision,
            "summary": d.summary,
            "adequacy": adequacy_json(&d.adequacy),
            "warnings": self.warnings,
        })
    }
}

/// `mrpedal diagnose`: every switched-off effect ranked by what it explains.
pub fn diagnose(
    options: &ModelOptions,
    record: &Path,
    outputs: &Outputs,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<DiagnoseOutcome> {
    outputs.guard()?;
    let study = Study::open(options, record)?;
    let diagnosis =
        diagnose::diagnose(study.model.as_ref(), &study.data, &study.options, progress)?;
    let mut warnings = study.warnings.clone();
    warnings.extend(diagnosis.warnings.iter().cloned());
    let outcome = DiagnoseOutcome {
        subject: study.subject(),
        diagnosis,
        warnings,
    };
    if let Some(dir) = outputs.report {
        let given = study.compare(study.model.as_ref())?;
        report::diagnose_page(dir, &study, &outcome, &given, outputs.force)?;
    }
    Ok(outcome)
}

/// What `fit` did.
pub struct FitReport {
    pub subject: Subject,
    pub added: Vec<&'static str>,
    pub before: Comparison,
    pub after: Comparison,
    pub outcome: FitOutcome,
    pub adequacy: Adequacy,
    /// The record's input warnings, then the fit's.
    pub warnings: Vec<Warning>,
}

impl FitReport {
    pub fn to_json(&self) -> Value {
        json!({
            "rig": self.subject.rig,
            "before": stats_json(&self.before),
            "after": stats_json(&self.after),
            "added": self.added,
            "parameters": params_json(&self.outcome.params),
            "warnings": self.warnings,
            "adequacy": adequacy_json(&self.adequacy),
            "iterations": self.outcome.iterations,
            "simulations": self.outcome.simulations,
        })
    }
}

/// `mrpedal fit --add EFFECT`: switch the effects on and fit every parameter of the model.
pub fn fit(
    options: &ModelOptions,
    record: &Path,
    add: &[String],
    outputs: &Outputs,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<FitReport> {
    outputs.guard()?;
    let study = Study::open(options, record)?;
    let mut model = study.model.clone();
    let mut added = Vec::new();
    for name in add
        .iter()
        .flat_map(|a| a.split(','))
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        let effect = model
            .effect(name)
            .map_err(|e| MeasurementError::option("--add", e.to_string()))?;
        model.set_enabled(effect, true);
        added.push(model.effect_name(effect));
    }
    let before = study.compare(study.model.as_ref())?;
    let problem = Problem {
        data: &study.data,
        drive: study.options.drive,
        params: model.fitted_parameters(),
        weights: Weights::estimate(&study.data, model.as_ref()),
        max_iterations: study.options.max_iterations,
    };
    let (fitted, outcome) = fit::fit(model.as_ref(), &problem, progress)?;
    let after = study.compare(fitted.as_ref())?;
    let adequacy = adequacy::judge(fitted.as_ref(), &study.data, &after);
    let comment = format!(
        "mrpedal fit {} --add {}",
        study.data.source,
        added.join(",")
    );
    outputs.write_params(fitted.as_ref(), comment)?;
    let mut warnings = study.warnings.clone();
    warnings.extend(outcome.warnings.iter().cloned());
    let report = FitReport {
        subject: study.subject(),
        added,
        before,
        after,
        outcome,
        adequacy,
        warnings,
    };
    if let Some(dir) = outputs.report {
        let stages = [
            ("Before", study.model.as_ref(), &report.before),
            ("After", fitted.as_ref(), &report.after),
        ];
        report::fit_page(dir, &study, &report, &stages, outputs.force)?;
    }
    Ok(report)
}

/// What `calibrate` did.
pub struct CalibrateOutcome {
    pub subject: Subject,
    pub calibration: Calibration,
    /// Round 0 (the start, its core fitted) and the last round on the fitted data.
    pub before: Comparison,
    pub after: Comparison,
    /// The calibrated model on the validation data.
    pub validation: Option<Comparison>,
    /// The record's input warnings, then the final fit's parameter warnings.
    pub warnings: Vec<Warning>,
}

impl CalibrateOutcome {
    pub fn to_json(&self) -> Value {
        let c = &self.calibration;
        let rounds: Vec<Value> = c
            .rounds
            .iter()
            .map(|r| {
                json!({
                    "round": r.round, "action": r.action, "added": r.added, "refitted": r.refitted, "why": r.why,
                    "moved": r.moved,
                    "mae_force": r.mae_force, "rmse_force": r.rmse_force,
                    "validation_mae_force": r.validation_mae_force,
                    "validation_rmse_force": r.validation_rmse_force,
                })
            })
            .collect();
        let last = c
            .rounds
            .last()
            .map(|r| r.parameters.as_slice())
            .unwrap_or(&[]);
        json!({
            "rig": self.subject.rig,
            "before": stats_json(&self.before),
            "after": stats_json(&self.after),
            "added": c.added,
            "parameters": params_json(last),
            "rounds": rounds,
            "validation": self.validation.as_ref().map(|v| json!({"mae_force": v.force.mae, "rmse_force": v.force.rmse})),
            "remaining": c.final_diagnosis.summary,
            "summary": summary(c),
            "adequacy": adequacy_json(&c.adequacy),
            "warnings": self.warnings,
        })
    }
}

/// One line: what calibrate did and what the residual is now.
pub fn summary(c: &Calibration) -> String {
    let d = &c.final_diagnosis;
    if d.decision.is_some() {
        // Stopped by --max-rounds with something left.
        return d.summary.clone();
    }
    match c.adequacy.verdict {
        adequacy::Verdict::AtNoise => {
            format!("nothing significant is missing: {}", c.adequacy.message)
        }
        adequacy::Verdict::Unexplained => format!(
            "{}; no effect of the catalogue explains it",
            c.adequacy.message
        ),
        adequacy::Verdict::NotExcited => c.adequacy.message.clone(),
    }
}

/// `mrpedal calibrate`: the loop until nothing significant is left, checked
/// on `--validate` or `--holdout` data it never fits.
pub fn calibrate(
    options: &ModelOptions,
    record: &Path,
    check: &ValidationOptions,
    max_rounds: usize,
    outputs: &Outputs,
    progress: Option<&(dyn Fn() + Sync)>,
    on_round: impl FnMut(&Round),
) -> Result<CalibrateOutcome> {
    outputs.guard()?;
    let mut study = Study::open(options, record)?;
    let validation = study.validation(check)?;
    let calibration = calibration_loop(
        study.model.as_ref(),
        &study.data,
        validation.as_ref(),
        &study.options,
        max_rounds,
        progress,
        on_round,
    )?;
    let before = study.compare(calibration.rounds[0].model.as_ref())?;
    let after = study.compare(calibration.model.as_ref())?;
    let checked = match &validation {
        Some(v) => Some(v.compare(calibration.model.as_ref(), study.options.drive, 0.0)?),
        None => None,
    };
    let comment = format!(
        "mrpedal calibrate {} --rig {}: added {}",
        study.data.source,
        study.model.rig(),
        calibration.added.join(",")
    );
    outputs.write_params(calibration.model.as_ref(), comment)?;
    let mut warnings = study.warnings.clone();
    warnings.extend(calibration.warnings.iter().cloned());
    let outcome = CalibrateOutcome {
        subject: study.subject(),
        calibration,
        before,
        after,
        validation: checked,
        warnings,
    };
    if let Some(dir) = outputs.report {
        let shown = validation.as_ref().zip(outcome.validation.as_ref());
        report::calibrate_page(dir, &study, &outcome, shown, outputs.force)?;
    }
    Ok(outcome)
}
