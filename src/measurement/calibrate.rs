//! The calibrate loop on any [`ModelUnderTest`]: compare → diagnose → add the
//! top significant effect (fitted jointly with everything already in) → repeat,
//! until nothing significant is left.

use serde::Serialize;

use super::data::Measurement;
use super::diagnose::{Diagnosis, Options, Validation, compare, diagnose, diagnose_from, refit};
use super::error::Result;
use super::fit::{self, FitOutcome, FittedParam};
use super::model::{EffectId, ModelUnderTest};

/// One round of the calibrate loop.
#[derive(Clone, Debug, Serialize)]
pub struct Round {
    pub round: usize,
    /// The effect added this round (`None` for round 0, the start).
    pub added: Option<String>,
    pub why: String,
    pub mae_force: f64,
    pub rmse_force: f64,
    pub validation_mae_force: Option<f64>,
    pub validation_rmse_force: Option<f64>,
    pub parameters: Vec<FittedParam>,
    /// The effects added this round.
    #[serde(skip)]
    pub effects: Vec<EffectId>,
    /// The model after this round, with its force-sensor offset.
    #[serde(skip)]
    pub model: Box<dyn ModelUnderTest>,
    #[serde(skip)]
    pub offset: f64,
}

impl Round {
    /// What the round did, in a table cell.
    pub fn label(&self) -> &str {
        self.added.as_deref().unwrap_or("start")
    }
}

#[derive(Debug)]
pub struct Calibration {
    pub rounds: Vec<Round>,
    pub added: Vec<String>,
    pub model: Box<dyn ModelUnderTest>,
    pub final_diagnosis: Diagnosis,
    pub offset: f64,
}

/// What a round adds: effects, the fitted model, its fit, why.
struct Pick {
    effects: Vec<EffectId>,
    model: Box<dyn ModelUnderTest>,
    fit: FitOutcome,
    why: String,
}

/// What every round of one calibration shares.
struct Loop<'a> {
    data: &'a Measurement,
    validation: Option<&'a Validation>,
    options: &'a Options,
    progress: Option<&'a (dyn Fn() + Sync)>,
}

fn offset_of(params: &[FittedParam]) -> f64 {
    params
        .iter()
        .find(|p| p.name == fit::FORCE_OFFSET)
        .map(|p| p.value)
        .unwrap_or(0.0)
}

impl Loop<'_> {
    /// Round 0: the model as given, its core parameters fitted if the rig has
    /// any (the simplest model a user writes first, such as Bingham's, fitted).
    fn start(&self, model: &dyn ModelUnderTest) -> Result<(Round, Option<FitOutcome>)> {
        if model.base_parameters().is_empty() {
            let round = self.round(
                0,
                model.clone_box(),
                Vec::new(),
                "the model as given".into(),
                Vec::new(),
            )?;
            return Ok((round, None));
        }
        let (fitted, outcome) = refit(model, self.data, self.options, self.progress)?;
        let why = "the model as given, its core parameters fitted".to_string();
        let round = self.round(0, fitted, Vec::new(), why, outcome.params.clone())?;
        Ok((round, Some(outcome)))
    }

    /// A round's figures on the fitted and the validation data.
    fn round(
        &self,
        number: usize,
        model: Box<dyn ModelUnderTest>,
        effects: Vec<EffectId>,
        why: String,
        parameters: Vec<FittedParam>,
    ) -> Result<Round> {
        let offset = offset_of(&parameters);
        let c = compare(model.as_ref(), self.data, self.options.drive, offset)?;
        let v = match self.validation {
            Some(v) => Some(v.compare(model.as_ref(), self.options.drive, offset)?),
            None => None,
        };
        let added = (!effects.is_empty()).then(|| {
            let names: Vec<&str> = effects.iter().map(|&e| model.effect_name(e)).collect();
            names.join("+")
        });
        Ok(Round {
            round: number,
            added,
            why,
            mae_force: c.force.mae,
            rmse_force: c.force.rmse,
            validation_mae_force: v.as_ref().map(|v| v.force.mae),
            validation_rmse_force: v.as_ref().map(|v| v.force.rmse),
            parameters,
            effects,
            model,
            offset,
        })
    }

    /// The top significant effect, else a non-additive pair fitted together, else nothing.
    fn pick(&self, diagnosis: &Diagnosis) -> Result<Option<Pick>> {
        if let Some(top) = diagnosis.ranking.iter().find(|c| c.significant)
            && let (Some(model), Some(fit)) = (&top.model, &top.fit)
        {
            return Ok(Some(Pick {
                effects: top.effects.clone(),
                model: model.clone(),
                fit: fit.clone(),
                why: top.explanation.clone(),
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
        }))
    }

    /// The picked model refitted from the start's values, kept if better:
    /// earlier rounds may have bent parameters to mimic the effect still missing then.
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

/// Compare → diagnose → add the top significant effect (fitted jointly) → repeat,
/// at most `max_rounds` rounds; `validation` is only compared with, never fitted.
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
        let present = rounds
            .last()
            .map(|r| r.model.clone())
            .unwrap_or_else(|| start.clone());
        let diagnosis = diagnose_from(
            present.as_ref(),
            present_fit.take(),
            data,
            options,
            progress,
        )?;
        let Some(pick) = work.pick(&diagnosis)? else {
            return Ok(finish(rounds, added, diagnosis));
        };
        let pick = work.polish(pick, start.as_ref())?;
        added.extend(
            pick.effects
                .iter()
                .map(|&e| pick.model.effect_name(e).to_string()),
        );
        present_fit = Some((pick.model.clone(), pick.fit.clone()));
        let round = work.round(
            rounds.len(),
            pick.model,
            pick.effects,
            pick.why,
            pick.fit.params,
        )?;
        on_round(&round);
        rounds.push(round);
        if rounds.len() > max_rounds {
            let last = &rounds[rounds.len() - 1];
            let diagnosis = diagnose(last.model.as_ref(), data, options, progress)?;
            return Ok(finish(rounds, added, diagnosis));
        }
    }
}

fn finish(rounds: Vec<Round>, added: Vec<String>, final_diagnosis: Diagnosis) -> Calibration {
    let last = &rounds[rounds.len() - 1];
    Calibration {
        model: last.model.clone(),
        offset: last.offset,
        rounds,
        added,
        final_diagnosis,
    }
}
