//! Compare, diagnose, calibrate: the generic workflow on any [`ModelUnderTest`].
//!
//! A candidate effect is scored by refitting the model with it switched on
//! *jointly* with the parameters already in the model (MODEL.md §9: a
//! signature regressed alone misses collinear effects), against the same
//! refit without it. Significance is a χ² test on the cost drop with the
//! residual's correlation time taken into account (colored noise such as a
//! fluctuating friction would otherwise make everything "significant").

use serde::Serialize;

use super::data::Measurement;
use super::fit::{self, FitOutcome, FittedParam, Problem, Weights, channels_of};
use super::model::{Drive, ModelUnderTest, RegimeFamily};
use super::regimes::{ErrorStats, RegimeError, Window, breakdown, worst_windows};

/// Options shared by compare, diagnose, fit and calibrate.
#[derive(Clone, Debug)]
pub struct Options {
    pub drive: Drive,
    /// Fit a force-sensor offset as a nuisance parameter.
    pub force_offset: bool,
    pub max_iterations: usize,
    /// Noise levels for the weights; estimated from the record if `None`.
    pub weights: Option<Weights>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            drive: Drive::ClosedLoop,
            force_offset: false,
            max_iterations: 25,
            weights: None,
        }
    }
}

impl Options {
    fn weights(&self, data: &Measurement, model: &dyn ModelUnderTest) -> Weights {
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

pub fn drive_name(d: Drive) -> &'static str {
    match d {
        Drive::ClosedLoop => "closed-loop",
        Drive::OpenLoop => "open-loop",
    }
}

/// Runs the model on the record and measures the error (an offset, if
/// given, is added to the model force).
pub fn compare(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    drive: Drive,
    force_offset: f64,
) -> Result<Comparison, String> {
    let prediction = model.simulate(data, drive)?;
    let (fc, cc) = channels_of(model);
    let measured = data.require(fc)?;
    let force_model: Vec<f64> = prediction.force.iter().map(|f| f + force_offset).collect();
    let residual: Vec<f64> = force_model
        .iter()
        .zip(measured)
        .map(|(m, y)| m - y)
        .collect();
    if residual.iter().any(|r| !r.is_finite()) {
        return Err("the simulation gave a non-finite force".into());
    }
    let current = match (&prediction.current, data.channel(cc)) {
        (Some(m), Some(y)) => Some(ErrorStats::of(m.iter().zip(y).map(|(a, b)| a - b))),
        _ => None,
    };
    let families = model.regimes(data);
    let w = Weights::estimate(data, model);
    let window = (data.duration() / 40.0).clamp(0.05, 1.0);
    Ok(Comparison {
        source: data.source.clone(),
        drive: drive_name(drive).into(),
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

/// The verdict on one switched-off effect.
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    pub effect: String,
    /// Fraction of the weighted residual cost (after refitting the existing
    /// parameters) that switching this effect on removes.
    pub explained_fraction: f64,
    pub significant: bool,
    /// χ² of the cost drop, corrected for the residual's correlation time.
    pub chi2: f64,
    /// Threshold χ² for the candidate's number of parameters (p < 0.001).
    pub chi2_threshold: f64,
    /// Whether the record can tell this effect at all.
    pub identifiable: bool,
    /// The effect's main parameter: fitted value ± standard error.
    pub magnitude: Option<FittedParam>,
    /// All parameters of the joint refit.
    pub parameters: Vec<FittedParam>,
    pub mae_force_after: f64,
    /// Where the improvement comes from, e.g. `phase=pressing` with its share.
    pub evidence: Vec<(String, f64)>,
    pub explanation: String,
    pub warnings: Vec<String>,
    #[serde(skip)]
    pub model: Option<Box<dyn ModelUnderTest>>,
    #[serde(skip)]
    pub fit: Option<FitOutcome>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Diagnosis {
    pub baseline: Baseline,
    /// Refit of the existing parameters alone (the reference of the candidates).
    pub refit: Baseline,
    pub ranking: Vec<Candidate>,
    /// One line: what is missing, or that nothing significant is.
    pub summary: String,
    /// Pairs that explain significantly more together than either alone.
    pub pairs: Vec<PairFinding>,
    #[serde(skip)]
    pub refit_model: Option<Box<dyn ModelUnderTest>>,
}

#[derive(Clone, Debug, Serialize)]
pub struct PairFinding {
    pub effects: [String; 2],
    pub explained_fraction: f64,
    pub significant: bool,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct Baseline {
    pub mae_force: f64,
    pub rmse_force: f64,
    pub cost: f64,
}

/// χ² quantile at p = 0.001 for `q` degrees of freedom (Wilson–Hilferty).
pub fn chi2_threshold(q: usize) -> f64 {
    let q = q.max(1) as f64;
    let z = 3.090_232; // one-sided normal quantile at 0.999
    let a = 2.0 / (9.0 * q);
    q * (1.0 - a + z * a.sqrt()).powi(3)
}

fn baseline_of(residual: &[f64], cost: f64) -> Baseline {
    let s = ErrorStats::of(residual.iter().copied());
    Baseline {
        mae_force: s.mae,
        rmse_force: s.rmse,
        cost,
    }
}

/// Fits the present model's parameters (existing effects, base, offset).
pub fn refit(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<(Box<dyn ModelUnderTest>, FitOutcome), String> {
    let problem = Problem {
        data,
        drive: options.drive,
        params: model.fitted_parameters(),
        force_offset: options.force_offset,
        weights: options.weights(data, model),
        max_iterations: options.max_iterations,
    };
    fit::fit(model, &problem, progress)
}

/// Share of the cost drop per regime, sorted by how concentrated it is.
fn evidence(families: &[RegimeFamily], before: &[f64], after: &[f64]) -> Vec<(String, f64)> {
    let drop: Vec<f64> = before
        .iter()
        .zip(after)
        .map(|(a, b)| a * a - b * b)
        .collect();
    let total: f64 = drop.iter().sum();
    if total <= 0.0 {
        return Vec::new();
    }
    let n = drop.len() as f64;
    let mut out = Vec::new();
    for f in families {
        for (k, label) in f.labels.iter().enumerate() {
            let (mut d, mut count) = (0.0, 0usize);
            for (x, i) in drop.iter().zip(&f.index) {
                if *i == Some(k as u8) {
                    d += x;
                    count += 1;
                }
            }
            let share = d / total;
            let sample_share = count as f64 / n;
            // Keep regimes that carry clearly more of the evidence than of the samples.
            if share > 0.5 && share > 1.3 * sample_share {
                out.push((format!("{}={}", f.name, label), share));
            }
        }
    }
    out.sort_by(|a, b| b.1.total_cmp(&a.1));
    out
}

/// Iteration cap of a candidate's joint refit while screening: with the
/// active-set LM a fit that matters converges in a handful; calibrate polishes
/// the chosen one with the full cap.
const SCREEN_ITERATIONS: usize = 10;

/// Scores one candidate effect (or several at once) against the refit model.
fn score(
    given: &dyn ModelUnderTest,
    refit_model: &dyn ModelUnderTest,
    refit_outcome: &FitOutcome,
    effects: &[String],
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<Candidate, String> {
    let mut model = refit_model.clone_box();
    let mut start_model = given.clone_box();
    for e in effects {
        model.set_enabled(e, true)?;
        start_model.set_enabled(e, true)?;
    }
    let candidate_params: Vec<_> = effects
        .iter()
        .flat_map(|e| model.effect_parameters(e))
        .collect();
    let q = candidate_params.len();
    let name = effects.join("+");
    // Could the record tell? Move the candidate's parameters by their scale and look.
    let (fc, _) = channels_of(refit_model);
    let sigma = options.weights(data, refit_model).force_sigma;
    let on = model.simulate(data, options.drive)?;
    let off = refit_model.simulate(data, options.drive)?;
    let visible = on
        .force
        .iter()
        .zip(&off.force)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let current_visible = match (&on.current, &off.current) {
        (Some(a), Some(b)) => a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max),
        _ => 0.0,
    };
    let w = options.weights(data, refit_model);
    let identifiable = visible > 0.5 * sigma || current_visible > 0.5 * w.current_sigma;
    if !identifiable {
        return Ok(Candidate {
            effect: name.clone(),
            explained_fraction: 0.0,
            significant: false,
            chi2: 0.0,
            chi2_threshold: chi2_threshold(q),
            identifiable: false,
            magnitude: None,
            parameters: Vec::new(),
            mae_force_after: ErrorStats::of(refit_outcome.force_residual.iter().copied()).mae,
            evidence: Vec::new(),
            explanation: format!(
                "{name}: the data cannot tell: switching it on at its default changes the force by at most {visible:.3} N (noise {sigma:.3} N); this record does not excite it"
            ),
            warnings: Vec::new(),
            model: None,
            fit: None,
        });
    }
    let mut params = model.fitted_parameters();
    // Candidate's parameters first in the report; the existing ones are refitted with them.
    params.sort_by_key(|p| !candidate_params.iter().any(|c| c.name == p.name));
    let problem = Problem {
        data,
        drive: options.drive,
        params,
        force_offset: options.force_offset,
        weights: w,
        max_iterations: options.max_iterations.min(SCREEN_ITERATIONS),
    };
    // Start from the model as given: the refit without the effect may have bent the
    // existing parameters to mimic it. Fall back to the refit's values if that start is worse.
    let (mut fitted, mut outcome) = fit::fit(start_model.as_ref(), &problem, progress)?;
    if outcome.cost_after > 0.999 * refit_outcome.cost_after {
        let (f2, o2) = fit::fit(model.as_ref(), &problem, progress)?;
        if o2.cost_after < outcome.cost_after {
            (fitted, outcome) = (f2, o2);
        }
    }
    let c0 = refit_outcome.cost_after;
    let c1 = outcome.cost_after.min(c0);
    let dof = (outcome.residual_count as f64 - problem.params.len() as f64).max(1.0);
    let s2 = (2.0 * c1 / dof).max(1e-300);
    let tau = outcome.correlation_time.max(refit_outcome.correlation_time);
    let chi2 = 2.0 * (c0 - c1) / (s2 * tau);
    let threshold = chi2_threshold(q);
    let explained_fraction = if c0 > 0.0 { (c0 - c1) / c0 } else { 0.0 };
    let magnitude = outcome
        .params
        .iter()
        .find(|p| candidate_params.first().is_some_and(|c| c.name == p.name))
        .cloned();
    let families = model.regimes(data);
    let evidence = evidence(
        &families,
        &refit_outcome.force_residual,
        &outcome.force_residual,
    );
    // A magnitude indistinguishable from zero is no finding even if the cost moved.
    let magnitude_clear = magnitude
        .as_ref()
        .is_none_or(|m| m.std_error.is_finite() && m.value.abs() > 2.0 * m.std_error);
    let significant = chi2 > threshold && magnitude_clear && explained_fraction > 1e-3;
    let mae_after = ErrorStats::of(outcome.force_residual.iter().copied()).mae;
    let where_ = if evidence.is_empty() {
        "spread over the whole record".to_string()
    } else {
        evidence
            .iter()
            .take(3)
            .map(|(r, s)| format!("{r} ({:.0} %)", 100.0 * s))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mag = magnitude.as_ref().map(|m| m.display()).unwrap_or_default();
    let explanation = if significant {
        format!(
            "{name}: significant, explains {:.1} % of the residual (force MAE {:.3} → {:.3} N), {mag}; evidence from {where_}",
            100.0 * explained_fraction,
            ErrorStats::of(refit_outcome.force_residual.iter().copied()).mae,
            mae_after
        )
    } else {
        let reason = if chi2 <= threshold {
            format!("χ² {chi2:.1} ≤ {threshold:.1} at p = 0.001")
        } else if !magnitude_clear {
            format!(
                "χ² {chi2:.1} > {threshold:.1}, but the fitted magnitude is within 2 standard errors of zero"
            )
        } else {
            "it explains less than 0.1 % of the residual".to_string()
        };
        format!(
            "{name}: not significant (explains {:.2} % of the residual; {reason}), {mag}",
            100.0 * explained_fraction
        )
    };
    let _ = fc;
    Ok(Candidate {
        effect: name,
        explained_fraction,
        significant,
        chi2,
        chi2_threshold: threshold,
        identifiable: true,
        magnitude,
        parameters: outcome.params.clone(),
        mae_force_after: mae_after,
        evidence,
        explanation,
        warnings: outcome.warnings.clone(),
        model: Some(fitted),
        fit: Some(outcome),
    })
}

/// Ranks every switched-off effect of the model by what it explains.
pub fn diagnose(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<Diagnosis, String> {
    diagnose_from(model, None, data, options, progress)
}

/// [`diagnose`] with the refit of the existing parameters already done (calibrate has it).
fn diagnose_from(
    model: &dyn ModelUnderTest,
    known_refit: Option<(Box<dyn ModelUnderTest>, FitOutcome)>,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<Diagnosis, String> {
    let base = compare(model, data, options.drive, 0.0)?;
    let (refit_model, refit_outcome) = match known_refit {
        Some(r) => r,
        None => refit(model, data, options, progress)?,
    };
    let off: Vec<String> = model
        .effects()
        .into_iter()
        .map(|e| e.name)
        .filter(|n| !model.is_enabled(n))
        .collect();
    // Candidates in parallel, two at a time (each fit parallelises its Jacobian too).
    let mut ranking: Vec<Candidate> = Vec::new();
    let results: Vec<Result<Candidate, String>> = std::thread::scope(|scope| {
        let handles: Vec<_> = off
            .iter()
            .map(|e| {
                let rm = refit_model.as_ref();
                let ro = &refit_outcome;
                scope.spawn(move || {
                    score(
                        model,
                        rm,
                        ro,
                        std::slice::from_ref(e),
                        data,
                        options,
                        progress,
                    )
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("a diagnosis thread panicked".into()))
            })
            .collect()
    });
    for r in results {
        ranking.push(r?);
    }
    ranking.sort_by(|a, b| {
        b.significant
            .cmp(&a.significant)
            .then(b.explained_fraction.total_cmp(&a.explained_fraction))
    });
    // Non-additive effects: when no single one is significant, look at pairs of the best three.
    let mut pairs = Vec::new();
    if !ranking.iter().any(|c| c.significant) {
        let top: Vec<String> = ranking
            .iter()
            .filter(|c| c.identifiable)
            .take(3)
            .map(|c| c.effect.clone())
            .collect();
        for a in 0..top.len() {
            for b in a + 1..top.len() {
                let pair = [top[a].clone(), top[b].clone()];
                let c = score(
                    model,
                    refit_model.as_ref(),
                    &refit_outcome,
                    &pair,
                    data,
                    options,
                    progress,
                )?;
                let single = ranking
                    .iter()
                    .filter(|r| r.effect == top[a] || r.effect == top[b])
                    .map(|r| r.explained_fraction)
                    .sum::<f64>();
                if c.significant && c.explained_fraction > 1.5 * single {
                    pairs.push(PairFinding {
                        effects: pair,
                        explained_fraction: c.explained_fraction,
                        significant: true,
                    });
                }
            }
        }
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
        None if pairs.is_empty() => {
            "nothing significant is missing: no switched-off effect explains the residual beyond the noise".into()
        }
        None => format!(
            "no single effect is significant, but together {} are",
            pairs[0].effects.join(" and ")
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
    let refit = baseline_of(&refit_outcome.force_residual, refit_outcome.cost_after);
    Ok(Diagnosis {
        baseline: Baseline {
            mae_force: base.force.mae,
            rmse_force: base.force.rmse,
            cost: refit_outcome.cost_before,
        },
        refit,
        ranking,
        summary,
        pairs,
        refit_model: Some(refit_model),
    })
}

/// What a calibrate round adds: effects, the fitted model, its fit, why.
type Pick = (Vec<String>, Box<dyn ModelUnderTest>, FitOutcome, String);

/// One round of the calibrate loop.
#[derive(Clone, Debug, Serialize)]
pub struct Round {
    pub round: usize,
    /// The effect added this round (`None` for round 0, the model as given).
    pub added: Option<String>,
    pub why: String,
    pub mae_force: f64,
    pub rmse_force: f64,
    pub validation_mae_force: Option<f64>,
    pub validation_rmse_force: Option<f64>,
    pub parameters: Vec<FittedParam>,
}

#[derive(Debug)]
pub struct Calibration {
    pub rounds: Vec<Round>,
    pub added: Vec<String>,
    pub model: Box<dyn ModelUnderTest>,
    pub final_diagnosis: Diagnosis,
    pub offset: f64,
}

/// Compare → diagnose → add the top significant effect (fitted jointly) → repeat.
pub fn calibrate(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    validation: Option<&Measurement>,
    options: &Options,
    max_rounds: usize,
    progress: Option<&(dyn Fn() + Sync)>,
    mut on_round: impl FnMut(&Round),
) -> Result<Calibration, String> {
    let validate =
        |m: &dyn ModelUnderTest, offset: f64| -> Result<(Option<f64>, Option<f64>), String> {
            match validation {
                Some(v) => {
                    let c = compare(m, v, options.drive, offset)?;
                    Ok((Some(c.force.mae), Some(c.force.rmse)))
                }
                None => Ok((None, None)),
            }
        };
    let base = compare(model, data, options.drive, 0.0)?;
    let (vm, vr) = validate(model, 0.0)?;
    let mut rounds = vec![Round {
        round: 0,
        added: None,
        why: "the model as given".into(),
        mae_force: base.force.mae,
        rmse_force: base.force.rmse,
        validation_mae_force: vm,
        validation_rmse_force: vr,
        parameters: Vec::new(),
    }];
    on_round(&rounds[0]);
    let mut current = model.clone_box();
    let mut added = Vec::new();
    let mut offset = 0.0;
    // The fit that produced `current` (None for the model as given).
    let mut current_fit: Option<(Box<dyn ModelUnderTest>, FitOutcome)> = None;
    loop {
        let diagnosis = diagnose_from(
            current.as_ref(),
            current_fit.take(),
            data,
            options,
            progress,
        )?;
        let pick: Option<Pick> = if let Some(top) = diagnosis.ranking.iter().find(|c| c.significant)
        {
            Some((
                vec![top.effect.clone()],
                top.model
                    .clone()
                    .ok_or("internal: fitted candidate without a model")?,
                top.fit.clone().ok_or("internal: candidate without a fit")?,
                top.explanation.clone(),
            ))
        } else if let Some(pair) = diagnosis.pairs.first() {
            // Non-additive pair: fit both together.
            let mut m = diagnosis
                .refit_model
                .clone()
                .ok_or("internal: no refit model")?;
            for e in &pair.effects {
                m.set_enabled(e, true)?;
            }
            let (fitted, outcome) = refit(m.as_ref(), data, options, progress)?;
            Some((
                pair.effects.to_vec(),
                fitted,
                outcome,
                format!(
                    "{} together explain {:.1} % (neither alone is significant)",
                    pair.effects.join(" and "),
                    100.0 * pair.explained_fraction
                ),
            ))
        } else {
            None
        };
        let Some((effects, fitted, outcome, why)) = pick else {
            return Ok(Calibration {
                rounds,
                added,
                model: current,
                final_diagnosis: diagnosis,
                offset,
            });
        };
        // Polish: the same model refitted from the user's starting values. Earlier rounds may
        // have bent parameters to mimic the effect that was still missing then.
        let (fitted, outcome) = {
            let mut restart = fitted.clone_box();
            for p in restart.fitted_parameters() {
                restart.set(&p, model.get(&p).clamp(p.lower, p.upper));
            }
            let (f2, o2) = refit(restart.as_ref(), data, options, progress)?;
            if o2.cost_after < outcome.cost_after {
                (f2, o2)
            } else {
                (fitted, outcome)
            }
        };
        let parameters = outcome.params.clone();
        current_fit = Some((fitted.clone_box(), outcome));
        offset = parameters
            .iter()
            .find(|p| p.name == fit::FORCE_OFFSET)
            .map(|p| p.value)
            .unwrap_or(0.0);
        current = fitted;
        let c = compare(current.as_ref(), data, options.drive, offset)?;
        let (vm, vr) = validate(current.as_ref(), offset)?;
        added.extend(effects.iter().cloned());
        let round = Round {
            round: rounds.len(),
            added: Some(effects.join("+")),
            why,
            mae_force: c.force.mae,
            rmse_force: c.force.rmse,
            validation_mae_force: vm,
            validation_rmse_force: vr,
            parameters,
        };
        on_round(&round);
        rounds.push(round);
        if rounds.len() > max_rounds {
            let final_diagnosis = diagnose(current.as_ref(), data, options, progress)?;
            return Ok(Calibration {
                rounds,
                added,
                model: current,
                final_diagnosis,
                offset,
            });
        }
    }
}
