//! The catalogue of switchable physical effects (docs/model.md §9).
//!
//! Each effect is one named part of the plant that can be switched on or off
//! independently. Its switch and its parameters are entries of the parameter
//! registry ([`crate::params::registry`]) that name the effect; the catalogue
//! here is what `mrpedal effects`, the FMU variables `enable_<effect>` and
//! the measurement workflow all read.

use serde::{Deserialize, Serialize};

use crate::params::registry::{self, Param};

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
                "preloaded torsion return spring on the pedal shaft, F = P + k·s, in both directions (Eq. 5-8)"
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

    /// The parameters that belong to this effect (its switch excluded).
    pub fn parameters(self) -> Vec<&'static Param> {
        registry::effect_parameters(self).collect()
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
    fn catalogue_order_is_the_discriminant_order() {
        for (k, e) in Effect::ALL.into_iter().enumerate() {
            assert_eq!(e as usize, k, "{e}");
        }
    }

    #[test]
    fn every_effect_has_a_switch_and_parameters() {
        for e in Effect::ALL {
            let switch = format!("enable_{}", e.name());
            assert!(registry::find(&switch).is_some(), "{switch}");
            assert!(!e.parameters().is_empty(), "{e} has no parameters");
        }
    }
}
