//! `mrpedal effects`: the switchable effects of docs/model.md §9.

use anyhow::Result;
use serde_json::json;

use crate::effects::Effect;
use crate::params::SystemParams;

use super::EffectsArgs;

pub fn run(args: EffectsArgs) -> Result<()> {
    let defaults = SystemParams::default();
    if args.json {
        let list: Vec<_> = Effect::ALL
            .iter()
            .map(|&e| {
                json!({
                    "effect": e.name(),
                    "enabled_by_default": defaults.plant.effects.get(e),
                    "description": e.description(),
                    "parameters": e.parameters().iter().map(|p| json!({
                        "name": p.path,
                        "unit": p.unit(),
                        "default": p.get(&defaults),
                        "description": p.description,
                    })).collect::<Vec<_>>(),
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(());
    }
    for e in Effect::ALL {
        let state = if defaults.plant.effects.get(e) {
            "on "
        } else {
            "off"
        };
        println!("{:<11} [{state} by default] {}", e.name(), e.description());
        for p in e.parameters() {
            println!(
                "    {:<42} {:>12} {:<5} {}",
                p.path,
                format!("{}", p.get(&defaults).unwrap_or_default()),
                p.unit(),
                p.description
            );
        }
    }
    Ok(())
}
