//! The catalogue of switchable physical effects (MODEL.md §9).
//!
//! Each effect is one named part of the plant that can be switched on or off
//! independently; its parameters live in [`crate::params::PlantParams`].
//! The catalogue here is what `mrpedal effects`, the FMU variables
//! `enable_<effect>` and the measurement workflow all read.

use serde::{Deserialize, Serialize};

use crate::params::PlantParams;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Effect {
    Spring,
    Friction,
    Viscous,
    CoilLag,
    Hysteresis,
    Thermal,
    Inertia,
}

/// One parameter of an effect, for listings and for fitting.
#[derive(Clone, Copy, Debug)]
pub struct EffectParameter {
    /// Path in the parameter file, e.g. `plant.spring.stiffness`.
    pub path: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    pub get: fn(&PlantParams) -> f64,
    pub set: fn(&mut PlantParams, f64),
}

impl Effect {
    pub const ALL: [Effect; 7] = [
        Effect::Spring,
        Effect::Friction,
        Effect::Viscous,
        Effect::CoilLag,
        Effect::Hysteresis,
        Effect::Thermal,
        Effect::Inertia,
    ];

    /// The name used on the command line, in files and in `enable_<name>`.
    pub fn name(self) -> &'static str {
        match self {
            Effect::Spring => "spring",
            Effect::Friction => "friction",
            Effect::Viscous => "viscous",
            Effect::CoilLag => "coil_lag",
            Effect::Hysteresis => "hysteresis",
            Effect::Thermal => "thermal",
            Effect::Inertia => "inertia",
        }
    }

    pub fn from_name(name: &str) -> Option<Effect> {
        let normal = name.trim().replace('-', "_");
        Effect::ALL.into_iter().find(|e| e.name() == normal)
    }

    /// One line of physics: what the effect is and where it comes from.
    pub fn description(self) -> &'static str {
        match self {
            Effect::Spring => {
                "torsion return spring on the pedal shaft, F = k·s, in both directions (Eq. 5-8)"
            }
            Effect::Friction => {
                "Coulomb friction of bearings and rotary rings, opposing motion in both directions, rate-independent pre-sliding (Fig. 5(a))"
            }
            Effect::Viscous => {
                "viscous torque of the MR fluid while the clutch is engaged, the second term of Eq. 3"
            }
            Effect::CoilLag => {
                "L/R lag of the coil current behind the PWM average voltage (Eq. 9-10); off: I = U·d/R at once"
            }
            Effect::Hysteresis => {
                "magnetic hysteresis: force on falling current above rising current, no remanence at 0 A (Fig. 5(c), Fig. 7)"
            }
            Effect::Thermal => {
                "coil resistance rising with Joule heating (copper, first-order thermal mass)"
            }
            Effect::Inertia => {
                "inertia of pedal, gears and rotor as an equivalent mass at the force point; rotor only while the clutch is engaged"
            }
        }
    }

    /// The parameters that belong to this effect.
    pub fn parameters(self) -> &'static [EffectParameter] {
        match self {
            Effect::Spring => &SPRING,
            Effect::Friction => &FRICTION,
            Effect::Viscous => &VISCOUS,
            Effect::CoilLag => &COIL_LAG,
            Effect::Hysteresis => &HYSTERESIS,
            Effect::Thermal => &THERMAL,
            Effect::Inertia => &INERTIA,
        }
    }

    /// Parses a comma-separated list like `spring,friction`; `none` or an empty string is no effect, `all` every effect.
    pub fn parse_list(text: &str) -> Result<Vec<Effect>, String> {
        let text = text.trim();
        if text.is_empty() || text == "none" {
            return Ok(Vec::new());
        }
        if text == "all" {
            return Ok(Effect::ALL.to_vec());
        }
        let mut out = Vec::new();
        for item in text.split(',') {
            let effect = Effect::from_name(item).ok_or_else(|| {
                format!(
                    "unknown effect `{}`; known effects: {}",
                    item.trim(),
                    Effect::ALL.map(|e| e.name()).join(", ")
                )
            })?;
            if !out.contains(&effect) {
                out.push(effect);
            }
        }
        Ok(out)
    }
}

impl std::fmt::Display for Effect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

macro_rules! param {
    ($path:literal, $unit:literal, $desc:literal, $($field:ident).+) => {
        EffectParameter {
            path: $path,
            unit: $unit,
            description: $desc,
            get: |p| p.$($field).+,
            set: |p, v| p.$($field).+ = v,
        }
    };
}

static SPRING: [EffectParameter; 1] = [param!(
    "plant.spring.stiffness",
    "N/m",
    "return spring stiffness at the force point",
    spring.stiffness
)];
static FRICTION: [EffectParameter; 2] = [
    param!(
        "plant.friction.force",
        "N",
        "sliding friction force at the pedal",
        friction.force
    ),
    param!(
        "plant.friction.presliding_displacement",
        "m",
        "displacement over which friction builds up after a reversal",
        friction.presliding_displacement
    ),
];
static VISCOUS: [EffectParameter; 1] = [param!(
    "plant.viscous.viscosity",
    "Pa.s",
    "apparent viscosity of the MR fluid",
    viscous.viscosity
)];
static COIL_LAG: [EffectParameter; 1] = [param!(
    "plant.coil.inductance",
    "H",
    "coil inductance (time constant L/R)",
    coil.inductance
)];
static HYSTERESIS: [EffectParameter; 2] = [
    param!(
        "plant.hysteresis.weight",
        "1",
        "relative shift of the effective current between branches",
        hysteresis.weight
    ),
    param!(
        "plant.hysteresis.rate",
        "1/A",
        "how fast the branch changes with the current",
        hysteresis.rate
    ),
];
static THERMAL: [EffectParameter; 4] = [
    param!(
        "plant.thermal.temperature_coefficient",
        "1/K",
        "relative change of coil resistance per kelvin",
        thermal.temperature_coefficient
    ),
    param!(
        "plant.thermal.thermal_resistance",
        "K/W",
        "thermal resistance coil to ambient",
        thermal.thermal_resistance
    ),
    param!(
        "plant.thermal.heat_capacity",
        "J/K",
        "heat capacity of the coil",
        thermal.heat_capacity
    ),
    param!(
        "plant.thermal.initial_temperature_rise",
        "K",
        "coil temperature above the reference at the start",
        thermal.initial_temperature_rise
    ),
];
static INERTIA: [EffectParameter; 2] = [
    param!(
        "plant.inertia.pedal_mass",
        "kg",
        "pedal arm and shaft as an equivalent mass at the force point",
        inertia.pedal_mass
    ),
    param!(
        "plant.inertia.rotor_mass",
        "kg",
        "rotor and gears as an equivalent mass while the clutch is engaged",
        inertia.rotor_mass
    ),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_lists_parse() {
        for e in Effect::ALL {
            assert_eq!(Effect::from_name(e.name()), Some(e));
        }
        assert_eq!(
            Effect::parse_list("spring, coil-lag").unwrap(),
            vec![Effect::Spring, Effect::CoilLag]
        );
        assert!(Effect::parse_list("sprung").unwrap_err().contains("sprung"));
        assert_eq!(Effect::parse_list("all").unwrap().len(), 7);
        assert!(Effect::parse_list("none").unwrap().is_empty());
    }

    #[test]
    fn parameter_accessors_reach_the_right_fields() {
        let mut p = PlantParams::default();
        for e in Effect::ALL {
            for param in e.parameters() {
                let v = (param.get)(&p) * 1.5 + 0.25;
                (param.set)(&mut p, v);
                assert_eq!((param.get)(&p), v, "{}", param.path);
            }
        }
    }
}
