//! Compare, diagnose, calibrate: the generic workflow on any [`ModelUnderTest`].
//!
//! A candidate effect is scored by refitting the model with it switched on
//! *jointly* with the parameters already in the model (docs/model.md §9: a
//! signature regressed alone misses collinear effects), against the same
//! refit without it. Significance is a χ² test on the cost drop with the
//! residual's correlation time taken into account (colored noise such as a
//! fluctuating friction would otherwise make everything "significant").

use serde::Serialize;

use super::data::Measurement;
use super::error::{MeasurementError, Result};
use super::fit::{self, FitOutcome, FittedParam, Problem, Weights};
use super::model::{Drive, EffectId, ModelUnderTest, Prediction, RegimeFamily};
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

/// The error of a prediction of `data`.
fn comparison(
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

/// The verdict on one switched-off effect.
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    /// The effect's name (`a+b` for a pair).
    pub effect: String,
    #[serde(skip)]
    pub effects: Vec<EffectId>,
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
    #[serde(skip)]
    pub ids: [EffectId; 2],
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
) -> Result<(Box<dyn ModelUnderTest>, FitOutcome)> {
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

/// The model a diagnosis starts from and its refit: what every candidate is scored against.
struct Reference<'a> {
    given: &'a dyn ModelUnderTest,
    model: &'a dyn ModelUnderTest,
    outcome: &'a FitOutcome,
    data: &'a Measurement,
    options: &'a Options,
    progress: Option<&'a (dyn Fn() + Sync)>,
}

impl Reference<'_> {
    fn mae(&self) -> f64 {
        ErrorStats::of(self.outcome.force_residual.iter().copied()).mae
    }

    /// How much switching the candidate on at its defaults (`with`) moves the
    /// force, N, and whether that or the current's change stands out of the noise.
    fn visible(&self, with: &dyn ModelUnderTest) -> Result<(f64, bool)> {
        let w = self.options.weights(self.data, self.model);
        let on = with.simulate(self.data, self.options.drive)?;
        let off = self.model.simulate(self.data, self.options.drive)?;
        let largest = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        let force = largest(&on.force, &off.force);
        let current = match (&on.current, &off.current) {
            (Some(a), Some(b)) => largest(a, b),
            _ => 0.0,
        };
        let told = force > 0.5 * w.force_sigma || current > 0.5 * w.current_sigma;
        Ok((force, told))
    }

    /// The verdict on an effect the record does not excite.
    fn cannot_tell(&self, name: String, effects: &[EffectId], q: usize, visible: f64) -> Candidate {
        let sigma = self.options.weights(self.data, self.model).force_sigma;
        Candidate {
            explanation: format!(
                "{name}: the data cannot tell: switching it on at its default changes the force by at most {visible:.3} N (noise {sigma:.3} N); this record does not excite it"
            ),
            effect: name,
            effects: effects.to_vec(),
            explained_fraction: 0.0,
            significant: false,
            chi2: 0.0,
            chi2_threshold: chi2_threshold(q),
            identifiable: false,
            magnitude: None,
            parameters: Vec::new(),
            mae_force_after: self.mae(),
            evidence: Vec::new(),
            warnings: Vec::new(),
            model: None,
            fit: None,
        }
    }

    /// The joint refit with the candidate on. It starts from the model as given:
    /// the refit without the effect may have bent the existing parameters to
    /// mimic it; the refit's values are the fallback if that start is worse.
    fn joint_fit(
        &self,
        with: &dyn ModelUnderTest,
        given_with: &dyn ModelUnderTest,
        candidate_params: &[super::model::ParamId],
    ) -> Result<(Box<dyn ModelUnderTest>, FitOutcome)> {
        let mut params = with.fitted_parameters();
        // Candidate's parameters first in the report; the existing ones are refitted with them.
        params.sort_by_key(|p| !candidate_params.contains(p));
        let problem = Problem {
            data: self.data,
            drive: self.options.drive,
            params,
            force_offset: self.options.force_offset,
            weights: self.options.weights(self.data, self.model),
            max_iterations: self.options.max_iterations.min(SCREEN_ITERATIONS),
        };
        let (fitted, outcome) = fit::fit(given_with, &problem, self.progress)?;
        if outcome.cost_after > 0.999 * self.outcome.cost_after {
            let (f2, o2) = fit::fit(with, &problem, self.progress)?;
            if o2.cost_after < outcome.cost_after {
                return Ok((f2, o2));
            }
        }
        Ok((fitted, outcome))
    }

    /// Scores one candidate effect (or several at once) against the refit model.
    fn score(&self, effects: &[EffectId]) -> Result<Candidate> {
        let mut with = self.model.clone_box();
        let mut given_with = self.given.clone_box();
        for &e in effects {
            with.set_enabled(e, true);
            given_with.set_enabled(e, true);
        }
        let candidate_params: Vec<_> = effects
            .iter()
            .flat_map(|&e| with.effect_parameters(e))
            .collect();
        let q = candidate_params.len();
        let name = effects
            .iter()
            .map(|&e| with.effect_name(e))
            .collect::<Vec<_>>()
            .join("+");
        // Could the record tell? Switch the candidate on at its defaults and look.
        let (visible, told) = self.visible(with.as_ref())?;
        if !told {
            return Ok(self.cannot_tell(name, effects, q, visible));
        }
        let (fitted, outcome) =
            self.joint_fit(with.as_ref(), given_with.as_ref(), &candidate_params)?;
        let c0 = self.outcome.cost_after;
        let c1 = outcome.cost_after.min(c0);
        let fitted_count = with.fitted_parameters().len();
        let dof = (outcome.residual_count as f64 - fitted_count as f64).max(1.0);
        let s2 = (2.0 * c1 / dof).max(1e-300);
        let tau = outcome.correlation_time.max(self.outcome.correlation_time);
        let chi2 = 2.0 * (c0 - c1) / (s2 * tau);
        let magnitude = outcome
            .params
            .iter()
            .find(|p| p.param.is_some() && p.param == candidate_params.first().copied())
            .cloned();
        let evidence = evidence(
            &with.regimes(self.data),
            &self.outcome.force_residual,
            &outcome.force_residual,
        );
        let mut candidate = Candidate {
            effect: name,
            effects: effects.to_vec(),
            explained_fraction: if c0 > 0.0 { (c0 - c1) / c0 } else { 0.0 },
            significant: false,
            chi2,
            chi2_threshold: chi2_threshold(q),
            identifiable: true,
            magnitude,
            parameters: outcome.params.clone(),
            mae_force_after: ErrorStats::of(outcome.force_residual.iter().copied()).mae,
            evidence,
            explanation: String::new(),
            warnings: outcome.warnings.clone(),
            model: Some(fitted),
            fit: Some(outcome),
        };
        self.judge(&mut candidate);
        Ok(candidate)
    }

    /// Significance and the one line that says why.
    fn judge(&self, c: &mut Candidate) {
        // A magnitude indistinguishable from zero is no finding even if the cost moved.
        let magnitude_clear = c
            .magnitude
            .as_ref()
            .is_none_or(|m| m.std_error.is_finite() && m.value.abs() > 2.0 * m.std_error);
        let (chi2, threshold) = (c.chi2, c.chi2_threshold);
        c.significant = chi2 > threshold && magnitude_clear && c.explained_fraction > 1e-3;
        let mag = c
            .magnitude
            .as_ref()
            .map(|m| m.display())
            .unwrap_or_default();
        c.explanation = if c.significant {
            let where_ = if c.evidence.is_empty() {
                "spread over the whole record".to_string()
            } else {
                c.evidence
                    .iter()
                    .take(3)
                    .map(|(r, s)| format!("{r} ({:.0} %)", 100.0 * s))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            format!(
                "{}: significant, explains {:.1} % of the residual (force MAE {:.3} → {:.3} N), {mag}; evidence from {where_}",
                c.effect,
                100.0 * c.explained_fraction,
                self.mae(),
                c.mae_force_after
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
                "{}: not significant (explains {:.2} % of the residual; {reason}), {mag}",
                c.effect,
                100.0 * c.explained_fraction
            )
        };
    }

    /// Every switched-off effect scored, in parallel (each fit parallelises
    /// its Jacobian too), the significant first, then by what they explain.
    fn rank(&self) -> Result<Vec<Candidate>> {
        let off = self.given.disabled();
        let results: Vec<Result<Candidate>> = std::thread::scope(|scope| {
            let handles: Vec<_> = off
                .iter()
                .map(|e| scope.spawn(move || self.score(std::slice::from_ref(e))))
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or(Err(MeasurementError::Panicked("diagnosing")))
                })
                .collect()
        });
        let mut ranking = results.into_iter().collect::<Result<Vec<_>>>()?;
        ranking.sort_by(|a, b| {
            b.significant
                .cmp(&a.significant)
                .then(b.explained_fraction.total_cmp(&a.explained_fraction))
        });
        Ok(ranking)
    }

    /// Non-additive effects: when no single one is significant, pairs of the
    /// best three that explain significantly more together than alone.
    fn pairs(&self, ranking: &[Candidate]) -> Result<Vec<PairFinding>> {
        let mut pairs = Vec::new();
        if ranking.iter().any(|c| c.significant) {
            return Ok(pairs);
        }
        let top: Vec<&Candidate> = ranking.iter().filter(|c| c.identifiable).take(3).collect();
        for a in 0..top.len() {
            for b in a + 1..top.len() {
                let ids = [top[a].effects[0], top[b].effects[0]];
                let c = self.score(&ids)?;
                let single = top[a].explained_fraction + top[b].explained_fraction;
                if c.significant && c.explained_fraction > 1.5 * single {
                    pairs.push(PairFinding {
                        effects: [top[a].effect.clone(), top[b].effect.clone()],
                        ids,
                        explained_fraction: c.explained_fraction,
                        significant: true,
                    });
                }
            }
        }
        Ok(pairs)
    }
}

/// One line: what is missing, or that nothing significant is.
fn summary(ranking: &[Candidate], pairs: &[PairFinding]) -> String {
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
    summary
}

/// Ranks every switched-off effect of the model by what it explains.
pub fn diagnose(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<Diagnosis> {
    diagnose_from(model, None, data, options, progress)
}

/// [`diagnose`] with the refit of the existing parameters already done (calibrate has it).
pub(super) fn diagnose_from(
    model: &dyn ModelUnderTest,
    known_refit: Option<(Box<dyn ModelUnderTest>, FitOutcome)>,
    data: &Measurement,
    options: &Options,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<Diagnosis> {
    let base = compare(model, data, options.drive, 0.0)?;
    let (refit_model, refit_outcome) = match known_refit {
        Some(r) => r,
        None => refit(model, data, options, progress)?,
    };
    let reference = Reference {
        given: model,
        model: refit_model.as_ref(),
        outcome: &refit_outcome,
        data,
        options,
        progress,
    };
    let ranking = reference.rank()?;
    let pairs = reference.pairs(&ranking)?;
    Ok(Diagnosis {
        baseline: Baseline {
            mae_force: base.force.mae,
            rmse_force: base.force.rmse,
            cost: refit_outcome.cost_before,
        },
        refit: baseline_of(&refit_outcome.force_residual, refit_outcome.cost_after),
        summary: summary(&ranking, &pairs),
        ranking,
        pairs,
        refit_model: Some(refit_model),
    })
}
