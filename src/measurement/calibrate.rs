//! The calibrate loop on any [`ModelUnderTest`]: compare → diagnose → make
//! the top significant change → repeat, until nothing significant is left.
//!
//! A change is an effect or a sensor fault switched on (`add`) or a
//! parameter already in refitted (`refit`, a wrong magnitude): all compete by
//! the same rule (docs/model.md §14), one per round. Its parameters join the
//! free ones, which every later round refits jointly; the others keep their
//! given values, so each value a round moves is one the record asked for.

use serde::Serialize;

use super::adequacy::Adequacy;
use super::compare::{Validation, compare};
use super::data::Measurement;
use super::diagnose::{Candidate, Change, Diagnosis, diagnose_from, refit};
use super::error::Result;
use super::fit::{FitOutcome, FittedParam, Options};
use super::model::{Drive, EffectId, ModelUnderTest, ParamId};
use super::score::{self, Moved};
use super::screen;
use super::warnings::Warning;

/// What a round did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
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
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Round {
    pub round: usize,
    pub action: Action,
    /// The effect added this round (`None` for the start and a refit).
    pub added: Option<String>,
    /// The parameter a refit round freed (`None` otherwise).
    pub refitted: Option<&'static str>,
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
            (Action::Refit, _) => match self.refitted {
                Some(name) => format!("refit {}", short(name)),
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
    /// The effects switched on (physical or `sensor_*`), in order; never a refit.
    pub added: Vec<String>,
    pub model: Box<dyn ModelUnderTest>,
    pub final_diagnosis: Diagnosis,
    /// The verdict on the final model's residual on the fitted data.
    pub adequacy: Adequacy,
    /// The final fit's parameter warnings.
    pub warnings: Vec<Warning>,
}

/// What a round changes: the change, the fitted model, its fit, why.
struct Pick {
    change: Change,
    /// The parameters it frees.
    params: Vec<ParamId>,
    model: Box<dyn ModelUnderTest>,
    fit: FitOutcome,
    why: String,
}

impl Pick {
    /// A fitted candidate as what a round makes (fitted jointly with the free ones).
    fn top(c: &Candidate, present: &dyn ModelUnderTest) -> Option<Self> {
        let (Some(model), Some(fit)) = (&c.model, &c.fit) else {
            return None;
        };
        Some(Self {
            change: c.change.clone(),
            params: c.params(present),
            model: model.clone(),
            fit: fit.clone(),
            why: c.explanation.clone(),
        })
    }

    fn effects(&self) -> Vec<EffectId> {
        match &self.change {
            Change::Effects(e) => e.clone(),
            Change::Refit(_) => Vec::new(),
        }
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
    /// The pick with the controller's feedback read again with its model: a
    /// model far off (a coil lag missing) cannot tell whether the rig's
    /// controller read the recorded current (screen::feedback_from_record);
    /// the round's model can, and is refitted with it when it does.
    fn reread_feedback(&self, mut pick: Pick, free: &[ParamId]) -> Result<Pick> {
        if !self.options.reread_feedback
            || self.options.drive != Drive::ClosedLoop
            || pick.model.feedback_from_record()
        {
            return Ok(pick);
        }
        let mut retimed = pick.model.clone_box();
        let weights = self.options.weights(self.data, retimed.as_ref());
        let Some(note) = screen::feedback_from_record(retimed.as_mut(), self.data, &weights)?
        else {
            return Ok(pick);
        };
        let mut params = pick.params.clone();
        for &p in free.iter().filter(|p| !pick.params.contains(p)) {
            params.push(p);
        }
        let (model, fit) = refit(
            retimed.as_ref(),
            params,
            self.data,
            self.options,
            self.progress,
        )?;
        pick.why
            .push_str(&format!("; then, with this model, {note}: fitted again so"));
        (pick.model, pick.fit) = (model, fit);
        Ok(pick)
    }

    /// Round 0: the model as given, its core parameters fitted if the rig has
    /// any (the simplest model a user writes first, such as Bingham's, fitted).
    fn start(&self, model: &dyn ModelUnderTest) -> Result<(Round, FitOutcome)> {
        let free = model.base_parameters();
        let why = if free.is_empty() {
            "the model as given"
        } else {
            "the model as given, its core parameters fitted"
        };
        let (fitted, outcome) = refit(model, free, self.data, self.options, self.progress)?;
        let round = self.round(
            0,
            Action::Start,
            fitted,
            Vec::new(),
            why.to_string(),
            &outcome.params,
            None,
        )?;
        Ok((round, outcome))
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
            refitted: None,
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

    /// The top significant change, else a non-additive pair fitted together, else nothing.
    fn pick(
        &self,
        diagnosis: &Diagnosis,
        present: &dyn ModelUnderTest,
        free: &[ParamId],
    ) -> Result<Option<Pick>> {
        if let Some(pick) =
            (diagnosis.ranking.iter().find(|c| c.significant)).and_then(|c| Pick::top(c, present))
        {
            return Ok(Some(pick));
        }
        let Some(pair) = diagnosis.pairs.first() else {
            return Ok(None);
        };
        let mut m = present.clone_box();
        for &e in &pair.ids {
            m.set_enabled(e, true);
        }
        let change = Change::Effects(pair.ids.to_vec());
        let params: Vec<ParamId> = pair
            .ids
            .iter()
            .flat_map(|&e| m.effect_parameters(e))
            .collect();
        let mut all = params.clone();
        all.extend(free.iter().filter(|p| !params.contains(p)));
        let (model, fit) = refit(m.as_ref(), all, self.data, self.options, self.progress)?;
        Ok(Some(Pick {
            change,
            params,
            model,
            fit,
            why: format!(
                "{} together explain {:.1} % (neither alone is significant)",
                pair.effects.join(" and "),
                100.0 * pair.explained_fraction
            ),
        }))
    }

    /// The picked model refitted (full iteration cap) from the start's values,
    /// kept if better: earlier rounds may have bent parameters to mimic the
    /// change still missing then.
    fn polish(&self, pick: Pick, free: &[ParamId], start: &dyn ModelUnderTest) -> Result<Pick> {
        let mut restart = pick.model.clone();
        let mut params = pick.params.clone();
        params.extend(free.iter().filter(|p| !pick.params.contains(p)));
        for &p in &params {
            let info = restart.param(p);
            if info.effect.is_none_or(|e| start.is_enabled(e)) {
                restart.set(p, start.get(p).clamp(info.lower, info.upper));
            }
        }
        let (model, fit) = refit(
            restart.as_ref(),
            params,
            self.data,
            self.options,
            self.progress,
        )?;
        Ok(if fit.cost_after < pick.fit.cost_after {
            Pick { model, fit, ..pick }
        } else {
            pick
        })
    }
}

/// Compare → diagnose → make the top significant change (an effect or a
/// sensor fault switched on, a parameter refitted; fitted jointly with the
/// free ones) → repeat, at most `max_rounds` rounds; `validation` is only
/// compared with, never fitted.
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
    let mut free = model.base_parameters();
    // The fit that produced the present model.
    let mut present_fit = Some((first.model.clone(), first_fit));
    let mut rounds = vec![first];
    let mut added = Vec::new();
    loop {
        let present = rounds[rounds.len() - 1].model.clone();
        // The best candidate is what this round makes: it is polished while
        // the look-alikes are scored again given it.
        let (diagnosis, polished) = diagnose_from(
            present.as_ref(),
            &free,
            present_fit.take(),
            data,
            options,
            progress,
            |best| {
                Pick::top(best, present.as_ref())
                    .map(|p| work.polish(p, &free, start.as_ref()))
                    .transpose()
            },
        )?;
        let Some(pick) = work.pick(&diagnosis, present.as_ref(), &free)? else {
            return finish(rounds, added, diagnosis);
        };
        let pick = match polished.flatten().filter(|p| p.change == pick.change) {
            Some(polished) => polished,
            None => work.polish(pick, &free, start.as_ref())?,
        };
        let pick = work.reread_feedback(pick, &free)?;
        let effects = pick.effects();
        added.extend(
            effects
                .iter()
                .map(|&e| pick.model.effect_name(e).to_string()),
        );
        for &p in &pick.params {
            if !free.contains(&p) {
                free.push(p);
            }
        }
        present_fit = Some((pick.model.clone(), pick.fit.clone()));
        let action = if effects.is_empty() {
            Action::Refit
        } else {
            Action::Add
        };
        let refitted = match pick.change {
            Change::Refit(p) => Some(pick.model.param(p).name),
            Change::Effects(_) => None,
        };
        let mut round = work.round(
            rounds.len(),
            action,
            pick.model,
            effects,
            pick.why,
            &pick.fit.params,
            Some(present.as_ref()),
        )?;
        round.refitted = refitted;
        on_round(&round);
        rounds.push(round);
        if rounds.len() > max_rounds {
            let last = &rounds[rounds.len() - 1];
            let known = present_fit.take();
            let (diagnosis, _) = diagnose_from(
                last.model.as_ref(),
                &free,
                known,
                data,
                options,
                progress,
                |_| Ok(()),
            )?;
            return finish(rounds, added, diagnosis);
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
) -> Result<Calibration> {
    let last = &rounds[rounds.len() - 1];
    // The final diagnosis was made on the last round's model: its verdict is the calibration's.
    let adequacy = final_diagnosis.adequacy.clone();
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
