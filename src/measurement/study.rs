//! A record and the rig's model for it, as the options describe them, and
//! what each command found on it: the outcomes the commands return, print,
//! report and write as JSON.

use std::path::Path;

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::Serialize;

use crate::versioned::Document;

use super::adequacy::{self, Adequacy};
use super::calibrate::Action;
use super::calibrate::Calibration;
use super::compare::{self, Comparison, Validation};
use super::data::Apart;
use super::data::{self, Measurement, ReadOptions};
use super::diagnose::Baseline;
use super::diagnose::Diagnosis;
use super::error::{MeasurementError, Result};
use super::fit::{FitOutcome, FittedParam, Options};
use super::guard;
use super::model::{Drive, EffectId, EffectKind, ModelUnderTest};
use super::options::{ModelOptions, ValidationOptions};
use super::regimes::{ErrorStats, RegimeError, Window};
use super::rigs;
use super::sanity;
use super::score::{Candidate, Moved, PairFinding};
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
            let offset = model.effect("sensor_force_offset")?;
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
        guard::refuse(&data, model.as_ref(), &read.units)?;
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
        guard::refuse(&data, self.model.as_ref(), &self.read.units)?;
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

/// The force (and current) error of a comparison, as `before` and `after` in the JSON.
#[derive(Clone, Debug, Serialize, JsonSchema)]
pub struct Stats {
    /// Mean absolute force error, N.
    pub mae_force: f64,
    /// Root-mean-square force error, N.
    pub rmse_force: f64,
    /// Largest absolute force error, N.
    pub max_force: f64,
    /// Closed loop: mean absolute coil-current error, A.
    pub mae_current: Option<f64>,
    pub regimes: Vec<RegimeError>,
}

impl Stats {
    fn of(c: &Comparison) -> Self {
        Self {
            mae_force: c.force.mae,
            rmse_force: c.force.rmse,
            max_force: c.force.max_abs,
            mae_current: c.current.map(|s| s.mae),
            regimes: c.regimes.clone(),
        }
    }
}

/// A fitted parameter in the JSON, under its name.
#[derive(Clone, Debug, Serialize, JsonSchema)]
pub struct ParamValue {
    pub value: f64,
    /// One standard error from the fit's Jacobian (same unit).
    pub std_error: f64,
    pub unit: &'static str,
    /// The value the fit started from.
    pub start: f64,
    /// The effect the parameter belongs to (a physical effect or a sensor fault).
    pub effect: Option<&'static str>,
}

/// Fitted parameters by name.
pub type ParamValues = BTreeMap<&'static str, ParamValue>;

fn param_values(params: &[FittedParam]) -> ParamValues {
    (params.iter())
        .map(|p| {
            let value = ParamValue {
                value: p.value,
                std_error: p.std_error,
                unit: p.unit,
                start: p.start,
                effect: p.effect,
            };
            (p.name, value)
        })
        .collect()
}

/// A run of samples set apart by the screening: first, last (inclusive) and why.
pub type ApartRange = (usize, usize, Apart);

/// What screening found and set apart, as every command's JSON has it.
#[derive(Clone, Debug, Serialize, JsonSchema)]
pub struct ScreeningSummary {
    pub found: Screening,
    pub set_apart: Vec<ApartRange>,
    /// Runs of samples whose command reading is set apart (open loop), first and last.
    pub command_set_apart: Vec<(usize, usize)>,
    /// Where the controller's updates fall on the record's clock, s past each PWM period.
    pub control_phase: f64,
    /// Whether the model's controller reads the record's current at its updates.
    pub feedback_from_record: bool,
}

/// What a command ran on: the rig, the record, the effects the model had.
#[derive(Clone, Debug)]
pub struct Subject {
    pub rig: &'static str,
    pub source: String,
    pub effects: Vec<&'static str>,
    /// Noise, samples set apart, the controller's timing.
    pub screening: ScreeningSummary,
}

impl Study {
    fn screening_summary(&self) -> ScreeningSummary {
        ScreeningSummary {
            found: self.screening.clone(),
            set_apart: self.data.apart_ranges(),
            command_set_apart: self.data.command_apart_ranges(),
            control_phase: self.model.control_phase(),
            feedback_from_record: self.model.feedback_from_record(),
        }
    }

    pub fn subject(&self) -> Subject {
        Subject {
            rig: self.model.rig(),
            source: self.data.source.clone(),
            effects: self.model.enabled_names(),
            screening: self.screening_summary(),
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

/// `mrpedal compare --json`.
#[derive(Serialize, JsonSchema)]
pub struct CompareDocument {
    pub rig: &'static str,
    /// The record's path.
    pub source: String,
    /// How the model was driven: closed loop or open loop.
    pub drive: String,
    pub effects: Vec<&'static str>,
    pub samples: usize,
    /// Mean absolute force error, N.
    pub mae_force: f64,
    /// Root-mean-square force error, N.
    pub rmse_force: f64,
    /// Largest absolute force error, N.
    pub max_force: f64,
    /// Closed loop only: the coil current error, A.
    pub current: Option<ErrorStats>,
    /// Force sensor noise estimated from the record, N.
    pub estimated_force_noise: f64,
    pub regimes: Vec<RegimeError>,
    pub worst_windows: Vec<Window>,
    pub adequacy: Adequacy,
    pub warnings: Vec<Warning>,
    pub screening: ScreeningSummary,
}

impl Document for CompareDocument {
    const FORMAT: &'static str = "mrpedal-compare";
    const VERSION: u32 = 1;
}

impl CompareOutcome {
    pub fn document(&self) -> CompareDocument {
        let c = &self.comparison;
        CompareDocument {
            rig: self.subject.rig,
            source: c.source.clone(),
            drive: c.drive.clone(),
            effects: self.subject.effects.clone(),
            samples: c.samples,
            mae_force: c.force.mae,
            rmse_force: c.force.rmse,
            max_force: c.force.max_abs,
            current: c.current,
            estimated_force_noise: c.estimated_force_noise,
            regimes: c.regimes.clone(),
            worst_windows: c.worst_windows.clone(),
            adequacy: self.adequacy.clone(),
            warnings: self.warnings.clone(),
            screening: self.subject.screening.clone(),
        }
    }
}

/// What `diagnose` found.
pub struct DiagnoseOutcome {
    pub subject: Subject,
    pub diagnosis: Diagnosis,
    /// The record's input warnings, then the refit's parameter warnings.
    pub warnings: Vec<Warning>,
}

/// The reference model's fitted core in `diagnose`'s JSON.
#[derive(Serialize, JsonSchema)]
pub struct Reference {
    pub parameters: ParamValues,
}

/// `mrpedal diagnose --json`.
#[derive(Serialize, JsonSchema)]
pub struct DiagnoseDocument {
    pub rig: &'static str,
    pub baseline: Baseline,
    pub reference: Reference,
    pub ranking: Vec<Candidate>,
    pub pairs: Vec<PairFinding>,
    /// What the ranking decides (the effect to add), if anything.
    pub decision: Option<String>,
    pub summary: String,
    pub adequacy: Adequacy,
    pub warnings: Vec<Warning>,
    pub screening: ScreeningSummary,
}

impl Document for DiagnoseDocument {
    const FORMAT: &'static str = "mrpedal-diagnose";
    const VERSION: u32 = 1;
}

impl DiagnoseOutcome {
    pub fn document(&self) -> DiagnoseDocument {
        let d = &self.diagnosis;
        DiagnoseDocument {
            rig: self.subject.rig,
            baseline: d.baseline,
            reference: Reference {
                parameters: param_values(&d.reference_parameters),
            },
            ranking: d.ranking.clone(),
            pairs: d.pairs.clone(),
            decision: d.decision.clone(),
            summary: d.summary.clone(),
            adequacy: d.adequacy.clone(),
            warnings: self.warnings.clone(),
            screening: self.subject.screening.clone(),
        }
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

/// `mrpedal fit --json`.
#[derive(Serialize, JsonSchema)]
pub struct FitDocument {
    pub rig: &'static str,
    pub before: Stats,
    pub after: Stats,
    /// The effects `--add` switched on.
    pub added: Vec<&'static str>,
    pub parameters: ParamValues,
    pub warnings: Vec<Warning>,
    pub adequacy: Adequacy,
    pub iterations: usize,
    pub simulations: usize,
    pub screening: ScreeningSummary,
}

impl Document for FitDocument {
    const FORMAT: &'static str = "mrpedal-fit";
    const VERSION: u32 = 1;
}

impl FitReport {
    pub fn document(&self) -> FitDocument {
        FitDocument {
            rig: self.subject.rig,
            before: Stats::of(&self.before),
            after: Stats::of(&self.after),
            added: self.added.clone(),
            parameters: param_values(&self.outcome.params),
            warnings: self.warnings.clone(),
            adequacy: self.adequacy.clone(),
            iterations: self.outcome.iterations,
            simulations: self.outcome.simulations,
            screening: self.subject.screening.clone(),
        }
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

/// One round of `calibrate` in its JSON.
#[derive(Serialize, JsonSchema)]
pub struct RoundSummary {
    pub round: usize,
    pub action: Action,
    pub added: Option<String>,
    pub refitted: Option<&'static str>,
    pub why: String,
    pub moved: Vec<Moved>,
    pub mae_force: f64,
    pub rmse_force: f64,
    pub validation_mae_force: Option<f64>,
    pub validation_rmse_force: Option<f64>,
}

/// The calibrated model's error on the held-out data, N.
#[derive(Serialize, JsonSchema)]
pub struct HeldOut {
    pub mae_force: f64,
    pub rmse_force: f64,
}

/// `mrpedal calibrate --json`.
#[derive(Serialize, JsonSchema)]
pub struct CalibrateDocument {
    pub rig: &'static str,
    pub before: Stats,
    pub after: Stats,
    /// The effects switched on, in order (physical or `sensor_*`).
    pub added: Vec<String>,
    /// The last round's fitted parameters.
    pub parameters: ParamValues,
    pub rounds: Vec<RoundSummary>,
    pub validation: Option<HeldOut>,
    /// What the final diagnosis says is left.
    pub remaining: String,
    pub summary: String,
    pub adequacy: Adequacy,
    pub warnings: Vec<Warning>,
    pub screening: ScreeningSummary,
}

impl Document for CalibrateDocument {
    const FORMAT: &'static str = "mrpedal-calibrate";
    const VERSION: u32 = 1;
}

impl CalibrateOutcome {
    pub fn document(&self) -> CalibrateDocument {
        let c = &self.calibration;
        let rounds = (c.rounds.iter())
            .map(|r| RoundSummary {
                round: r.round,
                action: r.action,
                added: r.added.clone(),
                refitted: r.refitted,
                why: r.why.clone(),
                moved: r.moved.clone(),
                mae_force: r.mae_force,
                rmse_force: r.rmse_force,
                validation_mae_force: r.validation_mae_force,
                validation_rmse_force: r.validation_rmse_force,
            })
            .collect();
        let last = (c.rounds.last()).map_or(&[][..], |r| r.parameters.as_slice());
        CalibrateDocument {
            rig: self.subject.rig,
            before: Stats::of(&self.before),
            after: Stats::of(&self.after),
            added: c.added.clone(),
            parameters: param_values(last),
            rounds,
            validation: (self.validation.as_ref()).map(|v| HeldOut {
                mae_force: v.force.mae,
                rmse_force: v.force.rmse,
            }),
            remaining: c.final_diagnosis.summary.clone(),
            summary: summary(c),
            adequacy: c.adequacy.clone(),
            warnings: self.warnings.clone(),
            screening: self.subject.screening.clone(),
        }
    }
}

/// One line: what calibrate did and what the residual is now.
pub fn summary(c: &Calibration) -> String {
    let d = &c.final_diagnosis;
    if d.decision.is_some() || d.ranking.iter().any(|c| !c.alike.is_empty()) {
        // Stopped by --max-rounds with something left, or at changes alike.
        return d.summary.clone();
    }
    match c.adequacy.verdict {
        adequacy::Verdict::AtNoise => format!(
            "{}: {}",
            c.adequacy.standing().nothing_left(),
            c.adequacy.message
        ),
        adequacy::Verdict::Unexplained => format!(
            "{}; no effect of the catalogue explains it",
            c.adequacy.message
        ),
        adequacy::Verdict::NotExcited => c.adequacy.message.clone(),
    }
}
