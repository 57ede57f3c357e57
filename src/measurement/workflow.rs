//! The four commands as library functions, for every rig alike: each reads
//! the record ([`Study::open`]), does the work, writes the report and the
//! parameter file if asked to, and returns what the command prints.

use std::path::Path;

use super::adequacy;
use super::calibrate::{Round, calibrate as calibration_loop};
use super::diagnose;
use super::error::{MeasurementError, Result};
use super::fit::{self, Problem, Weights};
use super::options::{ModelOptions, Outputs, ValidationOptions};
use super::report;
use super::sanity;
use super::study::{CalibrateOutcome, CompareOutcome, DiagnoseOutcome, FitReport, Study};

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
    // A round may have read the controller's feedback again (calibrate.rs).
    (study.model).set_feedback_from_record(calibration.model.feedback_from_record());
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
    if let Some(v) = &validation {
        warnings.extend(sanity::extrapolation(
            study.model.as_ref(),
            &study.data,
            &v.scored,
        ));
    }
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
