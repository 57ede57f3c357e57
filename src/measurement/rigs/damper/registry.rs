//! The damper rig's registry: its effects and sensor faults (catalogues)
//! and every fitted parameter, one row each with where it is stored, its
//! unit and its bounds; the catalogues the workflow reads derive from them.

use std::sync::LazyLock;

use super::DamperRigParams;
use crate::measurement::model::{
    EffectId, EffectInfo, ParamInfo, Reading, SensorShape, Transform, effect_catalogue,
};

crate::catalogue! {
    /// The damper's switchable effects, in catalogue order.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum DamperEffect {
        PreyieldHysteresis = "preyield_hysteresis":
            "pre-yield hysteresis of the MR fluid (rate-independent Bouc-Wen in displacement): force-velocity loops, low-velocity roll-off",
        CommandLag = "command_lag": "current driver and coil lag behind the command (first order)",
        LagAsymmetry = "lag_asymmetry":
            "the driver and coil follow a falling command at another pace than a rising one",
        YieldSaturation = "yield_saturation":
            "yield force saturating with the command (magnetic saturation of the fluid)",
        Accumulator = "accumulator": "gas accumulator: stiffness and pre-charge force",
        Inertia = "inertia": "moving mass of rod and piston",
    }
}

impl DamperEffect {
    pub const fn id(self) -> EffectId {
        EffectId(self as usize)
    }
}

crate::catalogue! {
    /// The machine's sensor faults, after the physical effects in the
    /// catalogue; each is fitted by the parameter of the same name.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum DamperSensor {
        ForceOffset = "sensor_force_offset": "load cell zero offset",
        ForceGain = "sensor_force_gain": "load cell gain (calibration) error",
        DisplacementOffset = "sensor_displacement_offset": "displacement transducer zero offset",
        CommandOffset = "sensor_command_offset": "command reading zero offset",
    }
}

impl DamperSensor {
    /// The fault's candidate: after every physical effect.
    pub const fn id(self) -> EffectId {
        EffectId(DamperEffect::ALL.len() + self as usize)
    }

    /// What the fault does to which reading.
    const fn shape(self) -> SensorShape {
        match self {
            Self::ForceOffset => SensorShape::Offset(Reading::Force),
            Self::ForceGain => SensorShape::Gain(Reading::Force),
            Self::DisplacementOffset => SensorShape::Offset(Reading::Displacement),
            Self::CommandOffset => SensorShape::Offset(Reading::Command),
        }
    }

    /// Where the fault's value is stored: its row's field.
    pub(super) fn field(self) -> Field {
        let mut rows = PARAMETERS.iter();
        let row = rows.find(|r| matches!(r.owner, Owner::Sensor(s) if s == self));
        row.expect("every sensor fault has its row").field
    }
}

/// The catalogue: the physical effects, then the sensor faults.
pub(super) static EFFECTS: LazyLock<Vec<EffectInfo>> =
    LazyLock::new(|| effect_catalogue::<DamperEffect, DamperSensor>(DamperSensor::shape));

/// Where a parameter lives in [`DamperRigParams`].
#[derive(Clone, Copy)]
pub(super) struct Field {
    pub(super) get: fn(&DamperRigParams) -> f64,
    pub(super) set: fn(&mut DamperRigParams, f64),
}

/// The [`Field`] at a path of [`DamperRigParams`], e.g. `field!(sensor.force_gain)`.
macro_rules! field {
    ($($segment:tt)+) => {
        Field {
            get: |p| p.$($segment)+,
            set: |p, v| p.$($segment)+ = v,
        }
    };
}

/// Where an entry of the parameter catalogue belongs.
#[derive(Clone, Copy)]
enum Owner {
    Core,
    Effect(DamperEffect),
    Sensor(DamperSensor),
}

/// A unit that is the same for either command, or one per command unit.
#[derive(Clone, Copy)]
enum Unit {
    Of(&'static str),
    PerCommand {
        ampere: &'static str,
        volt: &'static str,
    },
}

/// Bounds of one entry: `(scale, fit lower, fit upper)`, physical, plausible.
type Bounds = ((f64, f64, f64), (f64, f64), (f64, f64));

/// One fitted parameter: its name (the file's field path, but for the
/// sensors' `sensor.` being `sensor_`), where it is stored, and its bounds.
#[derive(Clone, Copy)]
pub(super) struct Row {
    name: &'static str,
    pub(super) field: Field,
    unit: Unit,
    owner: Owner,
    transform: Transform,
    bounds: Bounds,
}

impl Row {
    /// The entry for a command in volts or amperes; the fit bounds are kept
    /// inside the physical range.
    const fn info(&self, volts: bool) -> ParamInfo {
        let ((scale, lower, upper), physical, plausible) = self.bounds;
        ParamInfo {
            name: self.name,
            unit: match self.unit {
                Unit::Of(unit) => unit,
                Unit::PerCommand { volt, .. } if volts => volt,
                Unit::PerCommand { ampere, .. } => ampere,
            },
            effect: match self.owner {
                Owner::Core => None,
                Owner::Effect(e) => Some(e.id()),
                Owner::Sensor(s) => Some(s.id()),
            },
            transform: self.transform,
            scale,
            lower: lower.max(physical.0),
            upper: upper.min(physical.1),
            physical,
            plausible,
        }
    }
}

const ANY: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);
const POSITIVE: (f64, f64) = (0.0, f64::INFINITY);

const fn row(
    name: &'static str,
    field: Field,
    unit: Unit,
    owner: Owner,
    transform: Transform,
    bounds: Bounds,
) -> Row {
    Row {
        name,
        field,
        unit,
        owner,
        transform,
        bounds,
    }
}

/// Every fitted parameter, one row each: the Bingham core, then the
/// effects', then the sensors'. Plausible values are of the order of
/// Spencer et al.'s damper and its kin.
#[rustfmt::skip]
pub(super) const PARAMETERS: &[Row] = {
    use DamperEffect as E;
    use DamperSensor as S;
    use Owner::{Core, Effect, Sensor};
    use Transform::{Linear, Log};
    use Unit::{Of, PerCommand as Per};
    &[
        row("yield_force", field!(yield_force), Of("N"), Core, Linear, ((100.0, -1e4, 1e5), POSITIVE, (0.0, 5e3))),
        row("yield_force_per_command", field!(yield_force_per_command), Per { ampere: "N/A", volt: "N/V" }, Core, Linear, ((400.0, -1e5, 1e6), POSITIVE, (0.0, 1e4))),
        row("viscous", field!(viscous), Of("N.s/m"), Core, Linear, ((2000.0, -1e5, 1e6), POSITIVE, (0.0, 1e5))),
        row("viscous_per_command", field!(viscous_per_command), Per { ampere: "N.s/m/A", volt: "N.s/m/V" }, Core, Linear, ((400.0, -1e5, 1e6), POSITIVE, (0.0, 1e5))),
        row("preyield_displacement", field!(preyield_displacement), Of("m"), Effect(E::PreyieldHysteresis), Log, ((2e-4, 1e-6, 0.02), POSITIVE, (1e-5, 5e-3))),
        row("preyield_shape", field!(preyield_shape), Of("1"), Effect(E::PreyieldHysteresis), Linear, ((0.2, 0.05, 1.0), (0.0, 1.0), (0.05, 1.0))),
        row("command_lag", field!(command_lag), Of("s"), Effect(E::CommandLag), Log, ((0.01, 1e-4, 1.0), POSITIVE, (1e-3, 0.1))),
        row("command_lag_fall", field!(command_lag_fall), Of("s"), Effect(E::LagAsymmetry), Log, ((0.01, 1e-4, 1.0), POSITIVE, (1e-3, 0.1))),
        row("saturation_command", field!(saturation_command), Per { ampere: "A", volt: "V" }, Effect(E::YieldSaturation), Log, ((2.0, 0.05, 100.0), POSITIVE, (0.2, 20.0))),
        row("accumulator_stiffness", field!(accumulator_stiffness), Of("N/m"), Effect(E::Accumulator), Linear, ((2000.0, -1e6, 1e6), POSITIVE, (0.0, 1e5))),
        row("accumulator_force", field!(accumulator_force), Of("N"), Effect(E::Accumulator), Linear, ((100.0, -1e5, 1e5), ANY, (-2e3, 2e3))),
        row("moving_mass", field!(moving_mass), Of("kg"), Effect(E::Inertia), Linear, ((1.0, -100.0, 1000.0), POSITIVE, (0.0, 20.0))),
        row("sensor_force_offset", field!(sensor.force_offset), Of("N"), Sensor(S::ForceOffset), Linear, ((1.0, -1e4, 1e4), ANY, (-50.0, 50.0))),
        row("sensor_force_gain", field!(sensor.force_gain), Of("1"), Sensor(S::ForceGain), Linear, ((0.05, 0.2, 5.0), POSITIVE, (0.9, 1.1))),
        row("sensor_displacement_offset", field!(sensor.displacement_offset), Of("m"), Sensor(S::DisplacementOffset), Linear, ((1e-3, -0.1, 0.1), ANY, (-5e-3, 5e-3))),
        row("sensor_command_offset", field!(sensor.command_offset), Per { ampere: "A", volt: "V" }, Sensor(S::CommandOffset), Linear, ((0.05, -5.0, 5.0), ANY, (-0.1, 0.1))),
    ]
};

/// The catalogue's entries for a command in volts or amperes, in [`PARAMETERS`] order.
const fn parameters(volts: bool) -> [ParamInfo; PARAMETERS.len()] {
    let mut out = [PARAMETERS[0].info(volts); PARAMETERS.len()];
    let mut k = 1;
    while k < PARAMETERS.len() {
        out[k] = PARAMETERS[k].info(volts);
        k += 1;
    }
    out
}

pub(super) static AMPERE_PARAMETERS: [ParamInfo; PARAMETERS.len()] = parameters(false);
pub(super) static VOLT_PARAMETERS: [ParamInfo; PARAMETERS.len()] = parameters(true);

#[cfg(test)]
mod tests {
    use super::*;

    /// The parameter file's numbers, `sensor.x` as `sensor_x`, with their values.
    fn numbers(params: DamperRigParams) -> Vec<(String, f64)> {
        let value = serde_json::to_value(params).unwrap();
        let mut out = Vec::new();
        for (key, v) in value.as_object().unwrap() {
            match (v.as_f64(), v.as_object()) {
                (Some(x), _) => out.push((key.clone(), x)),
                (None, Some(inner)) if key == "sensor" => out.extend(
                    (inner.iter()).map(|(k, x)| (format!("sensor_{k}"), x.as_f64().unwrap())),
                ),
                _ => {}
            }
        }
        out.sort_by(|a, b| a.0.cmp(&b.0));
        out
    }

    /// A number of the file without a row could not be fitted, a row
    /// without its number could not be saved: each is one row, whose field
    /// moves that number and no other.
    #[test]
    fn every_number_of_the_parameter_file_is_one_row_and_its_field() {
        let defaults = numbers(DamperRigParams::default());
        let mut names: Vec<&str> = PARAMETERS.iter().map(|r| r.name).collect();
        names.sort();
        let in_file: Vec<&str> = defaults.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(in_file, names);
        for row in PARAMETERS {
            let mut params = DamperRigParams::default();
            (row.field.set)(&mut params, 1234.5);
            assert_eq!((row.field.get)(&params), 1234.5, "{}", row.name);
            let changed: Vec<String> = (numbers(params).into_iter().zip(&defaults))
                .filter(|((_, a), (_, b))| a != b)
                .map(|((n, _), _)| n)
                .collect();
            assert_eq!(changed, [row.name], "{}", row.name);
        }
    }

    #[test]
    fn each_sensor_fault_is_fitted_by_its_own_row() {
        for s in DamperSensor::ALL {
            let row = PARAMETERS.iter().find(|r| r.name == s.name()).unwrap();
            assert!(
                matches!(row.owner, Owner::Sensor(o) if o == s),
                "{}",
                s.name()
            );
        }
    }
}
