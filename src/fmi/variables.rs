//! The FMU's variables, derived from crate types: the input, the outputs of
//! [`Outputs`], every entry of the parameter registry and `parameter_file`.
//!
//! Value references are positions in [`table`]. The first edition's
//! variables keep their references: anything added later (registry entries
//! or outputs past [`FIRST_EDITION_PARAMS`] and [`FIRST_EDITION_OUTPUTS`])
//! is placed after `parameter_file`.

use std::sync::LazyLock;

use crate::controller::ControllerMode;
use crate::params::registry::{self, Kind, Param};
use crate::params::{SystemParams, limits};
use crate::system::Outputs;

/// What a variable is in the model (FMI 2.0 `causality`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Input,
    Output,
    Parameter,
}

/// FMI 2.0 `variability`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Parameter set before the run (instantiated or initialization mode).
    Fixed,
    /// Parameter that may also change between communication steps.
    Tunable,
    Discrete,
    Continuous,
}

/// The FMI 2.0 type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
    Boolean,
    String,
}

/// How an output is read from [`Outputs`].
#[derive(Clone, Copy)]
pub enum OutputValue {
    Real {
        unit: &'static str,
        range: (f64, f64),
        get: fn(&Outputs) -> f64,
    },
    Boolean(fn(&Outputs) -> bool),
}

/// One output variable.
pub struct Output {
    pub name: &'static str,
    pub description: &'static str,
    pub variability: Variability,
    /// The value at an instant depends on the input set at that instant.
    pub feedthrough: bool,
    pub value: OutputValue,
}

/// One variable of the FMU.
#[derive(Clone, Copy)]
pub enum Var {
    /// `pedal_displacement`.
    Input,
    Output(&'static Output),
    Param(&'static Param),
    /// A JSON parameter file to load.
    ParameterFile,
}

/// The input's name and description.
pub const INPUT_NAME: &str = "pedal_displacement";
const INPUT_DESCRIPTION: &str = "pedal displacement at the force point (arc length), held from the time it is set; values outside [0, max_displacement] are clamped to it (fmi2OK, logged once per excursion under logEvents); a change faster than pedal_velocity's range (100 m/s) since the previous sample is refused at the next read or step";
const PARAMETER_FILE_DESCRIPTION: &str = "path of a parameter file (JSON, format mrpedal-parameters) whose values replace all parameters when set; relative paths are looked up in the FMU's resources folder, then the working directory; empty = none";

/// How many registry entries and outputs the first edition of the FMU had.
pub const FIRST_EDITION_PARAMS: usize = 73;
pub const FIRST_EDITION_OUTPUTS: usize = 11;

const BIG: f64 = 1.0e9;

/// The fastest a pedal moves, m/s: a hundred times a panic stop's press
/// (0.12 m in 0.1 s), so only an input jump in a tiny step exceeds it, whose
/// velocity (0.1 m in 1 µs: 1e5 m/s) would drive the forces to nonsense.
pub const MAX_PEDAL_SPEED: f64 = 100.0;
const FORCE: (f64, f64) = (-limits::FORCE, limits::FORCE);
const CURRENT: (f64, f64) = (-limits::CURRENT, limits::CURRENT);

macro_rules! real_output {
    ($name:ident, $variability:ident, $unit:literal, $range:expr, $feedthrough:literal, $description:literal) => {
        Output {
            name: stringify!($name),
            description: $description,
            variability: Variability::$variability,
            feedthrough: $feedthrough,
            value: OutputValue::Real {
                unit: $unit,
                range: $range,
                get: |o| o.$name,
            },
        }
    };
}

/// The outputs, in value-reference order.
pub static OUTPUTS: [Output; 11] = [
    real_output!(
        pedal_force,
        Continuous,
        "N",
        FORCE,
        true,
        "pedal force as the force sensor reads it"
    ),
    real_output!(
        coil_current,
        Continuous,
        "A",
        CURRENT,
        false,
        "MR damper coil current as the current sensor reads it"
    ),
    real_output!(
        pwm_duty,
        Discrete,
        "1",
        (0.0, 1.0),
        true,
        "PWM duty of the coil driver in force (changes at the control updates)"
    ),
    real_output!(
        reference_force,
        Discrete,
        "N",
        FORCE,
        true,
        "reference force BPCC(s) of the last control update"
    ),
    real_output!(
        pedal_velocity_estimate,
        Discrete,
        "m/s",
        (-BIG, BIG),
        true,
        "controller's velocity estimate from encoder samples at the last control update"
    ),
    Output {
        name: "rtz_active",
        description: "RTZ coefficient xi of Eq. 15 at the last control update (true = 1: pressing or holding)",
        variability: Variability::Discrete,
        feedthrough: true,
        value: OutputValue::Boolean(|o| o.rtz_active),
    },
    real_output!(
        brake_demand,
        Discrete,
        "1",
        (0.0, 1.0),
        true,
        "brake-by-wire demand from 0 to 1 (pedal displacement mapped by brake_demand_start/full at the control updates)"
    ),
    real_output!(
        target_current,
        Discrete,
        "A",
        (0.0, limits::CURRENT),
        true,
        "theoretical current I1 = xi*Eq14(F_ref) of the last control update"
    ),
    real_output!(
        pedal_velocity,
        Continuous,
        "m/s",
        (-MAX_PEDAL_SPEED, MAX_PEDAL_SPEED),
        true,
        "true pedal velocity (backward difference of the input samples); an input that moves faster is refused"
    ),
    real_output!(
        true_coil_current,
        Continuous,
        "A",
        CURRENT,
        false,
        "true coil current (without sensor noise)"
    ),
    real_output!(
        coil_temperature_rise,
        Continuous,
        "K",
        limits::TEMPERATURE_RISE,
        false,
        "coil temperature above the reference temperature (thermal effect)"
    ),
];

/// The variables in value-reference order.
pub fn table() -> &'static [Var] {
    static TABLE: LazyLock<Vec<Var>> = LazyLock::new(|| {
        let params = registry::registry();
        let (params_now, params_later) = params.split_at(FIRST_EDITION_PARAMS.min(params.len()));
        let (outputs_now, outputs_later) = OUTPUTS.split_at(FIRST_EDITION_OUTPUTS);
        std::iter::once(Var::Input)
            .chain(outputs_now.iter().map(Var::Output))
            .chain(params_now.iter().map(Var::Param))
            .chain(std::iter::once(Var::ParameterFile))
            .chain(outputs_later.iter().map(Var::Output))
            .chain(params_later.iter().map(Var::Param))
            .collect()
    });
    &TABLE
}

/// Value reference of a variable by name.
pub fn value_reference(name: &str) -> Option<u32> {
    table()
        .iter()
        .position(|v| v.name() == name)
        .map(|k| k as u32)
}

/// The first output outside its declared range (or not finite): `(name, value, range)`.
pub fn output_out_of_range(o: &Outputs) -> Option<(&'static str, f64, (f64, f64))> {
    OUTPUTS.iter().find_map(|out| match out.value {
        OutputValue::Real { range, get, .. } => {
            let v = get(o);
            (!(range.0 <= v && v <= range.1)).then_some((out.name, v, range))
        }
        OutputValue::Boolean(_) => None,
    })
}

/// The input's declared range: the pedal's stroke (looked up once: every
/// fmi2SetReal of the input checks it).
pub fn input_range() -> (f64, f64) {
    static RANGE: LazyLock<(f64, f64)> = LazyLock::new(|| {
        let stroke = registry::find("max_displacement").expect("in the registry");
        let default = stroke
            .get(&SystemParams::default())
            .expect("a real parameter");
        (0.0, default)
    });
    *RANGE
}

impl Var {
    pub fn name(&self) -> &str {
        match self {
            Var::Input => INPUT_NAME,
            Var::Output(o) => o.name,
            Var::Param(p) => &p.name,
            Var::ParameterFile => "parameter_file",
        }
    }

    pub fn description(&self) -> &str {
        match self {
            Var::Input => INPUT_DESCRIPTION,
            Var::Output(o) => o.description,
            Var::Param(p) => &p.description,
            Var::ParameterFile => PARAMETER_FILE_DESCRIPTION,
        }
    }

    pub fn causality(&self) -> Causality {
        match self {
            Var::Input => Causality::Input,
            Var::Output(_) => Causality::Output,
            Var::Param(_) | Var::ParameterFile => Causality::Parameter,
        }
    }

    pub fn variability(&self) -> Variability {
        match self {
            Var::Input => Variability::Continuous,
            Var::Output(o) => o.variability,
            Var::Param(p) if p.tunable => Variability::Tunable,
            Var::Param(_) | Var::ParameterFile => Variability::Fixed,
        }
    }

    pub fn fmi_type(&self) -> Type {
        match self {
            Var::Input => Type::Real,
            Var::Output(o) => match o.value {
                OutputValue::Real { .. } => Type::Real,
                OutputValue::Boolean(_) => Type::Boolean,
            },
            Var::Param(p) => match p.kind {
                Kind::Real { .. } => Type::Real,
                Kind::Switch { .. } => Type::Boolean,
                // An Integer, not an Enumeration: libcosim and ecos ignore
                // FMI 2.0 Enumeration variables, so no master could set it.
                Kind::Mode { .. } => Type::Integer,
                Kind::Seed { .. } => Type::Integer,
            },
            Var::ParameterFile => Type::String,
        }
    }

    /// For outputs: depends on the input at the same instant.
    pub fn feedthrough(&self) -> bool {
        matches!(self, Var::Output(o) if o.feedthrough)
    }

    /// Declared range of a Real variable.
    pub fn real_range(&self) -> Option<(f64, f64)> {
        match self {
            Var::Input => Some(input_range()),
            Var::Output(Output {
                value: OutputValue::Real { range, .. },
                ..
            }) => Some(*range),
            Var::Param(p) => p.range(),
            _ => None,
        }
    }

    /// Value of a Real variable: an output from `o`, the input from `input`, a parameter from `p`.
    pub fn get_real(&self, p: &SystemParams, o: &Outputs, input: f64) -> Option<f64> {
        match self {
            Var::Input => Some(input),
            Var::Output(Output {
                value: OutputValue::Real { get, .. },
                ..
            }) => Some(get(o)),
            Var::Param(param) => param.get(p),
            _ => None,
        }
    }

    /// Declared range of an Integer variable.
    pub fn integer_range(&self) -> Option<(i32, i32)> {
        match self {
            Var::Param(p) => match p.kind {
                Kind::Mode { .. } => Some((1, ControllerMode::ALL.len() as i32)),
                Kind::Seed { max, .. } => Some((0, max.min(i32::MAX as u64) as i32)),
                _ => None,
            },
            _ => None,
        }
    }

    /// Why `value` is refused for this Integer variable, with what it
    /// accepts: the codes and their names for `controller_mode`, else the range.
    pub fn integer_refusal(&self, value: i32) -> String {
        let (min, max) = self.integer_range().unwrap_or((0, 0));
        match self {
            Var::Param(p) if matches!(p.kind, Kind::Mode { .. }) => {
                let codes = ControllerMode::ALL.map(|m| (m.code(), m.name()));
                format!(
                    "{value} is not a controller mode; the codes are {}",
                    listed_codes(&codes)
                )
            }
            _ => format!("{value} is outside its range [{min}, {max}]"),
        }
    }

    /// Integer variables.
    pub fn get_integer(&self, p: &SystemParams) -> Option<i32> {
        match self {
            Var::Param(param) => match param.kind {
                Kind::Mode { .. } => Some(p.controller.mode.code()),
                // Validation keeps the seed within the Integer range.
                Kind::Seed { .. } => Some(p.noise.seed.min(i32::MAX as u64) as i32),
                _ => None,
            },
            _ => None,
        }
    }

    /// Writes an Integer parameter; `Some(false)` for a value outside its range.
    pub fn set_integer(&self, p: &mut SystemParams, value: i32) -> Option<bool> {
        let Var::Param(param) = self else { return None };
        match param.kind {
            Kind::Mode { .. } => Some(match ControllerMode::from_code(value) {
                Some(mode) => {
                    p.controller.mode = mode;
                    true
                }
                None => false,
            }),
            Kind::Seed { .. } => Some(match u64::try_from(value) {
                Ok(seed) => {
                    p.noise.seed = seed;
                    true
                }
                Err(_) => false,
            }),
            _ => None,
        }
    }

    pub fn get_boolean(&self, p: &SystemParams, o: &Outputs) -> Option<bool> {
        match self {
            Var::Output(Output {
                value: OutputValue::Boolean(get),
                ..
            }) => Some(get(o)),
            Var::Param(param) => match (param.kind, param.effect) {
                (Kind::Switch { .. }, Some(effect)) => Some(p.plant.effects.get(effect)),
                _ => None,
            },
            _ => None,
        }
    }

    pub fn set_boolean(&self, p: &mut SystemParams, value: bool) -> Option<()> {
        match self {
            Var::Param(param) => match (param.kind, param.effect) {
                (Kind::Switch { .. }, Some(effect)) => {
                    p.plant.effects.set(effect, value);
                    Some(())
                }
                _ => None,
            },
            _ => None,
        }
    }
}

/// The refusal of a fixed parameter set while the model runs, for every model.
pub fn fixed_after_initialization(function: &str, name: &str) -> String {
    format!(
        "{function}: `{name}` is fixed after initialization; set it before fmi2ExitInitializationMode"
    )
}

/// `1 open-loop, 2 rtzrc, ...`: an enumerated Integer's codes for a message.
pub fn listed_codes(codes: &[(i32, &str)]) -> String {
    codes
        .iter()
        .map(|(code, name)| format!("{code} {name}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A unit: its name, the physical quantity its variables have (one per
/// unit, so each unit is one `SimpleType` of the model description), its SI
/// base-unit exponents (kg, m, s, A, K, rad) and the display units a
/// variable may choose (name, factor).
pub struct UnitDef {
    pub name: &'static str,
    pub quantity: &'static str,
    pub exponents: [(&'static str, i32); 6],
    pub display: &'static [(&'static str, f64)],
}

impl UnitDef {
    /// The SI exponents as XML attributes, e.g. ` kg="1" m="1" s="-2"` (FMI and SSP alike).
    pub fn base_unit_attributes(&self) -> String {
        self.exponents
            .iter()
            .filter(|(_, e)| *e != 0)
            .map(|(name, e)| format!(" {name}=\"{e}\""))
            .collect()
    }

    /// A difference of temperatures: a display unit's offset does not apply
    /// (FMI's `relativeQuantity`); every K of this model is a rise.
    pub fn relative(&self) -> bool {
        self.name == "K"
    }
}

const fn unit(
    name: &'static str,
    quantity: &'static str,
    [kg, m, s, a, k, rad]: [i32; 6],
    display: &'static [(&'static str, f64)],
) -> UnitDef {
    UnitDef {
        name,
        quantity,
        exponents: [
            ("kg", kg),
            ("m", m),
            ("s", s),
            ("A", a),
            ("K", k),
            ("rad", rad),
        ],
        display,
    }
}

/// Every unit a variable of the three models may have (a test checks that
/// none is missing); a model description declares only those its variables use.
pub const UNITS: [UnitDef; 23] = [
    unit("m", "Length", [0, 1, 0, 0, 0, 0], &[("mm", 1000.0)]),
    unit("m/s", "Velocity", [0, 1, -1, 0, 0, 0], &[("mm/s", 1000.0)]),
    unit("s", "Time", [0, 0, 1, 0, 0, 0], &[("ms", 1000.0)]),
    unit("N", "Force", [1, 1, -2, 0, 0, 0], &[]),
    unit("A", "ElectricCurrent", [0, 0, 0, 1, 0, 0], &[]),
    unit(
        "1",
        "DimensionlessRatio",
        [0, 0, 0, 0, 0, 0],
        &[("%", 100.0)],
    ),
    unit("V", "Voltage", [1, 2, -3, -1, 0, 0], &[]),
    unit("Ohm", "Resistance", [1, 2, -3, -2, 0, 0], &[]),
    unit("H", "Inductance", [1, 2, -2, -2, 0, 0], &[]),
    unit("T", "MagneticFluxDensity", [1, 0, -2, -1, 0, 0], &[]),
    unit(
        "T/A",
        "MagneticFluxDensityPerCurrent",
        [1, 0, -2, -2, 0, 0],
        &[],
    ),
    unit(
        "T/A2",
        "MagneticFluxDensityPerCurrentSquared",
        [1, 0, -2, -3, 0, 0],
        &[],
    ),
    unit("Pa.s", "DynamicViscosity", [1, -1, -1, 0, 0, 0], &[]),
    unit(
        "N/m",
        "TranslationalSpringConstant",
        [1, 0, -2, 0, 0, 0],
        &[],
    ),
    unit("kg", "Mass", [1, 0, 0, 0, 0, 0], &[]),
    unit("1/A", "ReciprocalCurrent", [0, 0, 0, -1, 0, 0], &[]),
    unit(
        "1/K",
        "LinearTemperatureCoefficient",
        [0, 0, 0, 0, -1, 0],
        &[],
    ),
    unit("K/W", "ThermalResistance", [-1, -2, 3, 0, 1, 0], &[]),
    unit("K", "TemperatureDifference", [0, 0, 0, 0, 1, 0], &[]),
    unit("J/K", "HeatCapacity", [1, 2, -2, 0, -1, 0], &[]),
    unit("1/s", "ReciprocalTime", [0, 0, -1, 0, 0, 0], &[]),
    unit("N.m", "Torque", [1, 2, -2, 0, 0, 0], &[]),
    unit(
        "rad/s",
        "AngularVelocity",
        [0, 0, -1, 0, 0, 1],
        &[("rpm", 9.549296585513721)],
    ),
];

/// The definition of the unit `name`.
pub fn unit_named(name: &str) -> Option<&'static UnitDef> {
    UNITS.iter().find(|u| u.name == name)
}

/// The definitions of the units `names`, in the order of [`UNITS`].
pub fn units_named(names: &[&str]) -> Vec<&'static UnitDef> {
    UNITS.iter().filter(|u| names.contains(&u.name)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_units_declared() {
        let mut names = std::collections::BTreeSet::new();
        for v in table() {
            assert!(names.insert(v.name().to_string()), "{} twice", v.name());
            let unit = match v {
                Var::Param(p) => p.unit(),
                Var::Output(Output {
                    value: OutputValue::Real { unit, .. },
                    ..
                }) => unit,
                _ => "m",
            };
            if v.fmi_type() == Type::Real {
                assert!(UNITS.iter().any(|u| u.name == unit), "{}: {unit}", v.name());
            }
        }
    }

    #[test]
    fn the_first_edition_ends_with_parameter_file() {
        let at = value_reference("parameter_file").unwrap() as usize;
        assert_eq!(at, 1 + FIRST_EDITION_OUTPUTS + FIRST_EDITION_PARAMS);
        assert_eq!(table()[at - 1].name(), "noise_seed");
    }
}
