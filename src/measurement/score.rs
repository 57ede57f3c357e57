//! Scoring a change to the model: a candidate effect (physical or `sensor.*`)
//! switched on, or the present parameters refitted.
//!
//! A candidate is scored by refitting the model with it switched on *jointly*
//! with the parameters already in the model (docs/model.md §9: a signature
//! regressed alone misses collinear effects), against the same refit without
//! it. It is a finding only when it is both statistically significant and
//! worth having (docs/model.md §14):
//! - χ² of the cost drop, corrected for the residual's correlation time, above
//!   its p = 0.001 threshold;
//! - the magnitude more than two standard errors from "no effect";
//! - it explains at least [`MIN_SHARE`] of the residual;
//! - it lowers the error on held-out time blocks (blocked cross-validation).
//!
//! Before any fit the record must be able to tell: the effect is moved over
//! its plausible range and must change the prediction beyond the noise. A
//! one-step Gauss–Newton estimate of the joint refit (the reference's
//! Jacobian plus the candidate's columns) screens the candidates; only those
//! that may explain a share worth having are refitted in full.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::data::Measurement;
use super::diagnose::Options;
use super::error::Result;
use super::fit::{self, FitOutcome, FittedParam, Linearisation, Problem, Weights};
use super::model::{EffectId, EffectKind, ModelUnderTest, ParamId, Prediction, RegimeFamily};
use super::parallel;
use super::regimes::ErrorStats;
use super::warnings::Warning;

/// The least share of the residual a change must explain to be worth having.
pub const MIN_SHARE: f64 = 0.01;

/// A candidate alone wins over refitting everything when it explains at most
/// this much less of the residual (it moves one or two parameters, not all).
pub const CHEAPER_BY: f64 = 0.02;

/// The least share the one-step estimate must reach for a candidate to be
/// refitted in full: a quarter of [`MIN_SHARE`], the margin the estimate is
/// given for what a full refit may add.
const WORTH_A_REFIT: f64 = 0.25 * MIN_SHARE;

/// Iteration cap of a candidate's joint refit while screening: with the
/// active-set LM a fit that matters converges in a handful; calibrate polishes
/// the chosen one with the full cap.
const SCREEN_ITERATIONS: usize = 10;

/// χ² quantile at p = 0.001 for `q` degrees of freedom (Wilson–Hilferty).
pub fn chi2_threshold(q: usize) -> f64 {
    let q = q.max(1) as f64;
    let z = 3.090_232; // one-sided normal quantile at 0.999
    let a = 2.0 / (9.0 * q);
    q * (1.0 - a + z * a.sqrt()).powi(3)
}

/// The statistics that decide whether a change to the model is a finding.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Evidence {
    /// Share of the weighted residual cost the change removes.
    pub explained_fraction: f64,
    /// Share of the cost on held-out time blocks it removes.
    pub held_out_fraction: f64,
    /// χ² of the cost drop, corrected for the residual's correlation time.
    pub chi2: f64,
    /// Threshold for the change's number of parameters (p < 0.001).
    pub chi2_threshold: f64,
}

impl Evidence {
    /// From the cost and held-out cost before and after (`q` new parameters,
    /// `dof` residual degrees of freedom after, correlation time `tau`).
    fn between(before: (f64, f64), after: (f64, f64), q: usize, dof: f64, tau: f64) -> Self {
        let (c0, cv0) = before;
        let c1 = after.0.min(c0);
        let s2 = (2.0 * c1 / dof.max(1.0)).max(1e-300);
        let share = |a: f64, b: f64| if a > 0.0 { (a - b) / a } else { 0.0 };
        Self {
            explained_fraction: share(c0, c1),
            held_out_fraction: share(cv0, after.1),
            chi2: 2.0 * (c0 - c1) / (s2 * tau.max(1.0)),
            chi2_threshold: chi2_threshold(q),
        }
    }

    /// Why the change is not a finding, if it is not (`magnitude_clear`: the
    /// main parameter stands out of its standard error).
    pub fn refusal(&self, magnitude_clear: bool) -> Option<String> {
        let (chi2, threshold) = (self.chi2, self.chi2_threshold);
        if chi2 <= threshold {
            Some(format!("χ² {chi2:.1} ≤ {threshold:.1} at p = 0.001"))
        } else if !magnitude_clear {
            Some(format!(
                "χ² {chi2:.1} > {threshold:.1}, but the fitted magnitude is within 2 standard errors of none"
            ))
        } else if self.explained_fraction < MIN_SHARE {
            Some(format!(
                "it explains less than the {:.0} % worth having",
                100.0 * MIN_SHARE
            ))
        } else if self.held_out_fraction < 0.5 * MIN_SHARE {
            Some(format!(
                "it does not lower the error on held-out time blocks ({:+.2} %)",
                100.0 * self.held_out_fraction
            ))
        } else {
            None
        }
    }
}

/// The verdict on one switched-off effect (or several at once).
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    /// The effect's name (`a+b` for a pair).
    pub effect: String,
    #[serde(skip)]
    pub effects: Vec<EffectId>,
    /// `physical` or `sensor`.
    pub kind: &'static str,
    /// Share of the weighted residual cost (after refitting the existing
    /// parameters) that switching this effect on removes.
    pub explained_fraction: f64,
    /// The same share on held-out time blocks.
    pub held_out_fraction: f64,
    pub significant: bool,
    pub chi2: f64,
    pub chi2_threshold: f64,
    /// Whether the record can tell this effect at all.
    pub identifiable: bool,
    /// Judged on the one-step estimate alone (it cannot explain a share worth a full refit).
    pub screened: bool,
    /// The effect's main parameter: fitted value ± standard error.
    pub magnitude: Option<FittedParam>,
    /// Whether that magnitude stands out of "no effect" (false: the effect
    /// explains through its other parameters, a spring through its preload).
    pub magnitude_told: bool,
    /// All parameters of the joint refit.
    pub parameters: Vec<FittedParam>,
    pub mae_force_after: f64,
    /// Where the improvement comes from, e.g. `phase=pressing` with its share.
    pub evidence: Vec<(String, f64)>,
    pub explanation: String,
    pub warnings: Vec<Warning>,
    #[serde(skip)]
    pub model: Option<Box<dyn ModelUnderTest>>,
    #[serde(skip)]
    pub fit: Option<FitOutcome>,
    /// The one-step linearisation: the candidate's Jacobian columns (pairs reuse them).
    #[serde(skip)]
    columns: Option<Columns>,
}

/// What a fitted effect's main magnitude says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Magnitude {
    /// More than two standard errors from "no effect".
    Clear,
    /// Not told, but the effect explains without it (a spring's preload).
    Untold,
    /// Not told, and without it the effect is nothing.
    Nothing,
}

/// A candidate's parameters and their Jacobian columns (Debug shows the shape only).
#[derive(Clone)]
struct Columns(Vec<ParamId>, DMatrix<f64>);

impl std::fmt::Debug for Columns {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Columns({:?}, {}×{})",
            self.0,
            self.1.nrows(),
            self.1.ncols()
        )
    }
}

/// Share of the cost drop per regime within each family (positive drops only,
/// so a share never exceeds 100 %), the families whose evidence is concentrated.
pub fn evidence(families: &[RegimeFamily], before: &[f64], after: &[f64]) -> Vec<(String, f64)> {
    let drop: Vec<f64> = before
        .iter()
        .zip(after)
        .map(|(a, b)| a * a - b * b)
        .collect();
    let n = drop.len().max(1) as f64;
    let mut out = Vec::new();
    for f in families {
        let mut per = vec![(0.0, 0usize); f.labels.len()];
        for (x, i) in drop.iter().zip(&f.index) {
            if let Some(k) = i {
                per[*k as usize].0 += x;
                per[*k as usize].1 += 1;
            }
        }
        let total: f64 = per.iter().map(|(d, _)| d.max(0.0)).sum();
        if total <= 0.0 {
            continue;
        }
        for (label, (d, count)) in f.labels.iter().zip(per) {
            let share = d.max(0.0) / total;
            // Keep regimes that carry clearly more of the evidence than of the samples.
            if share > 0.5 && share > 1.3 * count as f64 / n {
                out.push((format!("{}={}", f.name, label), share));
            }
        }
    }
    out.sort_by(|a, b| b.1.total_cmp(&a.1));
    out
}

/// The refit model a diagnosis starts from: what every candidate is scored against.
pub struct Reference<'a> {
    /// The model as given, before the refit.
    pub given: &'a dyn ModelUnderTest,
    /// Its refit.
    pub model: &'a dyn ModelUnderTest,
    pub outcome: &'a FitOutcome,
    pub data: &'a Measurement,
    /// The record's regimes (they depend on the record alone: computed once).
    pub families: &'a [RegimeFamily],
    pub options: &'a Options,
    pub weights: Weights,
    pub progress: Option<&'a (dyn Fn() + Sync)>,
    /// Why no change is worth having, when the reference is already at the noise.
    pub at_noise: Option<String>,
    /// Fit a candidate's own parameters only (the others as the reference has
    /// them): the cheapest explanation, against a refit of everything.
    pub alone: bool,
}

/// What the one-step screening found for a candidate switched on.
struct Screen {
    /// The joint refit's start: the better of "on at its values" and the one-step point.
    start: Box<dyn ModelUnderTest>,
    /// Share of the cost the one-step point really removes (a lower bound of the refit's).
    actual: f64,
    /// Share the linearisation predicts.
    predicted: f64,
    columns: Columns,
}

impl Reference<'_> {
    fn mae(&self) -> f64 {
        ErrorStats::of(self.outcome.force_residual.iter().copied()).mae
    }

    fn cost(&self) -> f64 {
        self.outcome.cost_after
    }

    pub fn problem(&self, params: Vec<ParamId>, max_iterations: usize) -> Problem<'_> {
        Problem {
            data: self.data,
            drive: self.options.drive,
            params,
            weights: self.weights,
            max_iterations,
        }
    }

    /// How far a prediction is from the reference's, N (force) and A (current).
    fn change(&self, p: &Prediction) -> (f64, f64) {
        let largest = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        let reference = &self.outcome.prediction;
        let current = match (&p.current, &reference.current) {
            (Some(a), Some(b)) => largest(a, b),
            _ => 0.0,
        };
        (largest(&p.force, &reference.force), current)
    }

    fn told(&self, (force, current): (f64, f64)) -> bool {
        force > 0.5 * self.weights.force_sigma || current > 0.5 * self.weights.current_sigma
    }

    /// Could the record tell the candidate? On at its values (`on`, its
    /// prediction), then each of its parameters at the ends of its plausible
    /// range: the largest force change and whether anything stood out of the noise.
    fn detectable(
        &self,
        with: &dyn ModelUnderTest,
        on: &Prediction,
        params: &[ParamId],
    ) -> Result<(f64, bool)> {
        let mut largest = self.change(on);
        if self.told(largest) {
            return Ok((largest.0, true));
        }
        for &p in params {
            let info = with.param(p);
            for end in [info.plausible.0, info.plausible.1] {
                let end = end.clamp(info.lower, info.upper);
                if !end.is_finite() || end == with.get(p) {
                    continue;
                }
                let mut moved = with.clone_box();
                moved.set(p, end);
                let c = self.change(&moved.simulate(self.data, self.options.drive)?);
                largest = (largest.0.max(c.0), largest.1.max(c.1));
                if self.told(c) {
                    return Ok((largest.0, true));
                }
            }
        }
        Ok((largest.0, false))
    }

    /// The verdict on an effect the record does not excite over its plausible range.
    fn cannot_tell(
        &self,
        with: &dyn ModelUnderTest,
        effects: &[EffectId],
        params: &[ParamId],
        visible: f64,
    ) -> Candidate {
        let name = names(with, effects);
        let ranges: Vec<String> = params
            .iter()
            .map(|&p| {
                let i = with.param(p);
                format!(
                    "{} over {}..{} {}",
                    i.name,
                    fit::significant(i.plausible.0),
                    fit::significant(i.plausible.1),
                    i.unit
                )
            })
            .collect();
        let moved = if ranges.is_empty() {
            String::new()
        } else {
            format!(" and moving {}", ranges.join(", "))
        };
        let explanation = format!(
            "{name}: the data cannot tell: switching it on{moved} changes the force by at most {visible:.3} N (noise {:.3} N); this record does not excite it",
            self.weights.force_sigma
        );
        let mut c = self.blank(with, effects, params.len());
        c.identifiable = false;
        c.explanation = explanation;
        c
    }

    fn blank(&self, with: &dyn ModelUnderTest, effects: &[EffectId], q: usize) -> Candidate {
        Candidate {
            effect: names(with, effects),
            effects: effects.to_vec(),
            kind: kind_name(with, effects),
            explained_fraction: 0.0,
            held_out_fraction: 0.0,
            significant: false,
            chi2: 0.0,
            chi2_threshold: chi2_threshold(q),
            identifiable: true,
            screened: false,
            magnitude: None,
            magnitude_told: false,
            parameters: Vec::new(),
            mae_force_after: self.mae(),
            evidence: Vec::new(),
            explanation: String::new(),
            warnings: Vec::new(),
            model: None,
            fit: None,
            columns: None,
        }
    }

    /// One Gauss–Newton step of the joint refit from "on at its values": the
    /// reference's Jacobian (existing parameters) beside the candidate's columns.
    fn screen(
        &self,
        with: &dyn ModelUnderTest,
        on: Prediction,
        params: &[ParamId],
        known: Option<Columns>,
    ) -> Result<Screen> {
        let (ids, lin) = match known {
            // A pair reuses its members' columns.
            Some(Columns(ids, columns)) => {
                let r =
                    fit::weighted_residual(self.data, &on, 0.0, &self.weights, &with.channels());
                let held = vec![false; ids.len()];
                (
                    ids,
                    Linearisation {
                        residual: r,
                        jacobian: columns,
                        held,
                    },
                )
            }
            None => {
                let problem = self.problem(params.to_vec(), 1);
                let (_, lin) = fit::linearise(with, &problem, Some(on), self.progress)?;
                (params.to_vec(), lin)
            }
        };
        let reference = self.outcome.linearisation.as_deref();
        let (all, jac) = joined(self.outcome, reference, &ids, &lin.jacobian);
        let c_on = fit::weighted_cost(&lin.residual);
        let r = DVector::from_column_slice(&lin.residual);
        let delta = least_squares_step(&jac, &r);
        let predicted_cost = fit::weighted_cost((&r + &jac * &delta).as_slice());
        let stepped = fit::moved(with, &all, delta.as_slice());
        let p = stepped.simulate(self.data, self.options.drive)?;
        let r_step = fit::weighted_residual(self.data, &p, 0.0, &self.weights, &with.channels());
        let c_step = fit::weighted_cost(&r_step);
        let c0 = self.cost();
        let share = |c: f64| if c0 > 0.0 { (c0 - c) / c0 } else { 0.0 };
        // The step is a start only if it really improves on the reference: a
        // linearisation far from home can land where LM stalls.
        let start = if c_step < c_on.min(c0) {
            stepped
        } else {
            with.clone_box()
        };
        Ok(Screen {
            start,
            actual: share(c_step.min(c_on)),
            predicted: share(predicted_cost),
            columns: Columns(ids, lin.jacobian),
        })
    }

    /// Scores one candidate effect (or several at once) against the reference.
    /// `columns`: known Jacobian columns of the candidate's parameters (pairs).
    fn score(
        &self,
        effects: &[EffectId],
        columns: Option<Columns>,
        full: impl Fn(f64) -> bool,
    ) -> Result<Candidate> {
        let mut with = self.model.clone_box();
        for &e in effects {
            with.set_enabled(e, true);
        }
        let params: Vec<ParamId> = effects
            .iter()
            .flat_map(|&e| with.effect_parameters(e))
            .collect();
        // A sensor fault switched on reads true until fitted: the reference's prediction.
        let reads_true = effects
            .iter()
            .all(|&e| with.effect_kind(e) == EffectKind::Sensor && !self.model.is_enabled(e));
        let on = if reads_true {
            self.outcome.prediction.clone()
        } else {
            with.simulate(self.data, self.options.drive)?
        };
        let (visible, told) = self.detectable(with.as_ref(), &on, &params)?;
        if !told {
            return Ok(self.cannot_tell(with.as_ref(), effects, &params, visible));
        }
        // A pair's columns were taken where its members were on alone, not here.
        let at_with = columns.is_none().then(|| on.clone());
        let screen = self.screen(with.as_ref(), on, &params, columns)?;
        if !full(screen.predicted.max(screen.actual)) {
            return Ok(self.screened_out(with.as_ref(), effects, &params, screen));
        }
        // From the model as given: the refit without the effect may have bent the
        // existing parameters to mimic it (a missing spring's preload read as
        // friction and viscosity); the screening's start is the fallback.
        let mut given_with = self.given.clone_box();
        for &e in effects {
            given_with.set_enabled(e, true);
        }
        let known = at_with
            .filter(|_| same_values(given_with.as_ref(), with.as_ref()))
            .map(|on| self.known_at_with(on, &screen.columns, reads_true));
        let (mut fitted, mut outcome) = self.joint_fit(given_with.as_ref(), &params, known)?;
        // A fallback that starts where the first refit did would repeat it
        // (the reference is the model as given, and the step did not help).
        if outcome.cost_after > 0.999 * self.cost()
            && !same_values(given_with.as_ref(), screen.start.as_ref())
        {
            let (f2, o2) = self.joint_fit(screen.start.as_ref(), &params, None)?;
            if o2.cost_after < outcome.cost_after {
                (fitted, outcome) = (f2, o2);
            }
        }
        let content = self.magnitude_clear(fitted.as_ref(), &outcome, &params)?;
        let mut c = self.judged(with.as_ref(), effects, &params, fitted, outcome, content);
        c.columns = Some(screen.columns);
        Ok(c)
    }

    /// What the joint refit knows at its start when it starts where the
    /// screening did (the model as given is the reference: calibrate's later
    /// rounds, the look-alikes scored given the best): the prediction there
    /// and the candidate's columns; for a sensor fault that reads true until
    /// fitted the prediction is the reference's, and so are the other columns.
    fn known_at_with(&self, on: Prediction, columns: &Columns, reads_true: bool) -> fit::Known {
        let Columns(ids, jac) = columns;
        let mut known: Vec<(ParamId, DVector<f64>)> = ids
            .iter()
            .enumerate()
            .map(|(k, &id)| (id, jac.column(k).into_owned()))
            .collect();
        if let Some(lin) = self.outcome.linearisation.as_deref().filter(|_| reads_true) {
            for (k, id) in fitted_columns(self.outcome).filter(|(_, id)| !ids.contains(id)) {
                known.push((id, lin.jacobian.column(k).into_owned()));
            }
        }
        fit::Known {
            prediction: on,
            columns: known,
        }
    }

    /// The joint refit: every parameter of the model with the candidate on,
    /// the candidate's first in the report.
    fn joint_fit(
        &self,
        start: &dyn ModelUnderTest,
        candidate: &[ParamId],
        known: Option<fit::Known>,
    ) -> Result<(Box<dyn ModelUnderTest>, FitOutcome)> {
        let mut params = if self.alone {
            candidate.to_vec()
        } else {
            start.fitted_parameters()
        };
        params.sort_by_key(|p| !candidate.contains(p));
        let iterations = self.options.max_iterations.min(SCREEN_ITERATIONS);
        fit::fit_from(
            start,
            &self.problem(params, iterations),
            known,
            self.progress,
        )
    }

    /// A candidate the one-step estimate already rules out.
    fn screened_out(
        &self,
        with: &dyn ModelUnderTest,
        effects: &[EffectId],
        params: &[ParamId],
        s: Screen,
    ) -> Candidate {
        let mut c = self.blank(with, effects, params.len());
        c.screened = true;
        c.explained_fraction = s.actual.max(0.0);
        c.held_out_fraction = c.explained_fraction;
        c.columns = Some(s.columns);
        c.explanation = format!(
            "{}: not significant (a one-step joint refit explains {:.2} % of the residual, at most {:.2} % predicted: below the {:.0} % worth having)",
            c.effect,
            100.0 * s.actual.max(0.0),
            100.0 * s.predicted.max(0.0),
            100.0 * MIN_SHARE
        );
        c
    }

    /// Whether the fitted effect is more than nothing: its main magnitude
    /// stands out of its standard error from "no effect" (0, or a sensor
    /// reading true), or, set there, the effect still explains significantly
    /// (it has more than that magnitude: a spring's preload when its stiffness
    /// is not told).
    fn magnitude_clear(
        &self,
        fitted: &dyn ModelUnderTest,
        outcome: &FitOutcome,
        params: &[ParamId],
    ) -> Result<Magnitude> {
        let Some(&main) = params.first() else {
            return Ok(Magnitude::Clear);
        };
        let Some(m) = outcome.params.iter().find(|p| p.param == Some(main)) else {
            return Ok(Magnitude::Clear);
        };
        let info = fitted.param(main);
        let null = match fitted.effect_kind(info.effect.unwrap_or(EffectId(usize::MAX))) {
            EffectKind::Sensor => self.model.get(main),
            EffectKind::Physical => 0.0,
        };
        if m.std_error.is_finite() && (m.value - null).abs() > 2.0 * m.std_error {
            return Ok(Magnitude::Clear);
        }
        let mut without = fitted.clone_box();
        without.set(main, null.clamp(info.lower, info.upper));
        let p = without.simulate(self.data, self.options.drive)?;
        let r = fit::weighted_residual(self.data, &p, 0.0, &self.weights, &fitted.channels());
        let c_null = fit::weighted_cost(&r);
        let dof = (outcome.residual_count as f64 - outcome.params.len() as f64).max(1.0);
        let s2 = (2.0 * outcome.cost_after / dof).max(1e-300);
        let tau = outcome
            .correlation_time
            .max(self.outcome.correlation_time)
            .max(1.0);
        let chi2 = 2.0 * (self.cost() - c_null) / (s2 * tau);
        Ok(
            if chi2 > chi2_threshold(params.len()) && c_null < (1.0 - MIN_SHARE) * self.cost() {
                Magnitude::Untold
            } else {
                Magnitude::Nothing
            },
        )
    }

    /// The full refit's statistics and the one line that says why.
    fn judged(
        &self,
        with: &dyn ModelUnderTest,
        effects: &[EffectId],
        params: &[ParamId],
        fitted: Box<dyn ModelUnderTest>,
        outcome: FitOutcome,
        magnitude: Magnitude,
    ) -> Candidate {
        let q = params.len();
        let fitted_count = if self.alone {
            q
        } else {
            with.fitted_parameters().len()
        };
        let dof = outcome.residual_count as f64 - fitted_count as f64;
        let tau = outcome.correlation_time.max(self.outcome.correlation_time);
        let ev = Evidence::between(
            (self.cost(), self.outcome.cv_cost),
            (outcome.cost_after, outcome.cv_cost),
            q,
            dof,
            tau,
        );
        let mut c = self.blank(with, effects, q);
        c.magnitude = outcome
            .params
            .iter()
            .find(|p| p.param.is_some() && p.param == params.first().copied())
            .cloned();
        c.evidence = evidence(
            self.families,
            &self.outcome.force_residual,
            &outcome.force_residual,
        );
        c.explained_fraction = ev.explained_fraction;
        c.held_out_fraction = ev.held_out_fraction;
        c.chi2 = ev.chi2;
        c.mae_force_after = ErrorStats::of(outcome.force_residual.iter().copied()).mae;
        c.parameters = outcome.params.clone();
        c.warnings = outcome.warnings.clone();
        let magnitude_clear = magnitude != Magnitude::Nothing;
        // A magnitude outside what such a rig has stands in for something the
        // model lacks (not one the record does not tell).
        let told = magnitude == Magnitude::Clear;
        c.magnitude_told = told;
        let implausible = c.magnitude.as_ref().filter(|_| told).and_then(|m| {
            let info = with.param(m.param?);
            info.implausible(m.value).then(|| {
                format!(
                    "{} is outside the plausible {}..{} {}: it stands in for something else",
                    m.display(),
                    fit::significant(info.plausible.0),
                    fit::significant(info.plausible.1),
                    info.unit
                )
            })
        });
        let refusal = self
            .at_noise
            .clone()
            .or_else(|| ev.refusal(magnitude_clear))
            .or(implausible);
        c.significant = refusal.is_none();
        c.explanation = self.explain(&c, &ev, refusal);
        c.model = Some(fitted);
        c.fit = Some(outcome);
        c
    }

    fn explain(&self, c: &Candidate, ev: &Evidence, refusal: Option<String>) -> String {
        let mag = c
            .magnitude
            .as_ref()
            .map(|m| m.display())
            .unwrap_or_default();
        match refusal {
            None => {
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
                    "{}: significant, explains {:.1} % of the residual ({:.1} % on held-out blocks; force MAE {:.3} → {:.3} N), {mag}; evidence from {where_}",
                    c.effect,
                    100.0 * ev.explained_fraction,
                    100.0 * ev.held_out_fraction,
                    self.mae(),
                    c.mae_force_after
                )
            }
            Some(reason) => format!(
                "{}: not significant (explains {:.2} % of the residual; {reason}), {mag}",
                c.effect,
                100.0 * ev.explained_fraction
            ),
        }
    }

    /// Each candidate scored alone, in parallel (each fit parallelises its
    /// Jacobian too); `worth` says which screened shares earn a full refit.
    fn score_each(
        &self,
        candidates: &[EffectId],
        worth: impl Fn(f64) -> bool + Sync,
    ) -> Vec<Result<Candidate>> {
        parallel::map(candidates, "diagnosing", |e| {
            self.score(std::slice::from_ref(e), None, &worth)
        })
    }

    /// Every switched-off effect scored, in parallel (each fit parallelises
    /// its Jacobian too), the significant first, then by what they explain.
    pub fn rank(&self, candidates: &[EffectId]) -> Result<Vec<Candidate>> {
        // Screened first, so that only the promising are refitted in full.
        let worth = |share: f64| share >= WORTH_A_REFIT;
        let mut ranking = self
            .score_each(candidates, worth)
            .into_iter()
            .collect::<Result<Vec<_>>>()?;
        // Ranked by the share explained on held-out blocks: between look-alikes
        // (a force gain against the pedal's hysteresis) the in-sample share
        // favours the more flexible one, the held-out share the one that predicts.
        // A candidate whose main magnitude is not told explains through its
        // other parameters only (an accumulator of stiffness 0 ± 2 N/m is a
        // constant force, as a load cell's offset is): it must beat a told one
        // by CHEAPER_BY to rank above it.
        let claim =
            |c: &Candidate| c.held_out_fraction - if c.magnitude_told { 0.0 } else { CHEAPER_BY };
        ranking.sort_by(|a, b| {
            b.significant
                .cmp(&a.significant)
                .then(claim(b).total_cmp(&claim(a)))
                .then(b.explained_fraction.total_cmp(&a.explained_fraction))
        });
        Ok(ranking)
    }

    /// The best candidate that, fitted alone on this reference (the model as
    /// given), is significant and explains within [`CHEAPER_BY`] of what
    /// refitting every present parameter explains (`refit_share`).
    pub fn cheapest(&self, candidates: &[EffectId], refit_share: f64) -> Result<Option<Candidate>> {
        let competes = |share: f64| share >= refit_share - CHEAPER_BY;
        let results = self.score_each(candidates, competes);
        let mut best: Option<Candidate> = None;
        for c in results {
            let c = c?;
            if c.significant
                && competes(c.explained_fraction)
                && best
                    .as_ref()
                    .is_none_or(|b| c.explained_fraction > b.explained_fraction)
            {
                best = Some(c);
            }
        }
        Ok(best)
    }

    /// Each significant candidate after the first scored again against the
    /// first one switched on: look-alikes (a force gain mimics the pedal's
    /// hysteresis while pressing; a current offset part of a missing coil lag)
    /// are findings only if they explain more than the best one already does.
    pub fn given_the_best(&self, best: &Candidate, rest: &mut [Candidate]) -> Result<()> {
        if !best.significant || !rest.iter().any(|c| c.significant) {
            return Ok(());
        }
        let (Some(model), Some(outcome)) = (&best.model, &best.fit) else {
            return Ok(());
        };
        let cmp = super::diagnose::comparison(
            model.as_ref(),
            self.data,
            outcome.prediction.clone(),
            self.options.drive,
            0.0,
        )?;
        let reference = Reference {
            given: model.as_ref(),
            model: model.as_ref(),
            outcome,
            at_noise: super::adequacy::judge(model.as_ref(), self.data, &cmp).gate(),
            ..*self
        };
        let significant: Vec<&mut Candidate> = rest.iter_mut().filter(|c| c.significant).collect();
        let effects: Vec<&[EffectId]> = significant.iter().map(|c| c.effects.as_slice()).collect();
        let again = parallel::map(&effects, "diagnosing", |e| {
            reference.score(e, None, |_| true)
        });
        for (c, again) in significant.into_iter().zip(again) {
            let again = again?;
            if !again.significant {
                c.significant = false;
                c.explanation = format!(
                    "{}; but not significant once {} is in: {}",
                    c.explanation, best.effect, again.explanation
                );
            }
        }
        Ok(())
    }

    /// Non-additive effects: when no single one is significant, pairs of the
    /// best three that explain significantly more together than alone.
    pub fn pairs(&self, ranking: &[Candidate]) -> Result<Vec<PairFinding>> {
        let mut pairs = Vec::new();
        if ranking.iter().any(|c| c.significant) {
            return Ok(pairs);
        }
        let top: Vec<&Candidate> = ranking
            .iter()
            .filter(|c| c.identifiable && c.columns.is_some())
            .take(3)
            .collect();
        for a in 0..top.len() {
            for b in a + 1..top.len() {
                let single = top[a].explained_fraction + top[b].explained_fraction;
                let ids = [top[a].effects[0], top[b].effects[0]];
                let columns = stacked(&top[a].columns, &top[b].columns);
                let worth = |share: f64| share >= MIN_SHARE && share > 1.5 * single;
                let c = self.score(&ids, columns, worth)?;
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

#[derive(Clone, Debug, Serialize)]
pub struct PairFinding {
    pub effects: [String; 2],
    #[serde(skip)]
    pub ids: [EffectId; 2],
    pub explained_fraction: f64,
    pub significant: bool,
}

/// Is refitting the present parameters itself a finding (a wrong magnitude)?
/// Judged like a candidate: the model as given against its refit.
#[derive(Clone, Debug, Serialize)]
pub struct RefitFinding {
    pub significant: bool,
    #[serde(flatten)]
    pub evidence: Evidence,
    /// The parameters that moved beyond their uncertainty: `name from → to`.
    pub moved: Vec<Moved>,
    pub explanation: String,
}

impl RefitFinding {
    /// The present parameters were fitted by the round that made the model.
    pub fn already_fitted() -> Self {
        Self {
            significant: false,
            evidence: Evidence::default(),
            moved: Vec::new(),
            explanation: "the parameters already in were fitted with the last change".into(),
        }
    }
}

/// A parameter a fit moved.
#[derive(Clone, Debug, Serialize)]
pub struct Moved {
    pub name: &'static str,
    pub unit: &'static str,
    pub from: f64,
    pub to: f64,
    pub std_error: f64,
}

impl Moved {
    pub fn display(&self) -> String {
        format!(
            "{} {} → {} ± {} {}",
            self.name,
            fit::significant(self.from),
            fit::significant(self.to),
            fit::significant(self.std_error),
            self.unit
        )
    }
}

/// The parameters of a fit that moved by more than two standard errors (and 0.1 %).
pub fn moved(params: &[FittedParam]) -> Vec<Moved> {
    let mut out: Vec<Moved> = params
        .iter()
        .filter(|p| {
            let d = (p.value - p.start).abs();
            d > 1e-3 * p.start.abs().max(1e-12)
                && (!p.std_error.is_finite() || d > 2.0 * p.std_error)
        })
        .map(|p| Moved {
            name: p.name,
            unit: p.unit,
            from: p.start,
            to: p.value,
            std_error: p.std_error,
        })
        .collect();
    out.sort_by(|a, b| {
        let z = |m: &Moved| (m.to - m.from).abs() / m.std_error.max(1e-300);
        z(b).total_cmp(&z(a))
    });
    out
}

/// The refit of `outcome` judged against the model as given (nothing fitted:
/// its held-out cost is its cost).
pub fn refit_finding(outcome: &FitOutcome, at_noise: Option<String>) -> RefitFinding {
    let q = outcome.params.len();
    let dof = outcome.residual_count as f64 - q as f64;
    let ev = Evidence::between(
        (outcome.cost_before, outcome.cost_before),
        (outcome.cost_after, outcome.cv_cost),
        q,
        dof,
        outcome.correlation_time,
    );
    let moved = moved(&outcome.params);
    let refusal = if q == 0 {
        Some("nothing to refit".to_string())
    } else {
        at_noise.or_else(|| ev.refusal(!moved.is_empty()))
    };
    let list = moved
        .iter()
        .map(Moved::display)
        .collect::<Vec<_>>()
        .join(", ");
    let explanation = match &refusal {
        None => format!(
            "refitting the parameters already in explains {:.1} % of the residual ({:.1} % on held-out blocks): {list}",
            100.0 * ev.explained_fraction,
            100.0 * ev.held_out_fraction
        ),
        Some(reason) => format!(
            "refitting the parameters already in is no finding (explains {:.2} %; {reason})",
            100.0 * ev.explained_fraction
        ),
    };
    RefitFinding {
        significant: refusal.is_none(),
        evidence: ev,
        moved,
        explanation,
    }
}

fn names(model: &dyn ModelUnderTest, effects: &[EffectId]) -> String {
    effects
        .iter()
        .map(|&e| model.effect_name(e))
        .collect::<Vec<_>>()
        .join("+")
}

fn kind_name(model: &dyn ModelUnderTest, effects: &[EffectId]) -> &'static str {
    if effects
        .iter()
        .all(|&e| model.effect_kind(e) == EffectKind::Sensor)
    {
        "sensor"
    } else {
        "physical"
    }
}

/// The reference's free Jacobian columns beside the candidate's: the
/// parameters in order, and the joined matrix (rows of the same residual).
fn joined(
    outcome: &FitOutcome,
    reference: Option<&Linearisation>,
    candidate: &[ParamId],
    columns: &DMatrix<f64>,
) -> (Vec<ParamId>, DMatrix<f64>) {
    let mut ids = Vec::new();
    let mut cols: Vec<DVector<f64>> = Vec::new();
    if let Some(lin) = reference.filter(|l| l.jacobian.nrows() == columns.nrows()) {
        for (k, id) in fitted_columns(outcome) {
            if !lin.held[k] && !candidate.contains(&id) {
                ids.push(id);
                cols.push(lin.jacobian.column(k).into_owned());
            }
        }
    }
    for (k, &id) in candidate.iter().enumerate() {
        ids.push(id);
        cols.push(columns.column(k).into_owned());
    }
    let m = if cols.is_empty() {
        DMatrix::zeros(columns.nrows(), 0)
    } else {
        DMatrix::from_columns(&cols)
    };
    (ids, m)
}

/// A fit's parameters with the index of their column in its linearisation.
fn fitted_columns(outcome: &FitOutcome) -> impl Iterator<Item = (usize, ParamId)> + '_ {
    (outcome.params.iter().enumerate()).filter_map(|(k, p)| p.param.map(|id| (k, id)))
}

/// Whether two models with the same effects on have the same fitted
/// parameter values, bit for bit (a fit from either is the same fit).
fn same_values(a: &dyn ModelUnderTest, b: &dyn ModelUnderTest) -> bool {
    a.fitted_parameters()
        .into_iter()
        .all(|p| a.get(p).to_bits() == b.get(p).to_bits())
}

/// The Gauss–Newton step δ minimising ‖r + J·δ‖ (minimum norm where J is singular).
fn least_squares_step(jac: &DMatrix<f64>, r: &DVector<f64>) -> DVector<f64> {
    if jac.ncols() == 0 {
        return DVector::zeros(0);
    }
    let a = fit::gram(jac);
    let g = jac.tr_mul(r);
    let tol = 1e-12 * a.diagonal().max().max(1e-300);
    a.svd(true, true)
        .solve(&(-g), tol)
        .unwrap_or_else(|_| DVector::zeros(jac.ncols()))
}

/// Two candidates' columns side by side (a pair's screening).
fn stacked(a: &Option<Columns>, b: &Option<Columns>) -> Option<Columns> {
    let (Columns(ia, ja), Columns(ib, jb)) = (a.as_ref()?, b.as_ref()?);
    if ja.nrows() != jb.nrows() {
        return None;
    }
    let ids = ia.iter().chain(ib).copied().collect();
    let cols: Vec<DVector<f64>> = ja
        .column_iter()
        .chain(jb.column_iter())
        .map(|c| c.into_owned())
        .collect();
    let m = if cols.is_empty() {
        DMatrix::zeros(ja.nrows(), 0)
    } else {
        DMatrix::from_columns(&cols)
    };
    Some(Columns(ids, m))
}
