//! `MRBrakeDriver`: the named driver inputs of `crate::scenario` (which
//! knows nothing of FMI) as an FMU with the pedal displacement as output,
//! the scenario chosen by number. Here only its variables.

use serde::{Deserialize, Serialize};

use crate::fmi::table_model::{
    Kind, Scalar, TableModel, TableVar, documentation, real, table_variables, texts_of,
};
use crate::fmi::variables::{Causality, Variability};
use crate::fmi::xml::Header;
use crate::scenario::{self, CATALOGUE, Scenario};
use crate::system::MAX_TIME;

pub const HEADER: Header = Header {
    name: "MRBrakeDriver",
    title: "the driver's foot: named pedal displacement scenarios",
    description: "Driver of the MR-damper brake pedal simulator (Wang et al.): the named scenarios of the paper's Figs. 12-17 as pedal displacement against time",
    source: "src/fmi/models/driver.rs",
    default_experiment: (0.0, 8.0, 0.001),
};

/// The code of the emergency braking scenario (paper Figs. 15-16), the default.
pub const EMERGENCY: i32 = scenario::code_of("emergency");
/// The code of the normal braking scenario.
pub const NORMAL: i32 = scenario::code_of("normal");

table_variables! {
    PedalDisplacement => real!(
        "pedal_displacement",
        Output,
        Continuous,
        "m",
        0.0,
        0.120,
        0.0,
        "pedal displacement at the force point that the scenario imposes at the present time (its clock is the simulation time; after its end it holds the last value)"
    ),
    Scenario => TableVar {
        name: "scenario",
        // Made once: the codes and names are the scenario catalogue's.
        description: String::leak(format!(
            "which scenario: {}; an Integer, since libcosim and Ecos skip Enumerations",
            scenario::code_list()
        )),
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Integer {
            min: 1,
            max: CATALOGUE.len() as i32,
            start: EMERGENCY,
            names: Some(scenario_name),
        },
    },
    Seed => TableVar {
        name: "seed",
        description: "varies the driver's press speed (and the normal scenario's depth) by a few percent, as two runs by a person differ; 0 = the nominal driver. The paper's emergency runs I and II are seeds 1 and 2, normal run III seed 1",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Integer {
            min: 0,
            max: i32::MAX,
            start: 0,
            names: None,
        },
    },
}

fn scenario_name(code: i32) -> Option<&'static str> {
    let index = usize::try_from(code).ok()?.checked_sub(1)?;
    CATALOGUE.get(index).map(|named| named.name)
}

texts_of!(HEADER, VARIABLES);

pub fn documentation_html() -> String {
    let rows: String = CATALOGUE
        .iter()
        .enumerate()
        .map(|(k, named)| {
            format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                k + 1,
                named.name,
                named.description
            )
        })
        .collect();
    let about = format!(
        "<h2>How it steps</h2>\n<p>After each step the output is the scenario's displacement at the \
         FMU's time, exactly the function the native <code>mrpedal simulate</code> run samples. It has \
         no inputs. Moves have a trapezoidal velocity profile with 40 ms ramps.</p>\n\
         <h2>Scenarios (<code>scenario</code>)</h2>\n<table>\n\
         <tr><th>value</th><th>name</th><th>what</th></tr>\n{rows}</table>\n"
    );
    documentation(&HEADER, &VARIABLES[..], guid(), &about)
}

/// The driver's state: which scenario, and the time on its clock.
#[derive(Clone, Serialize, Deserialize)]
pub struct Driver {
    code: i32,
    seed: i32,
    time: f64,
    scenario: Scenario,
}

fn scenario_of(code: i32, seed: i32) -> Option<Scenario> {
    scenario::by_code(code, u64::try_from(seed).ok()?)
}

impl Default for Driver {
    fn default() -> Self {
        Self {
            code: EMERGENCY,
            seed: 0,
            time: 0.0,
            scenario: scenario_of(EMERGENCY, 0).expect("a named scenario"),
        }
    }
}

impl TableModel for Driver {
    fn variables() -> &'static [TableVar] {
        &VARIABLES[..]
    }

    fn guid() -> &'static str {
        guid()
    }

    fn read(&self, vr: usize) -> Scalar {
        match Vr::of(vr) {
            Vr::PedalDisplacement => Scalar::Real(self.scenario.displacement(self.time)),
            Vr::Scenario => Scalar::Integer(self.code),
            Vr::Seed => Scalar::Integer(self.seed),
        }
    }

    fn write(&mut self, vr: usize, value: Scalar) {
        match (Vr::of(vr), value) {
            (Vr::Scenario, Scalar::Integer(code)) => self.code = code,
            (Vr::Seed, Scalar::Integer(seed)) => self.seed = seed,
            _ => unreachable!("the table checks causality and type"),
        }
        self.scenario =
            scenario_of(self.code, self.seed).expect("codes checked against their range");
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    fn max_step(&self) -> f64 {
        MAX_TIME
    }

    fn step(&mut self, h: f64) {
        self.time += h;
    }

    fn check(&self) -> Result<(), String> {
        if scenario_of(self.code, self.seed).as_ref() != Some(&self.scenario) {
            return Err("the scenario is not the one its code and seed name".into());
        }
        if !(self.time.is_finite() && self.time.abs() <= MAX_TIME) {
            return Err("time is not representable".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scenario_codes_in_the_description_are_the_catalogue_s() {
        let description = VARIABLES[Vr::Scenario as usize].description;
        for (k, named) in CATALOGUE.iter().enumerate() {
            let name = named.name;
            assert!(
                description.contains(&format!("{} = {name}", k + 1)),
                "{name}"
            );
        }
        assert_eq!(CATALOGUE[EMERGENCY as usize - 1].name, "emergency");
        assert_eq!(CATALOGUE[NORMAL as usize - 1].name, "normal");
    }

    /// Masters, parameter sets and the SSP pass these numbers: a new
    /// scenario goes at the end, never between.
    #[test]
    fn the_scenario_codes_stay_what_they_were() {
        let names = ["ramp-low", "ramp-medium", "ramp-high", "intermittent"];
        let braking = ["emergency", "normal", "stepped", "static"];
        for (k, name) in names.iter().chain(&braking).enumerate() {
            assert_eq!(scenario::code_of(name), k as i32 + 1, "{name}");
        }
    }
}
