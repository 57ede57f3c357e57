//! `mrpedal params`: every parameter of the registry under its one name,
//! the same in parameter files, on the command line, in JSON and in the FMU.

use anyhow::Result;
use serde::Serialize;

use crate::params::SystemParams;
use crate::params::registry::{self, Kind, Param};

use super::ParamsArgs;

/// One row of the listing.
#[derive(Clone, Serialize, schemars::JsonSchema)]
pub struct ParamEntry {
    /// The parameter's name in files, on the command line and in the FMU.
    pub name: String,
    /// What a value is: `real`, `boolean` (an effect's switch), `mode` or `integer`.
    pub kind: &'static str,
    /// SI unit of a real parameter (`1` for a ratio), empty otherwise.
    pub unit: &'static str,
    /// The default, as a parameter file writes it.
    pub default: serde_json::Value,
    /// Accepted values of a real parameter, inclusive.
    pub range: Option<(f64, f64)>,
    /// May change between communication steps of a running FMU.
    pub tunable: bool,
    /// The effect the parameter belongs to, if any.
    pub effect: Option<&'static str>,
    /// The FMU's value reference of the variable of the same name.
    pub value_reference: u32,
    pub description: String,
}

impl ParamEntry {
    fn of(p: &Param) -> Self {
        let kind = match p.kind {
            Kind::Real { .. } => "real",
            Kind::Switch { .. } => "boolean",
            Kind::Mode { .. } => "mode",
            Kind::Seed { .. } => "integer",
        };
        Self {
            name: p.name.clone(),
            kind,
            unit: p.unit(),
            default: p.value(&SystemParams::default()).to_json(),
            range: p.range(),
            tunable: p.tunable,
            effect: p.effect.map(|e| e.name()),
            value_reference: crate::fmi::variables::value_reference(&p.name)
                .expect("every registry parameter is an FMU variable"),
            description: p.description.clone(),
        }
    }
}

/// Every registry entry, in registry order.
pub fn entries() -> Vec<ParamEntry> {
    registry::registry().iter().map(ParamEntry::of).collect()
}

pub fn run(args: ParamsArgs) -> Result<()> {
    let list = entries();
    if args.json {
        return super::print_json(&super::ParamsDocument { parameters: list });
    }
    println!(
        "{:<34} {:<5} {:>10} {:<23} {:<8} description",
        "name", "unit", "default", "range", "tunable"
    );
    for e in list {
        let range = e
            .range
            .map(|(lo, hi)| format!("[{lo}, {hi}]"))
            .unwrap_or_default();
        println!(
            "{:<34} {:<5} {:>10} {:<23} {:<8} {}",
            e.name,
            e.unit,
            e.default.to_string().trim_matches('"'),
            range,
            if e.tunable { "yes" } else { "" },
            e.description
        );
    }
    Ok(())
}
