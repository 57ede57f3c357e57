//! `mrpedal effects`: the switchable effects of docs/model.md §9.

use anyhow::Result;
use serde::Serialize;

use crate::effects::Effect;
use crate::params::{SystemParams, registry};
use crate::versioned::Document;

use super::EffectsArgs;
use super::params::ParamEntry;

/// One effect with its switch's default and its parameters.
#[derive(Serialize, schemars::JsonSchema)]
pub struct EffectEntry {
    /// The effect's name, as `--effects` takes it.
    pub effect: &'static str,
    pub enabled_by_default: bool,
    pub description: &'static str,
    /// Its magnitudes (the switch `enable_<effect>` excluded).
    pub parameters: Vec<ParamEntry>,
}

/// `mrpedal effects --json`.
#[derive(Serialize, schemars::JsonSchema)]
pub struct EffectsDocument {
    pub effects: Vec<EffectEntry>,
}

impl Document for EffectsDocument {
    const FORMAT: &'static str = "mrpedal-effects";
    const VERSION: u32 = 1;
}

fn entries() -> Vec<EffectEntry> {
    let defaults = SystemParams::default();
    let all = super::params::entries();
    (Effect::ALL.into_iter())
        .map(|e| EffectEntry {
            effect: e.name(),
            enabled_by_default: defaults.plant.effects.get(e),
            description: e.description(),
            parameters: (registry::effect_parameters(e))
                .filter_map(|p| all.iter().find(|q| q.name == p.name).cloned())
                .collect(),
        })
        .collect()
}

pub fn run(args: EffectsArgs) -> Result<()> {
    let effects = entries();
    if args.json {
        return super::print_json(&EffectsDocument { effects });
    }
    for e in effects {
        let state = if e.enabled_by_default { "on " } else { "off" };
        println!("{:<11} [{state} by default] {}", e.effect, e.description);
        for p in e.parameters {
            println!(
                "    {:<34} {:>12} {:<5} {}",
                p.name, p.default, p.unit, p.description
            );
        }
    }
    Ok(())
}
