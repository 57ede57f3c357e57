//! The calibrate loop on any [`ModelUnderTest`]: compare → diagnose → add the
//! top significant effect, physical or `sensor.*` (fitted jointly with
//! everything already in) → repeat, until nothing significant is left.
//!
//! A wrong magnitude is a round of its own: when no addition is significant
//! but refitting the effects already on is (docs/model.md §14), the refit is
//! taken as a round (`refit`) naming the parameters that moved. An addition
//! refits everything jointly, so it needs no refit round before it.

use serde::Serialize;

use super::adequacy::{self, Adequacy};
use super::data::Measurement;
use super::diagnose::{
    Candidate, Diagnosis, Options, Validation, compare, diagnose, diagnose_from, refit,
};
use super::error::Result;
use super::fit::{FitOutcome, FittedParam};
use super::model::{EffectId, ModelUnderTest};
use super::score::{self, Moved};
use super::warnings::Warning;

/// What a round did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Action {
    /// Round 0: the model as given (its core fitted, for a rig that has one).
    Start,
    /// The parameters already in refitted: a magnitude was wrong.
    Refit,
    /// An effect (or a pair, or a sensor fault) switched on and fitted with the rest.
    Add,
}

/// One round of the calibrate loop.
#[derive(Clone, Debug, Serialize)]
pub struct Round {
    pub round: usize,
    pub action: Action,
    /// The effect added this round (`None` for the start and a refit).
    pub added: Option<String>,
    pub why: String,
    pub mae_force: f64,
    pub rmse_force: f64,
    pub validation_mae_force: Option<f64>,
    pub validation_rmse_force: Option<f64>,
    pub parameters: Vec<FittedParam>,
    /// The parameters this round moved beyond their uncertainty.
    pub moved: Vec<Moved>,
    /// The effects added this round.
    #[serde(skip)]
    pub effects: Vec<EffectId>,
    /// The model after this round.
    #[serde(skip)]
    pub model: Box<dyn ModelUnderTest>,
}

impl Round {
    /// What the round did, in a table cell or a chart label.
    pub fn label(&self) -> String {
        match (self.action, &self.added) {
            (Action::Add, Some(a)) => format!("+ {a}"),
            (Action::Refit, _) => match self.moved.first() {
                Some(m) => format!("refit {}", short(m.name)),
                None => "refit".into(),
            },
            _ => "start".into(),
        }
    }
}

/// The last segment of a parameter path: `stiffness` of `plant.spring.stiffness`.
fn short(name: &str) -> String {
    let parts: Vec<&str> = name.rsplitn(3, '.').collect();
    match parts.as_slice() {
        [last, group, ..] => format!("{group}.{last}"),
        _ => name.to_string(),
    }
}

#[derive(Debug)]
pub struct Calibration {
    pub rounds: Vec<Round>,
    /// The effects switched on (physical or `sensor.*`), in order; never a refit.
    pub added: Vec<String>,
    pub model: Box<dyn ModelUnderTest>,
    pub final_diagnosis: Diagnosis,
    /// The verdict on the final model's residual on the fitted data.
    pub adequacy: Adequacy,
    /// The final fit's parameter warnings.
    pub warnings: Vec<Warning>,
}

/// What a round adds: effects, the fitted model, its fit, why.
struct Pick {
    effects: Vec<EffectId>,
    model: Box<dyn ModelUnderTest>,
    fit: FitOutcome,
    why: String,
    /// Only the effect's own parameters were fitted: the next diagnosis refits the rest.
    alone: bool,
}

impl Pick {
    /// A fitted candidate as what a round adds (fitted jointly with the rest).
    fn top(c: &Candidate) -> Option<Self> {
        let (Some(model), Some(fit)) = (&c.model, &c.fit) else {
            return None;
        };
        Some(Self {
            effects: c.effects.clone(),
            model: model.clone(),
            fit: fit.clone(),
            why: c.explanation.clone(),
            alone: false,
        })
    }
}

/// What every round of one calibration shares.
struct Loop<'a> {
    data: &'a Measurement,
    validation: Option<&'a Validation>,
    options: &'a Options,
    progress: Option<&'a (dyn Fn() + Sync)>,
}

impl Loop<'_> {
    /// Round 0: the model as given, its core parameters fitted if the rig has
    /// any (the simplest model a user writes first, such as Bingham's, fitted).
    fn start(&self, model: &dyn ModelUnderTest) -> Result<(Round, Option<FitOutcome>)> {
        if model.base_parameters().is_empty() {
            let why = "the model as given".to_string();
            let round = self.round(
                0,
                Action::Start,
                model.clone_box(),
                Vec::new(),
                why,
                &[],
                None,
            )?;
            return Ok((round, None));
        }
        let (fitted, outcome) = refit(model, self.data, self.options, self.progress)?;
        let why = "the model as given, its core parameters fitted".to_string();
        let round = self.round(
            0,
            Action::Start,
            fitted,
            Vec::new(),
            why,
            &outcome.params,
            None,
        )?;
        Ok((round, Some(outcome)))
    }

    /// A round's figures on the fitted and the validation data; what moved is
    /// against `before`, the previous round's model.
    #[allow(clippy::too_many_arguments)]
    fn round(
        &self,
        number: usize,
        action: Action,
        model: Box<dyn ModelUnderTest>,
        effects: Vec<EffectId>,
        why: String,
        parameters: &[FittedParam],
        before: Option<&dyn ModelUnderTest>,
    ) -> Result<Round> {
        let c = compare(model.as_ref(), self.data, self.options.drive, 0.0)?;
        let v = match self.validation {
            Some(v) => Some(v.compare(model.as_ref(), self.options.drive, 0.0)?),
            None => None,
        };
        let added = (!effects.is_empty()).then(|| {
            let names: Vec<&str> = effects.iter().map(|&e| model.effect_name(e)).collect();
            names.join("+")
        });
        Ok(Round {
            round: number,
            action,
            added,
            why,
            mae_force: c.force.mae,
            rmse_force: c.force.rmse,
            validation_mae_force: v.as_ref().map(|v| v.force.mae),
            validation_rmse_force: v.as_ref().map(|v| v.force.rmse),
            moved: score::moved(&since(parameters, before)),
            parameters: parameters.to_vec(),
            effects,
            model,
        })
    }

    /// The top significant effect, else a non-additive pair fitted together,
    /// else one that alone explains as much as a refit, else nothing.
    fn pick(&self, diagnosis: &Diagnosis) -> Result<Option<Pick>> {
        if let Some(pick) = diagnosis
            .ranking
            .iter()
            .find(|c| c.significant)
            .and_then(Pick::top)
        {
            return Ok(Some(pick));
        }
        if let Some(c) = &diagnosis.alone
            && let Some(pick) = Pick::top(c)
        {
            return Ok(Some(Pick {
                why: format!(
                    "{} (alone, the rest as given: the cheaper explanation than refitting everything)",
                    c.explanation
                ),
                alone: true,
                ..pick
            }));
        }
        let (Some(pair), Some(refit_model)) = (diagnosis.pairs.first(), &diagnosis.refit_model)
        else {
            return Ok(None);
        };
        let mut m = refit_model.clone();
        for &e in &pair.ids {
            m.set_enabled(e, true);
        }
        let (model, fit) = refit(m.as_ref(), self.data, self.options, self.progress)?;
        Ok(Some(Pick {
            effects: pair.ids.to_vec(),
            model,
            fit,
            why: format!(
                "{} together explain {:.1} % (neither alone is significant)",
                pair.effects.join(" and "),
                100.0 * pair.explained_fraction
            ),
            alone: false,
        }))
    }

    /// The diagnosis' refit as round `number`, if it is a finding.
    fn refit_round(
        &self,
        diagnosis: &Diagnosis,
        number: usize,
        present: &dyn ModelUnderTest,
    ) -> Result<Option<Round>> {
        let (Some(model), Some(fit)) = (&diagnosis.refit_model, &diagnosis.refit_fit) else {
            return Ok(None);
        };
        if !diagnosis.refit_finding.significant {
            return Ok(None);
        }
        let why = diagnosis.refit_finding.explanation.clone();
        let round = self.round(
            number,
            Action::Refit,
            model.clone(),
            Vec::new(),
            why,
            &fit.params,
            Some(present),
        )?;
        Ok(Some(round))
    }

    /// The picked model refitted (full iteration cap) from the start's values,
    /// kept if better: earlier rounds may have bent parameters to mimic the
    /// effect still missing then.
    fn polish(&self, pick: Pick, start: &dyn ModelUnderTest) -> Result<Pick> {
        let mut restart = pick.model.clone();
        for p in restart.fitted_parameters() {
            let info = restart.param(p);
            restart.set(p, start.get(p).clamp(info.lower, info.upper));
        }
        let (model, fit) = refit(restart.as_ref(), self.data, self.options, self.progress)?;
        Ok(if fit.cost_after < pick.fit.cost_after {
            Pick { model, fit, ..pick }
        } else {
            pick
        })
    }
}

/// Compare → diagnose → add the top significant effect (fitted jointly), or
/// refit when only the magnitudes are off → repeat, at most `max_rounds`
/// rounds; `validation` is only compared with, never fitted.
pub fn calibrate(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    validation: Option<&Validation>,
    options: &Options,
    max_rounds: usize,
    progress: Option<&(dyn Fn() + Sync)>,
    mut on_round: impl FnMut(&Round),
) -> Result<Calibration> {
    let work = Loop {
        data,
        validation,
        options,
        progress,
    };
    let (first, first_fit) = work.start(model)?;
    on_round(&first);
    let start = first.model.clone();
    // The fit that produced the present model (None for the model as given).
    let mut present_fit = first_fit.map(|f| (first.model.clone(), f));
    let mut rounds = vec![first];
    let mut added = Vec::new();
    loop {
        let present = rounds[rounds.len() - 1].model.clone();
        // The best candidate is what this round adds: it is polished while
        // the look-alikes are scored again given it.
        let (diagnosis, polished) = diagnose_from(
            present.as_ref(),
            present_fit.take(),
            data,
            options,
            progress,
            |best| {
                Pick::top(best)
                    .map(|p| work.polish(p, start.as_ref()))
                    .transpose()
            },
        )?;
        let Some(pick) = work.pick(&diagnosis)? else {
            // Nothing to add: a significant refit is the last round (the ranking was against it).
            if rounds.len() <= max_rounds
                && let Some(round) = work.refit_round(&diagnosis, rounds.len(), present.as_ref())?
            {
                on_round(&round);
                rounds.push(round);
            }
            return finish(rounds, added, diagnosis, &work);
        };
        let polished = polished.flatten().filter(|p| p.effects == pick.effects);
        let pick = if pick.alone {
            pick
        } else if let Some(polished) = polished {
            polished
        } else {
            work.polish(pick, start.as_ref())?
        };
        added.extend(
            pick.effects
                .iter()
                .map(|&e| pick.model.effect_name(e).to_string()),
        );
        present_fit = (!pick.alone).then(|| (pick.model.clone(), pick.fit.clone()));
        let round = work.round(
            rounds.len(),
            Action::Add,
            pick.model,
            pick.effects,
            pick.why,
            &pick.fit.params,
            Some(present.as_ref()),
        )?;
        on_round(&round);
        rounds.push(round);
        if rounds.len() > max_rounds {
            let last = &rounds[rounds.len() - 1];
            let diagnosis = diagnose(last.model.as_ref(), data, options, progress)?;
            return finish(rounds, added, diagnosis, &work);
        }
    }
}

/// The fitted parameters with `start` set to their value in `before` (an
/// effect `before` lacked keeps the fit's start, its default).
fn since(parameters: &[FittedParam], before: Option<&dyn ModelUnderTest>) -> Vec<FittedParam> {
    parameters
        .iter()
        .map(|p| {
            let mut p = p.clone();
            if let (Some(m), Some(id)) = (before, p.param) {
                let had = m.param(id).effect.is_none_or(|e| m.is_enabled(e));
                if had {
                    p.start = m.get(id);
                }
            }
            p
        })
        .collect()
}

fn finish(
    rounds: Vec<Round>,
    added: Vec<String>,
    final_diagnosis: Diagnosis,
    work: &Loop,
) -> Result<Calibration> {
    let last = &rounds[rounds.len() - 1];
    let cmp = compare(last.model.as_ref(), work.data, work.options.drive, 0.0)?;
    let adequacy = adequacy::judge(last.model.as_ref(), work.data, &cmp);
    // The fit that made the final model is the final diagnosis' reference;
    // a model as given, unfitted, has no fitted values to warn about.
    let warnings = if last.parameters.is_empty() {
        Vec::new()
    } else {
        final_diagnosis.warnings.clone()
    };
    Ok(Calibration {
        model: last.model.clone(),
        rounds,
        added,
        final_diagnosis,
        adequacy,
        warnings,
    })
}
