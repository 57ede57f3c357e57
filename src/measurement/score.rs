//! Scoring a change to the model against a reference: a candidate effect
//! (physical or `sensor_*`) switched on, or a parameter already in refitted.
//!
//! The reference is the model whose *free* parameters (those earlier rounds
//! claimed, and a rig's core) are fitted to the record; every other
//! parameter keeps its given value. A change adds parameters to the free
//! ones and is scored by refitting all of them jointly (docs/model.md §9: a
//! signature regressed alone misses collinear effects) against the
//! reference, by the one rule of [`super::select`]. On top of it:
//! - its own magnitudes stand more than two standard errors from "no change";
//! - its main magnitude lies inside what such a rig plausibly has;
//! - a sensor fault shows the evidence only a sensor fault leaves ([`super::specific`]).
//!
//! Before any fit the record must be able to tell: the change is moved over
//! its plausible range and must change the prediction beyond the noise. A
//! one-step Gauss–Newton estimate of the joint refit (the reference's
//! Jacobian beside the candidate's columns) screens the candidates; only
//! those that may explain a share worth having are refitted in full.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::data::Measurement;
use super::error::Result;
use super::fit::{self, FitOutcome, FittedParam, Linearisation, Options, Problem, Weights};
use super::model::{
    Drive, EffectKind, ModelUnderTest, ParamId, Prediction, Reading, RegimeFamily, SensorShape,
    Transform,
};
use super::parallel;
use super::regimes::ErrorStats;
use super::select::{Evidence, Fitted, Setting};
use super::specific;

/// The least share of the cost the one-step estimate must promise for a
/// candidate to be refitted in full.
const WORTH_A_REFIT: f64 = 0.0025;

/// How much more of the held-out cost a change with an untold main
/// magnitude must remove to rank above one whose magnitude is told.
const LOOK_ALIKE: f64 = 0.02;

/// Iteration cap of a candidate's joint refit while screening: with the
/// active-set LM a fit that matters converges in a handful; calibrate polishes
/// the chosen one with the full cap.
const SCREEN_ITERATIONS: usize = 10;

/// Points of the coarse grid a change's main parameter is tried at before its fit.
const GRID_POINTS: usize = 6;

pub use super::select::chi2_threshold;

mod ranking;
use ranking::change_params;
pub use ranking::{Candidate, Change, PairFinding};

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
pub fn regime_shares(
    families: &[RegimeFamily],
    before: &[f64],
    after: &[f64],
) -> Vec<(String, f64)> {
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

/// The fitted model every candidate is scored against.
pub struct Reference<'a> {
    pub model: &'a dyn ModelUnderTest,
    /// Its free parameters (fitted; the others keep their given values).
    pub free: &'a [ParamId],
    pub outcome: &'a FitOutcome,
    pub data: &'a Measurement,
    /// The record's regimes and rests (they depend on the record alone: computed once).
    pub families: &'a [RegimeFamily],
    pub rest: &'a [bool],
    pub options: &'a Options,
    pub weights: Weights,
    pub progress: Option<&'a (dyn Fn() + Sync)>,
}

/// What the one-step screening found for a candidate.
struct Screen {
    /// The joint refit's fallback start: the one-step point, if it improves.
    step: Option<Box<dyn ModelUnderTest>>,
    /// Share of the cost the one-step point really removes (a lower bound of the refit's).
    actual: f64,
    /// Share the linearisation predicts.
    predicted: f64,
    columns: Columns,
}

impl Reference<'_> {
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

    /// Every change the reference can take: each switched-off effect, each
    /// parameter in but not yet free.
    pub fn changes(&self) -> Vec<Change> {
        let mut out: Vec<Change> = self
            .model
            .disabled()
            .into_iter()
            .map(|e| Change::Effects(vec![e]))
            .collect();
        out.extend(
            self.model
                .fitted_parameters()
                .into_iter()
                .filter(|p| !self.free.contains(p))
                .map(Change::Refit),
        );
        out
    }

    /// The figures the selection rule compares for a fit.
    fn fitted(&self, outcome: &FitOutcome) -> Fitted {
        let channels = self.model.channels();
        let force = ErrorStats::of_used(&outcome.force_residual, self.data);
        let current_mse = match (
            &outcome.prediction.current,
            self.data.channel(channels.command),
        ) {
            (Some(m), Some(y)) => {
                let r: Vec<f64> = m.iter().zip(y).map(|(a, b)| a - b).collect();
                Some(ErrorStats::of_used(&r, self.data).rmse.powi(2))
            }
            _ => None,
        };
        Fitted {
            cost: outcome.cost_after,
            blocks: outcome.block_costs.clone(),
            held_out: outcome.cv_cost,
            force_mse: force.rmse.powi(2),
            current_mse,
        }
    }

    /// How far a prediction is from the reference's, N (force) and A (current).
    fn change_of(&self, p: &Prediction) -> (f64, f64) {
        let largest = |a: &[f64], b: &[f64]| {
            (a.iter().zip(b).enumerate())
                .filter(|(k, _)| self.data.used(*k))
                .map(|(_, (x, y))| (x - y).abs())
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

    /// Could the record tell the change? On at its values (`on`, its
    /// prediction), then each of its parameters at the ends of its plausible
    /// range: the largest force change and whether anything stood out of the noise.
    fn detectable(
        &self,
        with: &dyn ModelUnderTest,
        on: &Prediction,
        params: &[ParamId],
    ) -> Result<(f64, bool)> {
        let mut largest = self.change_of(on);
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
                let c = self.change_of(&moved.simulate(self.data, self.options.drive)?);
                largest = (largest.0.max(c.0), largest.1.max(c.1));
                if self.told(c) {
                    return Ok((largest.0, true));
                }
            }
        }
        Ok((largest.0, false))
    }

    fn name_of(&self, change: &Change) -> (String, &'static str) {
        match change {
            Change::Effects(effects) => {
                let name = effects
                    .iter()
                    .map(|&e| self.model.effect_name(e))
                    .collect::<Vec<_>>()
                    .join("+");
                let sensor = effects
                    .iter()
                    .all(|&e| self.model.effect_kind(e) == EffectKind::Sensor);
                (name, if sensor { "sensor" } else { "physical" })
            }
            Change::Refit(p) => (self.model.param(*p).name.to_string(), "refit"),
        }
    }

    fn blank(&self, change: &Change, q: usize) -> Candidate {
        let (effect, kind) = self.name_of(change);
        Candidate {
            effect,
            change: change.clone(),
            kind,
            evidence: Evidence {
                chi2_threshold: chi2_threshold(q),
                ..Evidence::default()
            },
            significant: false,
            alike: Vec::new(),
            identifiable: true,
            screened: false,
            magnitude: None,
            magnitude_told: false,
            parameters: Vec::new(),
            mae_force_after: ErrorStats::of_used(&self.outcome.force_residual, self.data).mae,
            regimes: Vec::new(),
            explanation: String::new(),
            warnings: Vec::new(),
            model: None,
            fit: None,
            columns: None,
        }
    }

    /// The verdict on a change the record does not excite over its plausible range.
    fn cannot_tell(&self, change: &Change, params: &[ParamId], visible: f64) -> Candidate {
        let mut c = self.blank(change, params.len());
        let ranges: Vec<String> = params
            .iter()
            .map(|&p| {
                let i = self.model.param(p);
                format!(
                    "{} over {}..{} {}",
                    i.name,
                    crate::params::significant(i.plausible.0),
                    crate::params::significant(i.plausible.1),
                    i.unit
                )
            })
            .collect();
        let what = match change {
            Change::Effects(_) if ranges.is_empty() => "switching it on".to_string(),
            Change::Effects(_) => format!("switching it on and moving {}", ranges.join(", ")),
            Change::Refit(_) => format!("moving {}", ranges.join(", ")),
        };
        c.identifiable = false;
        c.explanation = format!(
            "{}: the data cannot tell: {what} changes the force by at most {visible:.3} N (noise {:.3} N); this record does not excite it",
            c.effect, self.weights.force_sigma
        );
        c
    }

    /// One Gauss–Newton step of the joint refit from the reference with the
    /// change: the reference's Jacobian (free parameters) beside the change's columns.
    fn screen(
        &self,
        with: &dyn ModelUnderTest,
        on: &Prediction,
        params: &[ParamId],
        known: Option<Columns>,
    ) -> Result<Screen> {
        let (ids, lin) = match known {
            Some(Columns(ids, columns)) => {
                let r = fit::weighted_residual(self.data, on, 0.0, &self.weights, &with.channels());
                let held = vec![false; ids.len()];
                let lin = Linearisation {
                    residual: r,
                    jacobian: columns,
                    held,
                };
                (ids, lin)
            }
            None => {
                let problem = self.problem(params.to_vec(), 1);
                let (_, lin) = fit::linearise(with, &problem, Some(on.clone()), self.progress)?;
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
        Ok(Screen {
            step: (c_step < c_on.min(c0)).then_some(stepped),
            actual: share(c_step.min(c_on)),
            predicted: share(predicted_cost),
            columns: Columns(ids, lin.jacobian),
        })
    }

    /// The best start of a change's fit on a coarse grid of its main
    /// parameter over the plausible range, if it beats the given start by
    /// more than chance: Levenberg–Marquardt is local, and some costs are
    /// not convex in one parameter (an encoder offset, read through the
    /// encoder's counts, is flat at the scale of a finite difference).
    fn grid_start(
        &self,
        with: &dyn ModelUnderTest,
        on: &Prediction,
        params: &[ParamId],
    ) -> Result<Option<(Box<dyn ModelUnderTest>, Prediction)>> {
        let Some(&main) = params.first() else {
            return Ok(None);
        };
        let info = with.param(main);
        let (a, b) = (
            info.plausible.0.max(info.lower),
            info.plausible.1.min(info.upper),
        );
        if !(a.is_finite() && b.is_finite() && a < b) {
            return Ok(None);
        }
        let log = info.transform == Transform::Log && a > 0.0;
        let points: Vec<f64> = (0..GRID_POINTS)
            .map(|k| {
                let u = (k as f64 + 0.5) / GRID_POINTS as f64;
                if log {
                    a * (b / a).powf(u)
                } else {
                    a + u * (b - a)
                }
            })
            .collect();
        let channels = with.channels();
        let cost = |p: &Prediction| {
            fit::weighted_cost(&fit::weighted_residual(
                self.data,
                p,
                0.0,
                &self.weights,
                &channels,
            ))
        };
        let tried = parallel::map(&points, "a grid start", |&v| {
            let mut moved = with.clone_box();
            moved.set(main, v);
            let p = moved.simulate(self.data, self.options.drive)?;
            Ok((cost(&p), moved, p))
        });
        let best = (tried.into_iter().filter_map(|t| t.ok()))
            .filter(|(c, _, _)| c.is_finite())
            .min_by(|x, y| x.0.total_cmp(&y.0));
        // Better than the start by the χ² threshold of one parameter, in the
        // residual's correlated units: a start, not a finding.
        let margin = 0.5 * chi2_threshold(1) * self.outcome.correlation_time.max(1.0);
        Ok(best
            .filter(|(c, _, _)| *c < cost(on) - margin)
            .map(|(_, m, p)| (m, p)))
    }

    /// The reference with the change made (effects switched on at their values).
    fn with(&self, change: &Change) -> Box<dyn ModelUnderTest> {
        let mut with = self.model.clone_box();
        if let Change::Effects(effects) = change {
            for &e in effects {
                with.set_enabled(e, true);
            }
        }
        with
    }

    /// Scores one change against the reference. `columns`: known Jacobian
    /// columns of its parameters (pairs, refits); `full`: which screened
    /// shares earn a full refit.
    fn score(
        &self,
        change: &Change,
        columns: Option<Columns>,
        full: impl Fn(f64) -> bool,
    ) -> Result<Candidate> {
        let with = self.with(change);
        let params = change_params(self.model, change);
        // A refit, or a sensor fault switched on (it reads true until fitted),
        // predicts what the reference predicts.
        let unchanged = match change {
            Change::Refit(_) => true,
            Change::Effects(effects) => effects
                .iter()
                .all(|&e| with.effect_kind(e) == EffectKind::Sensor && !self.model.is_enabled(e)),
        };
        let on = if unchanged {
            self.outcome.prediction.clone()
        } else {
            with.simulate(self.data, self.options.drive)?
        };
        let (visible, told) = self.detectable(with.as_ref(), &on, &params)?;
        if !told {
            return Ok(self.cannot_tell(change, &params, visible));
        }
        // A start the grid moved is no longer where the known columns were taken.
        let (with, on, columns, unchanged) = match self.grid_start(with.as_ref(), &on, &params)? {
            Some((moved, p)) => (moved, p, None, false),
            None => (with, on, columns, unchanged),
        };
        let screen = self.screen(with.as_ref(), &on, &params, columns.clone())?;
        if !full(screen.predicted.max(screen.actual)) {
            return Ok(self.screened_out(change, &params, screen));
        }
        // A pair's columns were taken where its members were on alone, not here.
        let known =
            (columns.is_none() || unchanged).then(|| self.known_at(on, &screen.columns, unchanged));
        let (mut fitted, mut outcome) = self.joint_fit(with.as_ref(), &params, known)?;
        if let Some(step) = screen
            .step
            .as_ref()
            .filter(|_| outcome.cost_after > 0.999 * self.cost())
        {
            let (f2, o2) = self.joint_fit(step.as_ref(), &params, None)?;
            if o2.cost_after < outcome.cost_after {
                (fitted, outcome) = (f2, o2);
            }
        }
        let mut c = self.judged(change, &params, fitted, outcome);
        c.columns = Some(screen.columns);
        Ok(c)
    }

    /// What the joint refit knows at its start, the reference with the
    /// change: the prediction there and the change's columns; when the
    /// change predicts what the reference does, the free parameters' columns too.
    fn known_at(&self, on: Prediction, columns: &Columns, unchanged: bool) -> fit::Known {
        let Columns(ids, jac) = columns;
        let mut known: Vec<(ParamId, DVector<f64>)> = ids
            .iter()
            .enumerate()
            .map(|(k, &id)| (id, jac.column(k).into_owned()))
            .collect();
        if let Some(lin) = self.outcome.linearisation.as_deref().filter(|_| unchanged) {
            for (k, id) in fitted_columns(self.outcome).filter(|(_, id)| !ids.contains(id)) {
                known.push((id, lin.jacobian.column(k).into_owned()));
            }
        }
        fit::Known {
            prediction: on,
            columns: known,
        }
    }

    /// The joint refit: the free parameters and the change's, the change's first.
    fn joint_fit(
        &self,
        start: &dyn ModelUnderTest,
        candidate: &[ParamId],
        known: Option<fit::Known>,
    ) -> Result<(Box<dyn ModelUnderTest>, FitOutcome)> {
        let mut params = candidate.to_vec();
        params.extend(self.free.iter().filter(|p| !candidate.contains(p)));
        let iterations = self.options.max_iterations.min(SCREEN_ITERATIONS);
        fit::fit_from(
            start,
            &self.problem(params, iterations),
            known,
            self.progress,
        )
    }

    /// A change the one-step estimate already rules out.
    fn screened_out(&self, change: &Change, params: &[ParamId], s: Screen) -> Candidate {
        let mut c = self.blank(change, params.len());
        c.screened = true;
        c.evidence.explained_fraction = s.actual.max(0.0);
        c.evidence.held_out_fraction = c.evidence.explained_fraction;
        c.columns = Some(s.columns);
        c.explanation = format!(
            "{}: not significant (a one-step joint refit explains {:.2} % of the residual, at most {:.2} % predicted: not worth a full refit)",
            c.effect,
            100.0 * s.actual.max(0.0),
            100.0 * s.predicted.max(0.0),
        );
        c
    }

    /// The value of a change's parameter that means "no change": 0 for a
    /// physical magnitude, the reference's own for a refit or a sensor
    /// fault (it then reads true).
    fn null(&self, change: &Change, p: ParamId) -> f64 {
        match change {
            Change::Effects(e)
                if e.iter()
                    .all(|&e| self.model.effect_kind(e) == EffectKind::Physical) =>
            {
                0.0
            }
            _ => self.model.get(p),
        }
    }

    /// The full refit's statistics, the checks beyond them, and the one line that says why.
    fn judged(
        &self,
        change: &Change,
        params: &[ParamId],
        fitted: Box<dyn ModelUnderTest>,
        outcome: FitOutcome,
    ) -> Candidate {
        let q = params.len();
        let setting = Setting {
            added: q,
            rows: outcome.residual_count,
            fitted: self.free.len() + q,
            correlation_time: outcome.correlation_time.max(self.outcome.correlation_time),
            force: self.weights.floors().0,
            current: self.weights.floors().1,
        };
        let ev = Evidence::between(&self.fitted(self.outcome), &self.fitted(&outcome), &setting);
        let mut c = self.blank(change, q);
        let own: Vec<&FittedParam> = (outcome.params.iter())
            .filter(|p| p.param.is_some_and(|id| params.contains(&id)))
            .collect();
        c.magnitude = own.first().map(|p| (*p).clone());
        c.regimes = regime_shares(
            self.families,
            &self.outcome.force_residual,
            &outcome.force_residual,
        );
        c.evidence = ev;
        c.mae_force_after = ErrorStats::of_used(&outcome.force_residual, self.data).mae;
        c.parameters = outcome.params.clone();
        c.warnings = outcome.warnings.clone();
        let stands_out = |p: &FittedParam| {
            let null = p.param.map_or(0.0, |id| self.null(change, id));
            p.std_error.is_finite() && (p.value - null).abs() > 2.0 * p.std_error
        };
        let clear = own.iter().any(|p| stands_out(p));
        c.magnitude_told = own.first().is_some_and(|p| stands_out(p));
        let refusal = ev
            .refusal()
            .or_else(|| {
                (!clear).then(|| {
                    "its fitted magnitudes are within 2 standard errors of no change".to_string()
                })
            })
            .or_else(|| self.implausible(fitted.as_ref(), c.magnitude.as_ref()))
            .or_else(|| self.unspecific(change, fitted.as_ref(), &outcome).err())
            .or_else(|| self.uneven(&outcome).err());
        c.significant = refusal.is_none();
        c.explanation = self.explain(&c, refusal);
        c.model = Some(fitted);
        c.fit = Some(outcome);
        c
    }

    /// A main magnitude outside what such a rig has stands in for something the model lacks.
    fn implausible(&self, fitted: &dyn ModelUnderTest, m: Option<&FittedParam>) -> Option<String> {
        let m = m?;
        let info = fitted.param(m.param?);
        info.implausible(m.value).then(|| {
            format!(
                "{} is outside the plausible {}..{} {}: it stands in for something else",
                m.display(),
                crate::params::significant(info.plausible.0),
                crate::params::significant(info.plausible.1),
                info.unit
            )
        })
    }

    /// Whether the record wants the change's effect on the force alike in
    /// every regime ([`specific::consistent_across_regimes`]).
    fn uneven(&self, outcome: &FitOutcome) -> std::result::Result<(), String> {
        let misfit: Vec<f64> = self.outcome.force_residual.iter().map(|r| -r).collect();
        let change: Vec<f64> = (outcome.prediction.force.iter())
            .zip(&self.outcome.prediction.force)
            .map(|(a, b)| a - b)
            .collect();
        specific::consistent_across_regimes(
            &misfit,
            &change,
            &|k| self.data.used(k),
            self.weights.force_sigma,
            self.outcome.correlation_time,
            self.families,
        )
    }

    /// Whether a sensor fault shows what only such a fault leaves (Ok for other changes).
    fn unspecific(
        &self,
        change: &Change,
        fitted: &dyn ModelUnderTest,
        outcome: &FitOutcome,
    ) -> std::result::Result<(), String> {
        let Change::Effects(effects) = change else {
            return Ok(());
        };
        let channels = self.model.channels();
        let used = |k: usize| self.data.used(k);
        // A rig without a state of known outputs (a damper on a test
        // machine) cannot show an offset's evidence; its offsets compete on
        // the rule alone (and, ranked, against the look-alikes with untold magnitudes).
        let has_rest = !self.rest.is_empty();
        for &e in effects {
            let Some(shape) = self.model.effects()[e.0].shape else {
                continue;
            };
            let reference = &self.outcome.prediction;
            let candidate = &outcome.prediction;
            let measured = |r: Reading| self.data.channel(r.channel(&channels)).unwrap_or(&[]);
            let main = self.model.effect_parameters(e).first().copied();
            let value = |p: Option<ParamId>| p.map_or(0.0, |p| fitted.get(p) - self.model.get(p));
            match shape {
                SensorShape::Offset(_) if !has_rest => {}
                SensorShape::Offset(Reading::Force) => specific::offset_at_rest(
                    measured(Reading::Force),
                    &reference.force,
                    &candidate.force,
                    self.rest,
                    &used,
                    self.weights.force_sigma,
                    "N",
                )?,
                SensorShape::Offset(Reading::Command) => {
                    // At rest the rig's controller acts on the offset reading
                    // (a negative one makes it drive a current): the closed
                    // loop predicts what the sensor reads there, open loop too.
                    let closed = |m: &dyn ModelUnderTest| -> Option<Vec<f64>> {
                        let loop_ = m.drives().contains(&Drive::ClosedLoop);
                        loop_.then(|| m.simulate(self.data, Drive::ClosedLoop).ok()?.current)?
                    };
                    let (a, b) = match (&reference.current, &candidate.current) {
                        (Some(a), Some(b)) => (Some(a.clone()), Some(b.clone())),
                        _ => (closed(self.model), closed(fitted)),
                    };
                    match (a, b) {
                        (Some(a), Some(b)) => specific::offset_at_rest(
                            measured(Reading::Command),
                            &a,
                            &b,
                            self.rest,
                            &used,
                            self.weights.current_sigma,
                            "A",
                        )?,
                        _ => specific::input_offset_at_rest(
                            measured(Reading::Command),
                            self.rest,
                            &used,
                            3.0 * self.weights.current_sigma,
                            value(main),
                            "A",
                        )?,
                    }
                }
                SensorShape::Offset(Reading::Displacement) => specific::input_offset_at_rest(
                    measured(Reading::Displacement),
                    self.rest,
                    &used,
                    1e-5,
                    value(main),
                    "m",
                )?,
                SensorShape::Gain(_) => {
                    let before = main.map_or(1.0, |p| self.model.get(p));
                    let after = main.map_or(1.0, |p| fitted.get(p));
                    specific::gain_across_levels(
                        measured(Reading::Force),
                        &reference.force,
                        &used,
                        self.weights.force_sigma,
                        self.outcome.correlation_time,
                        after / before - 1.0,
                        self.families,
                    )?
                }
            }
        }
        Ok(())
    }

    fn explain(&self, c: &Candidate, refusal: Option<String>) -> String {
        let ev = &c.evidence;
        let mag = c
            .magnitude
            .as_ref()
            .map(|m| m.display())
            .unwrap_or_default();
        match refusal {
            None => {
                let where_ = if c.regimes.is_empty() {
                    "spread over the whole record".to_string()
                } else {
                    c.regimes
                        .iter()
                        .take(3)
                        .map(|(r, s)| format!("{r} ({:.0} %)", 100.0 * s))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                format!(
                    "{}: significant, explains {:.1} % of the residual ({:.1} % on held-out blocks, {:.0} % of the misfit beyond the noise; force RMS change {:.3} N), {mag}; evidence from {where_}",
                    c.effect,
                    100.0 * ev.explained_fraction,
                    100.0 * ev.held_out_fraction,
                    100.0 * ev.excess_fraction,
                    ev.effect_size
                )
            }
            Some(reason) => format!(
                "{}: not significant (explains {:.2} % of the residual; {reason}), {mag}",
                c.effect,
                100.0 * ev.explained_fraction
            ),
        }
    }
}

/// A parameter a fit moved.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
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
            crate::params::significant(self.from),
            crate::params::significant(self.to),
            crate::params::significant(self.std_error),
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
