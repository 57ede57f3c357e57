//! Compare and diagnose, the generic workflow on any [`ModelUnderTest`]:
//! the model's error overall and by regime, then every change (an effect or
//! a sensor fault switched on, a parameter already in refitted) scored by
//! the one rule of [`super::select`] ([`super::score`]), and the verdict on
//! the residual left ([`super::adequacy`]).

use serde::Serialize;

use super::adequacy::{self, Adequacy, Verdict};
use super::compare::comparison;
use super::data::{Apart, Measurement};
use super::error::Result;
use super::fit::{self, FitOutcome, FittedParam, Options, Problem};
use super::model::{ModelUnderTest, ParamId};
use super::parallel;
use super::score::Reference;
use super::signature::{self, Signatures};
use super::warnings::Warning;

pub use super::score::{Candidate, Change, PairFinding, chi2_threshold};

/// What a record says about a model: every change scored against the
/// model with its free parameters fitted, the one to make (if any), and the
/// verdict on that model's residual, all from one result.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Diagnosis {
    /// The model as given, its free parameters fitted (a rig's core, what
    /// earlier rounds claimed): the reference the changes are scored against.
    pub baseline: Baseline,
    /// Those free parameters, fitted.
    pub reference_parameters: Vec<FittedParam>,
    /// Every change: effects and sensor faults switched on, parameters refitted.
    pub ranking: Vec<Candidate>,
    /// Pairs that explain significantly more together than either alone.
    pub pairs: Vec<PairFinding>,
    /// The change the record asks for: the top significant one, else a pair.
    pub decision: Option<String>,
    /// One line: what is missing, or what the residual is.
    pub summary: String,
    /// The verdict on the reference's residual.
    pub adequacy: Adequacy,
    /// The reference fit's parameter warnings (physical bounds, implausible values, ...).
    pub warnings: Vec<Warning>,
    #[serde(skip)]
    pub reference_model: Option<Box<dyn ModelUnderTest>>,
    #[serde(skip)]
    pub reference_fit: Option<FitOutcome>,
}

#[derive(Clone, Copy, Debug, Serialize, schemars::JsonSchema)]
pub struct Baseline {
    pub mae_force: f64,
    pub rmse_force: f64,
    pub cost: f64,
}

/// Fits `params` of `model` (nothing fitted, nothing moves: the model evaluated).
pub fn refit(
    model: &dyn ModelUnderTest,
    params: Vec<ParamId>,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<(Box<dyn ModelUnderTest>, FitOutcome)> {
    let problem = Problem {
        data,
        drive: options.drive,
        params,
        weights: options.weights(data, model),
        max_iterations: options.max_iterations,
    };
    fit::fit(model, &problem, progress)
}

/// The change a candidate makes, in one line of the summary.
fn claim(c: &Candidate) -> String {
    let figures = format!(
        "explains {:.1} % of the residual, {:.0} % of the misfit beyond the noise",
        100.0 * c.evidence.explained_fraction,
        100.0 * c.evidence.excess_fraction
    );
    let value = c
        .magnitude
        .as_ref()
        .map(|m| m.display())
        .unwrap_or_default();
    match c.kind {
        "refit" => {
            let from = c
                .magnitude
                .as_ref()
                .map(|m| crate::params::significant(m.start))
                .unwrap_or_default();
            format!("magnitude off: {} (was {from}; {figures})", value)
        }
        "sensor" => format!("sensor fault: {} ({value}; {figures})", c.effect),
        _ => format!("missing: {} ({value}; {figures})", c.effect),
    }
}

/// One line: what is missing, or what the residual is.
fn summary(ranking: &[Candidate], pairs: &[PairFinding], adequacy: &Adequacy) -> String {
    if adequacy.verdict == Verdict::NotExcited {
        return adequacy.message.clone();
    }
    let significant: Vec<&Candidate> = ranking.iter().filter(|c| c.significant).collect();
    let Some(top) = significant.first() else {
        let alike = ranking.iter().find(|c| !c.alike.is_empty());
        return match pairs.first() {
            _ if let Some(c) = alike => format!(
                "{} and {} explain alike: this record cannot tell them apart, so none is adopted; {}",
                std::iter::once(&c.effect)
                    .chain(&c.alike[..c.alike.len() - 1])
                    .map(String::as_str)
                    .collect::<Vec<_>>()
                    .join(", "),
                c.alike[c.alike.len() - 1],
                adequacy.message
            ),
            Some(p) => format!(
                "no single change is significant, but together {} are (explaining {:.1} %)",
                p.effects.join(" and "),
                100.0 * p.explained_fraction
            ),
            None if adequacy.verdict == Verdict::AtNoise => format!(
                "{}: {}",
                adequacy.standing().nothing_left(),
                adequacy.message
            ),
            None => format!(
                "{}; no change of the catalogue explains it",
                adequacy.message
            ),
        };
    };
    let mut summary = claim(top);
    if significant.len() > 1 {
        let others: Vec<&str> = significant[1..].iter().map(|c| c.effect.as_str()).collect();
        summary.push_str(&format!("; also significant: {}", others.join(", ")));
    }
    summary
}

/// A change is no explanation of a residual that a signature outside the
/// catalogue describes clearly better: the change then absorbs a share of
/// it (a spring refitted to a drifting load cell). Compared on the share of
/// the force misfit beyond the noise each removes, with 10 points of margin.
fn outside_the_catalogue(ranking: &mut [Candidate], adequacy: &Adequacy, rmse: f64, sigma: f64) {
    let Some(s) = adequacy.signature.as_ref().filter(|s| s.explained > 0.0) else {
        return;
    };
    let excess = (rmse * rmse - sigma * sigma).max(1e-300);
    for c in ranking.iter_mut().filter(|c| c.significant) {
        let share = c.evidence.effect_size.powi(2) / excess;
        if s.explained > share + 0.1 {
            c.significant = false;
            c.explanation = format!(
                "{}; but not the explanation: the residual looks more like {} ({:.0} % of the force misfit beyond the noise) than like this change ({:.0} %)",
                c.explanation,
                s.description,
                100.0 * s.explained,
                100.0 * share
            );
        }
    }
    ranking.sort_by_key(|c| std::cmp::Reverse(c.significant));
}

/// Scores every change of the model as given (its rig's core fitted).
pub fn diagnose(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<Diagnosis> {
    let free = model.base_parameters();
    diagnose_from(model, &free, None, data, options, progress, |_| Ok(())).map(|(d, _)| d)
}

/// [`diagnose`] of `model` with `free` parameters, their fit already done
/// if `known` (calibrate has it), running `beside` on the best candidate,
/// when it is significant, while the others are scored again given it
/// (calibrate polishes the best meanwhile).
pub(super) fn diagnose_from<T: Send>(
    model: &dyn ModelUnderTest,
    free: &[ParamId],
    known: Option<(Box<dyn ModelUnderTest>, FitOutcome)>,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
    beside: impl FnOnce(&Candidate) -> Result<T> + Send,
) -> Result<(Diagnosis, Option<T>)> {
    let (reference_model, outcome) = match known {
        Some(r) => r,
        None => refit(model, free.to_vec(), data, options, progress)?,
    };
    // The reference's residual without simulating again: the fit returns its prediction.
    let cmp = comparison(
        reference_model.as_ref(),
        data,
        outcome.prediction.clone(),
        options.drive,
        0.0,
    )?;
    let weights = options.weights(data, model);
    let adequacy = adequacy::judge(reference_model.as_ref(), data, &cmp);
    // What the residual looks like: whenever the record moves the model, a
    // shape within the noise ratio can still be told.
    let apart = data
        .apart
        .iter()
        .any(|a| matches!(a, Apart::Outlier | Apart::Clipped));
    let signatures = if adequacy.verdict != Verdict::NotExcited || apart {
        signature::examine(
            reference_model.as_ref(),
            data,
            options.drive,
            &outcome.prediction,
            &weights.floors().0,
            outcome.correlation_time,
        )?
    } else {
        Signatures::default()
    };
    let adequacy = adequacy.with_signatures(signatures);
    let families = model.regimes(data);
    let rest = model.at_rest(data);
    let reference = Reference {
        model: reference_model.as_ref(),
        free,
        outcome: &outcome,
        data,
        families: &families,
        rest: &rest,
        options,
        weights,
        progress,
    };
    let excited = adequacy.verdict != Verdict::NotExcited;
    let changes = if excited {
        reference.changes()
    } else {
        Vec::new()
    };
    let mut ranking = reference.rank(&changes)?;
    outside_the_catalogue(&mut ranking, &adequacy, cmp.force.rmse, weights.force_sigma);
    reference.tell_apart(&mut ranking);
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
    let decision = (ranking
        .iter()
        .find(|c| c.significant)
        .map(|c| c.effect.clone()))
    .or_else(|| pairs.first().map(|p| p.effects.join("+")));
    let diagnosis = Diagnosis {
        summary: summary(&ranking, &pairs, &adequacy),
        baseline: Baseline {
            mae_force: cmp.force.mae,
            rmse_force: cmp.force.rmse,
            cost: outcome.cost_after,
        },
        reference_parameters: outcome.params.clone(),
        warnings: outcome.warnings.clone(),
        ranking,
        pairs,
        decision,
        adequacy,
        reference_model: Some(reference_model),
        reference_fit: Some(outcome),
    };
    Ok((diagnosis, alongside))
}
