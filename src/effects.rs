//! The catalogue of switchable physical effects (docs/model.md §9).
//!
//! Each effect is one named part of the plant that can be switched on or off
//! independently. Its switch and its parameters are entries of the parameter
//! registry ([`crate::params::registry`], `effect_parameters`) that name the
//! effect; the catalogue here is what `mrpedal effects`, the FMU variables
//! `enable_<effect>` and the measurement workflow all read.

use crate::catalogue::Catalogue;

crate::catalogue! {
    serde;
    /// A switchable effect; its name is the one on the command line, in files
    /// and in `enable_<name>`.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
    pub enum Effect {
        Spring = "spring":
            "preloaded torsion return spring on the pedal shaft, F = P + k·s, in both directions (Eq. 5-8)",
        Friction = "friction":
            "Coulomb friction of bearings and rotary rings, opposing motion in both directions, rate-independent pre-sliding (Fig. 5(a))",
        Viscous = "viscous":
            "viscous torque of the MR fluid while the clutch is engaged, the second term of Eq. 3",
        CoilLag = "coil_lag":
            "L/R lag of the coil current behind the PWM average voltage (Eq. 9-10); off: I = U·d/R at once",
        Hysteresis = "hysteresis":
            "magnetic hysteresis: force on falling current above rising current, no remanence at 0 A (Fig. 5(c), Fig. 7)",
        Thermal = "thermal":
            "coil resistance rising with Joule heating (copper, first-order thermal mass)",
        Inertia = "inertia":
            "inertia of pedal, gears and rotor as an equivalent mass at the force point; rotor only while the clutch is engaged",
    }
}

impl Effect {
    pub fn from_name(name: &str) -> Option<Effect> {
        Effect::named(&name.trim().replace('-', "_"))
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
                    Effect::names()
                )
            })?;
            if !out.contains(&effect) {
                out.push(effect);
            }
        }
        Ok(out)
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
}
