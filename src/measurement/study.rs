//! A record and the rig's model for it, as the options describe them, and
//! what each command found on it: the outcomes the commands return, print,
//! report and write as JSON.

use std::path::Path;

use serde_json::{Value, json};

use super::adequacy::{self, Adequacy};
use super::calibrate::Calibration;
use super::compare::{self, Comparison, Validation};
use super::data::{self, Measurement, ReadOptions};
use super::diagnose::Diagnosis;
use super::error::{MeasurementError, Result};
use super::fit::{FitOutcome, FittedParam, Options};
use super::model::{Drive, EffectId, EffectKind, ModelUnderTest};
use super::options::{ModelOptions, ValidationOptions};
use super::rigs;
use super::sanity;
use super::screen::{self, Prepared, Screening};
use super::warnings::Warning;

/// A record and the rig's model for it, as the options describe them.
pub struct Study {
    pub model: Box<dyn ModelUnderTest>,
    pub data: Measurement,
    pub options: Options,
    /// What a glance at the record shows (units, sampling, its time base), before any model runs.
    pub warnings: Vec<Warning>,
    /// Its noise, the samples set apart, whether it excites the model.
    pub screening: Screening,
    pub read: ReadOptions,
}

impl Study {
    /// Reads `record` with the rig's columns and builds the rig's model for it.
    pub fn open(options: &ModelOptions, record: &Path) -> Result<Self> {
        let rig = rigs::by_name(&options.rig)?;
        // The columns come from the model, the model may need the record's metadata.
        let probe = (rig.build)(&options.rig_options(), None)?;
        let mut read = ReadOptions::new(probe.columns());
        read.rename = ReadOptions::parse_mapping(&options.columns, "column")?;
        read.units = ReadOptions::parse_mapping(&options.units, "unit")?;
        let mut data = data::read_csv(record, &read)?;
        let mut model = (rig.build)(&options.rig_options(), Some(&data))?;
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
            options.timing(),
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
                reread_feedback: options.feedback.is_none(),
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
    pub fn validation(&mut self, options: &ValidationOptions) -> Result<Option<Validation>> {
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

    pub fn compare(&self, model: &dyn ModelUnderTest) -> Result<Comparison> {
        compare::compare(model, &self.data, self.options.drive, 0.0)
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
    /// The screening's JSON: noise, samples set apart, the controller's timing.
    pub screening: Value,
}

impl Study {
    /// What screening found and set apart, as every command's JSON has it.
    fn screening_json(&self) -> Value {
        let ranges: Vec<Value> = (self.data.apart_ranges().into_iter())
            .map(|(from, to, why)| json!([from, to, why]))
            .collect();
        json!({
            "found": self.screening,
            "set_apart": ranges,
            "command_set_apart": self.data.command_apart_ranges(),
            "control_phase": self.model.control_phase(),
            "feedback_from_record": self.model.feedback_from_record(),
        })
    }

    pub fn subject(&self) -> Subject {
        Subject {
            rig: self.model.rig(),
            source: self.data.source.clone(),
            effects: self.model.enabled_names(),
            screening: self.screening_json(),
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
            "screening": self.subject.screening,
        })
    }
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
            "screening": self.subject.screening,
        })
    }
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
            "screening": self.subject.screening,
        })
    }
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
            "screening": self.subject.screening,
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
