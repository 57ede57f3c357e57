//! Compare and diagnose, the generic workflow on any [`ModelUnderTest`]:
//! the model's error overall and by regime, then every switched-off effect
//! (physical or `sensor.*`) scored by what it explains ([`super::score`]),
//! the refit of the present parameters judged the same way, and a verdict on
//! the residual left ([`super::adequacy`]).

use serde::Serialize;

use super::adequacy::{self, Adequacy, Verdict};
use super::data::Measurement;
use super::error::{MeasurementError, Result};
use super::fit::{self, FitOutcome, FittedParam, Problem, Weights};
use super::model::{Drive, ModelUnderTest, Prediction, RegimeFamily};
use super::parallel;
use super::regimes::{ErrorStats, RegimeError, Window, breakdown, worst_windows};
use super::score::{self, Reference, RefitFinding};
use super::warnings::Warning;

pub use super::score::{Candidate, PairFinding, chi2_threshold};

/// Options shared by compare, diagnose, fit and calibrate.
#[derive(Clone, Debug)]
pub struct Options {
    pub drive: Drive,
    pub max_iterations: usize,
    /// Noise levels for the weights; estimated from the record if `None`.
    pub weights: Option<Weights>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            drive: Drive::ClosedLoop,
            max_iterations: 25,
            weights: None,
        }
    }
}

impl Options {
    pub(super) fn weights(&self, data: &Measurement, model: &dyn ModelUnderTest) -> Weights {
        self.weights
            .unwrap_or_else(|| Weights::estimate(data, model))
    }
}

/// How far the model is from a record, overall and by regime.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    pub source: String,
    pub drive: String,
    pub samples: usize,
    pub duration: f64,
    pub force: ErrorStats,
    /// Closed loop only: the coil current error, A.
    pub current: Option<ErrorStats>,
    /// Sensor noise estimated from the record (second differences).
    pub estimated_force_noise: f64,
    pub estimated_current_noise: f64,
    pub regimes: Vec<RegimeError>,
    pub worst_windows: Vec<Window>,
    #[serde(skip)]
    pub force_model: Vec<f64>,
    #[serde(skip)]
    pub current_model: Option<Vec<f64>>,
    #[serde(skip)]
    pub force_residual: Vec<f64>,
    #[serde(skip)]
    pub families: Vec<RegimeFamily>,
}

/// Runs the model on the record and measures the error (an offset, if
/// given, is added to the model force).
pub fn compare(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    drive: Drive,
    force_offset: f64,
) -> Result<Comparison> {
    let prediction = model.simulate(data, drive)?;
    comparison(model, data, prediction, drive, force_offset)
}

/// The error of a prediction of `data` (already made).
pub fn comparison(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    prediction: Prediction,
    drive: Drive,
    force_offset: f64,
) -> Result<Comparison> {
    let channels = model.channels();
    let measured = data.require(channels.force)?;
    let force_model: Vec<f64> = prediction.force.iter().map(|f| f + force_offset).collect();
    let residual: Vec<f64> = force_model
        .iter()
        .zip(measured)
        .map(|(m, y)| m - y)
        .collect();
    if residual.iter().any(|r| !r.is_finite()) {
        return Err(MeasurementError::Diverged);
    }
    let current = match (&prediction.current, data.channel(channels.command)) {
        (Some(m), Some(y)) => Some(ErrorStats::of(m.iter().zip(y).map(|(a, b)| a - b))),
        _ => None,
    };
    let families = model.regimes(data);
    let w = Weights::estimate(data, model);
    let window = (data.duration() / 40.0).clamp(0.05, 1.0);
    Ok(Comparison {
        source: data.source.clone(),
        drive: drive.name().into(),
        samples: data.len(),
        duration: data.duration(),
        force: ErrorStats::of(residual.iter().copied()),
        current,
        estimated_force_noise: w.force_sigma,
        estimated_current_noise: w.current_sigma,
        regimes: breakdown(&families, &residual),
        worst_windows: worst_windows(&data.time, &residual, &families, window, 5),
        force_model,
        current_model: prediction.current,
        force_residual: residual,
        families,
    })
}

/// Data the model is checked on and never fitted to: another record, or the
/// end of the fitted one. The model runs over the whole record, so its state
/// is right where the scored part starts (the end of a pedal record starts
/// mid-press, with the controller and the hysteresis wound up).
#[derive(Clone, Debug)]
pub struct Validation {
    /// What the model runs over.
    pub data: Measurement,
    /// The first scored sample.
    pub from: usize,
    /// The scored part, `data[from..]`.
    pub scored: Measurement,
}

impl Validation {
    /// All of `data` scored.
    pub fn whole(data: Measurement) -> Self {
        Self {
            scored: data.clone(),
            data,
            from: 0,
        }
    }

    /// `data` from sample `from` on scored; the source says which part.
    pub fn tail(data: Measurement, from: usize) -> Self {
        let mut scored = data.slice(from.min(data.len())..data.len());
        let share = 100.0 * scored.len() as f64 / data.len().max(1) as f64;
        scored.source = format!("{} (last {share:.0} %)", data.source);
        Self { data, from, scored }
    }

    /// The model's error on the scored part.
    pub fn compare(
        &self,
        model: &dyn ModelUnderTest,
        drive: Drive,
        force_offset: f64,
    ) -> Result<Comparison> {
        let mut prediction = model.simulate(&self.data, drive)?;
        prediction
            .force
            .drain(..self.from.min(prediction.force.len()));
        if let Some(c) = &mut prediction.current {
            c.drain(..self.from.min(c.len()));
        }
        comparison(model, &self.scored, prediction, drive, force_offset)
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct Diagnosis {
    pub baseline: Baseline,
    /// Refit of the existing parameters alone (the reference of the candidates).
    pub refit: Baseline,
    /// Whether that refit is a finding of its own (a wrong magnitude).
    pub refit_finding: RefitFinding,
    /// A candidate that alone, the rest as given, explains about as much as
    /// that refit: the cheaper explanation (a sensor offset rather than every
    /// magnitude bent to mimic it).
    pub alone: Option<Candidate>,
    /// The refitted parameters of the effects already on.
    pub refit_parameters: Vec<FittedParam>,
    pub ranking: Vec<Candidate>,
    /// One line: what is missing, or what the residual is.
    pub summary: String,
    /// Pairs that explain significantly more together than either alone.
    pub pairs: Vec<PairFinding>,
    /// The verdict on the refit model's residual.
    pub adequacy: Adequacy,
    /// The refit's parameter warnings (physical bounds, implausible values, ...).
    pub warnings: Vec<Warning>,
    #[serde(skip)]
    pub refit_model: Option<Box<dyn ModelUnderTest>>,
    #[serde(skip)]
    pub refit_fit: Option<FitOutcome>,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct Baseline {
    pub mae_force: f64,
    pub rmse_force: f64,
    pub cost: f64,
}

fn baseline_of(residual: &[f64], cost: f64) -> Baseline {
    let s = ErrorStats::of(residual.iter().copied());
    Baseline {
        mae_force: s.mae,
        rmse_force: s.rmse,
        cost,
    }
}

/// Fits the present model's parameters (existing effects and base).
pub fn refit(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<(Box<dyn ModelUnderTest>, FitOutcome)> {
    let problem = Problem {
        data,
        drive: options.drive,
        params: model.fitted_parameters(),
        weights: options.weights(data, model),
        max_iterations: options.max_iterations,
    };
    fit::fit(model, &problem, progress)
}

/// One line: what is missing, or what the residual is.
fn summary(
    ranking: &[Candidate],
    pairs: &[PairFinding],
    refit: &RefitFinding,
    alone: Option<&Candidate>,
    adequacy: &Adequacy,
) -> String {
    if let Some(c) = alone {
        return format!(
            "missing: {} (alone, the rest as given, it explains {:.1} % of the residual, about as much as refitting the parameters already in: {:.1} %)",
            c.effect,
            100.0 * c.explained_fraction,
            100.0 * refit.evidence.explained_fraction
        );
    }
    let significant: Vec<&Candidate> = ranking.iter().filter(|c| c.significant).collect();
    let mut summary = match significant.first() {
        Some(top) => format!(
            "missing: {} (explains {:.1} % of the residual){}",
            top.effect,
            100.0 * top.explained_fraction,
            if significant.len() > 1 {
                format!(
                    "; also significant: {}",
                    significant[1..]
                        .iter()
                        .map(|c| c.effect.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            } else {
                String::new()
            }
        ),
        None if !pairs.is_empty() => format!(
            "no single effect is significant, but together {} are",
            pairs[0].effects.join(" and ")
        ),
        None if adequacy.verdict == Verdict::AtNoise => {
            format!("nothing significant is missing: {}", adequacy.message)
        }
        None => format!(
            "{}; no effect of the catalogue explains it",
            adequacy.message
        ),
    };
    // Effects that change the prediction alike cannot be told apart from one record.
    if let (Some(a), Some(b)) = (significant.first(), significant.get(1))
        && (a.explained_fraction - b.explained_fraction).abs() < 0.02 * a.explained_fraction
    {
        summary.push_str(&format!(
            "; note: {} and {} explain nearly the same, this record may not tell them apart",
            a.effect, b.effect
        ));
    }
    if refit.significant && significant.is_empty() && pairs.is_empty() {
        summary = format!("magnitudes off: {}; then {summary}", refit.explanation);
    }
    summary
}

/// Ranks every switched-off effect of the model by what it explains.
pub fn diagnose(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<Diagnosis> {
    diagnose_from(model, None, data, options, progress, |_| Ok(())).map(|(d, _)| d)
}

/// [`diagnose`] with the refit of the existing parameters already done
/// (calibrate has it), running `beside` on the best candidate, when it is
/// significant, while the others are scored again given it (calibrate
/// polishes the best meanwhile).
pub(super) fn diagnose_from<T: Send>(
    model: &dyn ModelUnderTest,
    known_refit: Option<(Box<dyn ModelUnderTest>, FitOutcome)>,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
    beside: impl FnOnce(&Candidate) -> Result<T> + Send,
) -> Result<(Diagnosis, Option<T>)> {
    let refitted_here = known_refit.is_none();
    let (refit_model, refit_outcome) = match known_refit {
        Some(r) => r,
        None => refit(model, data, options, progress)?,
    };
    let base = compare(model, data, options.drive, 0.0)?;
    // The refit's residual without simulating again: the fit returns its prediction.
    let refit_cmp = comparison(
        refit_model.as_ref(),
        data,
        refit_outcome.prediction.clone(),
        options.drive,
        0.0,
    )?;
    let adequacy = adequacy::judge(refit_model.as_ref(), data, &refit_cmp);
    let families = model.regimes(data);
    let reference = Reference {
        given: model,
        model: refit_model.as_ref(),
        outcome: &refit_outcome,
        data,
        families: &families,
        options,
        weights: options.weights(data, model),
        progress,
        at_noise: adequacy.gate(),
        alone: false,
    };
    let mut ranking = reference.rank(&model.disabled())?;
    let alongside = match ranking.split_first_mut() {
        Some((best, rest)) if best.significant => {
            let best = &*best;
            let (checked, alongside) = parallel::join(
                "diagnosing",
                || reference.given_the_best(best, rest),
                || beside(best),
            );
            checked?;
            Some(alongside?)
        }
        _ => None,
    };
    ranking.sort_by_key(|c| std::cmp::Reverse(c.significant));
    let pairs = reference.pairs(&ranking)?;
    let given_gate = adequacy::judge(model, data, &base).gate();
    let refit_finding = if refitted_here {
        // A model as given already at the noise needs no refit either.
        score::refit_finding(&refit_outcome, given_gate.clone())
    } else {
        RefitFinding::already_fitted()
    };
    let nothing_else = !ranking.iter().any(|c| c.significant) && pairs.is_empty();
    let alone = if refit_finding.significant && nothing_else {
        let given = Reference {
            given: model,
            model,
            outcome: &fit::fit(model, &reference.problem(Vec::new(), 1), progress)?.1,
            at_noise: given_gate,
            alone: true,
            ..reference
        };
        given.cheapest(&model.disabled(), refit_finding.evidence.explained_fraction)?
    } else {
        None
    };
    let diagnosis = Diagnosis {
        summary: summary(&ranking, &pairs, &refit_finding, alone.as_ref(), &adequacy),
        alone,
        baseline: Baseline {
            mae_force: base.force.mae,
            rmse_force: base.force.rmse,
            cost: refit_outcome.cost_before,
        },
        refit: baseline_of(&refit_outcome.force_residual, refit_outcome.cost_after),
        refit_finding,
        refit_parameters: refit_outcome.params.clone(),
        warnings: refit_outcome.warnings.clone(),
        ranking,
        pairs,
        adequacy,
        refit_model: Some(refit_model),
        refit_fit: Some(refit_outcome),
    };
    Ok((diagnosis, alongside))
}
