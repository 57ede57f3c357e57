//! The changes a diagnosis weighs, their verdicts ([`Candidate`]) and their
//! ranking: each scored in parallel, the significant ones told apart from
//! their look-alikes, scored again given the best, and pairs tried where no
//! single change is significant.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::{Columns, LOOK_ALIKE, Reference, WORTH_A_REFIT};
use crate::measurement::error::Result;
use crate::measurement::fit::{self, FitOutcome, FittedParam};
use crate::measurement::model::{EffectId, ModelUnderTest, ParamId};
use crate::measurement::parallel;
use crate::measurement::select::{self, Evidence};
use crate::measurement::warnings::Warning;

/// What a change does to the model.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Change {
    /// Effects (physical or sensor faults) switched on, their parameters freed.
    Effects(Vec<EffectId>),
    /// A parameter already in freed: its magnitude was wrong.
    Refit(ParamId),
}

/// The verdict on one change.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Candidate {
    /// The effect's name (`a+b` for a pair), or the refitted parameter's path.
    pub effect: String,
    #[serde(skip)]
    pub change: Change,
    /// `physical`, `sensor` or `refit`.
    pub kind: &'static str,
    #[serde(flatten)]
    pub evidence: Evidence,
    pub significant: bool,
    /// Significant changes whose fits this one's does not beat, or that do
    /// not beat it, by more than chance (select.rs, `advantage`): none of
    /// them is a finding.
    pub alike: Vec<String>,
    /// Whether the record can tell this change at all.
    pub identifiable: bool,
    /// Judged on the one-step estimate alone (it cannot explain a share worth a full refit).
    pub screened: bool,
    /// The change's main parameter: fitted value ± standard error.
    pub magnitude: Option<FittedParam>,
    /// Whether that magnitude stands out of "no change" (false: the change
    /// explains through its other parameters, an accumulator of stiffness 0 ± 2 N/m
    /// through its pre-charge, which is a constant force as an offset is).
    pub magnitude_told: bool,
    /// All parameters of the joint refit.
    pub parameters: Vec<FittedParam>,
    pub mae_force_after: f64,
    /// Where the improvement comes from, e.g. `phase=pressing` with its share.
    pub regimes: Vec<(String, f64)>,
    pub explanation: String,
    pub warnings: Vec<Warning>,
    #[serde(skip)]
    pub model: Option<Box<dyn ModelUnderTest>>,
    #[serde(skip)]
    pub fit: Option<FitOutcome>,
    /// The one-step linearisation: the candidate's Jacobian columns (pairs reuse them).
    #[serde(skip)]
    pub(super) columns: Option<Columns>,
}

impl Candidate {
    /// The parameters the change frees.
    pub fn params(&self, model: &dyn ModelUnderTest) -> Vec<ParamId> {
        change_params(model, &self.change)
    }

    /// The effects it switches on (none for a refit).
    pub fn effects(&self) -> &[EffectId] {
        match &self.change {
            Change::Effects(e) => e,
            Change::Refit(_) => &[],
        }
    }
}

pub(super) fn change_params(model: &dyn ModelUnderTest, change: &Change) -> Vec<ParamId> {
    match change {
        Change::Effects(effects) => effects
            .iter()
            .flat_map(|&e| model.effect_parameters(e))
            .collect(),
        Change::Refit(p) => vec![*p],
    }
}

impl Reference<'_> {
    /// The columns of every refit candidate at the reference, in one
    /// linearisation (refits predict what the reference predicts).
    fn refit_columns(&self, changes: &[Change]) -> Result<Vec<Option<Columns>>> {
        let refits: Vec<ParamId> = changes
            .iter()
            .filter_map(|c| match c {
                Change::Refit(p) => Some(*p),
                Change::Effects(_) => None,
            })
            .collect();
        if refits.is_empty() {
            return Ok(vec![None; changes.len()]);
        }
        let problem = self.problem(refits.clone(), 1);
        let prediction = self.outcome.prediction.clone();
        let (_, lin) = fit::linearise(self.model, &problem, Some(prediction), self.progress)?;
        Ok(changes
            .iter()
            .map(|c| match c {
                Change::Refit(p) => {
                    let k = refits.iter().position(|q| q == p)?;
                    let column = lin.jacobian.column(k).into_owned();
                    Some(Columns(vec![*p], DMatrix::from_columns(&[column])))
                }
                Change::Effects(_) => None,
            })
            .collect())
    }

    /// Each change scored, in parallel; `worth` says which screened shares earn a full refit.
    pub(super) fn score_each(
        &self,
        changes: &[Change],
        worth: impl Fn(f64) -> bool + Sync,
    ) -> Result<Vec<Candidate>> {
        let columns = self.refit_columns(changes)?;
        let items: Vec<(&Change, Option<Columns>)> = changes.iter().zip(columns).collect();
        parallel::map(&items, "diagnosing", |(change, columns)| {
            self.score(change, columns.clone(), &worth)
        })
        .into_iter()
        .collect()
    }

    /// Every change scored, the significant first, then by what they
    /// explain on held-out blocks (between look-alikes the in-sample share
    /// favours the more flexible one, the held-out share the one that predicts).
    pub fn rank(&self, changes: &[Change]) -> Result<Vec<Candidate>> {
        let mut ranking = self.score_each(changes, |share| share >= WORTH_A_REFIT)?;
        // A change whose main magnitude is not told explains through its
        // other parameters only: it must beat a told one by LOOK_ALIKE to rank above it.
        let claim = |c: &Candidate| {
            c.evidence.held_out_fraction - if c.magnitude_told { 0.0 } else { LOOK_ALIKE }
        };
        ranking.sort_by(|a, b| {
            b.significant
                .cmp(&a.significant)
                .then(claim(b).total_cmp(&claim(a)))
                .then(
                    b.evidence
                        .explained_fraction
                        .total_cmp(&a.evidence.explained_fraction),
                )
        });
        Ok(ranking)
    }

    /// The best change is a finding only if its fit beats every other
    /// significant change's by more than chance: between two the record
    /// cannot tell apart, claiming either is a coin toss (a force gain of
    /// 0.996 against a hysteresis weight 6 % up, on a record of another
    /// implementation of the physics). None of the significant changes is
    /// then a finding: the best ones are alike, the rest explain less.
    pub fn tell_apart(&self, ranking: &mut [Candidate]) {
        let Some((best, rest)) = ranking.split_first_mut() else {
            return;
        };
        if !best.significant {
            return;
        }
        let (Some(a), Some(fit)) = (self.residual_of(best), best.fit.as_ref()) else {
            return;
        };
        // Were the best the truth, its residual is the noise, correlated as it is.
        let tau = fit.correlation_time;
        // One whose main magnitude is not told explains through its other
        // parameters (an accumulator of stiffness 0 is a constant force):
        // it is no other explanation of what the record shows.
        let alike: Vec<(usize, f64)> = (rest.iter().enumerate())
            .filter(|(_, c)| c.significant && c.magnitude_told)
            .filter_map(|(k, c)| Some((k, select::advantage(&a, &self.residual_of(c)?, tau))))
            .filter(|(_, z)| *z < select::Z_THRESHOLD)
            .collect();
        if alike.is_empty() {
            return;
        }
        best.alike = alike.iter().map(|&(k, _)| rest[k].effect.clone()).collect();
        best.significant = false;
        let by: Vec<String> = (alike.iter())
            .map(|&(k, z)| format!("{} ({z:.1})", rest[k].effect))
            .collect();
        best.explanation = format!(
            "{}; but not told apart from {}: its fit is better by that many standard errors of the noise, not the {:.2} that would tell",
            best.explanation,
            by.join(", "),
            select::Z_THRESHOLD
        );
        for (k, c) in rest.iter_mut().enumerate().filter(|(_, c)| c.significant) {
            c.significant = false;
            if alike.iter().any(|&(j, _)| j == k) {
                c.alike = vec![best.effect.clone()];
                c.explanation =
                    format!("{}; but not told apart from {}", c.explanation, best.effect);
            } else {
                c.explanation = format!(
                    "{}; but not a finding: {} explain more, and alike",
                    c.explanation,
                    std::iter::once(best.effect.as_str())
                        .chain(best.alike.iter().map(String::as_str))
                        .collect::<Vec<_>>()
                        .join(" and ")
                );
            }
        }
    }

    /// A candidate's weighted residual, from its fit's prediction.
    fn residual_of(&self, c: &Candidate) -> Option<Vec<f64>> {
        let prediction = &c.fit.as_ref()?.prediction;
        let channels = self.model.channels();
        Some(fit::weighted_residual(
            self.data,
            prediction,
            0.0,
            &self.weights,
            &channels,
        ))
    }

    /// Each significant candidate after the first scored again with the
    /// first made: look-alikes (a force gain mimics the pedal's hysteresis
    /// while pressing) are findings only if they explain more than the best
    /// one already does.
    pub fn given_the_best(&self, best: &Candidate, rest: &mut [Candidate]) -> Result<()> {
        if !best.significant || !rest.iter().any(|c| c.significant) {
            return Ok(());
        }
        let (Some(model), Some(outcome)) = (&best.model, &best.fit) else {
            return Ok(());
        };
        let mut free = self.free.to_vec();
        free.extend(best.params(self.model));
        let reference = Reference {
            model: model.as_ref(),
            free: &free,
            outcome,
            ..*self
        };
        let significant: Vec<&mut Candidate> = rest.iter_mut().filter(|c| c.significant).collect();
        let changes: Vec<Change> = significant.iter().map(|c| c.change.clone()).collect();
        let again = reference.score_each(&changes, |_| true)?;
        for (c, again) in significant.into_iter().zip(again) {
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

    /// Non-additive effects: when no single change is significant, pairs of
    /// the best three effects that are significant together and explain half
    /// as much again as the better of the two alone (one alone may fit an
    /// implausible value standing in for the other: a spring of 0 N/m for a
    /// missing hysteresis).
    pub fn pairs(&self, ranking: &[Candidate]) -> Result<Vec<PairFinding>> {
        let mut pairs = Vec::new();
        if ranking.iter().any(|c| c.significant) {
            return Ok(pairs);
        }
        let top: Vec<&Candidate> = ranking
            .iter()
            .filter(|c| c.identifiable && c.columns.is_some() && c.effects().len() == 1)
            .take(3)
            .collect();
        for a in 0..top.len() {
            for b in a + 1..top.len() {
                let single =
                    (top[a].evidence.explained_fraction).max(top[b].evidence.explained_fraction);
                let ids = [top[a].effects()[0], top[b].effects()[0]];
                let columns = stacked(&top[a].columns, &top[b].columns);
                let worth = |share: f64| share > 1.5 * single;
                let c = self.score(&Change::Effects(ids.to_vec()), columns, worth)?;
                if c.significant && c.evidence.explained_fraction > 1.5 * single {
                    pairs.push(PairFinding {
                        effects: [top[a].effect.clone(), top[b].effect.clone()],
                        ids,
                        explained_fraction: c.evidence.explained_fraction,
                        significant: true,
                    });
                }
            }
        }
        Ok(pairs)
    }
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct PairFinding {
    pub effects: [String; 2],
    #[serde(skip)]
    pub ids: [EffectId; 2],
    pub explained_fraction: f64,
    pub significant: bool,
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
