//! The FMI side of a model whose variables are a short static table of
//! scalars (the bench and the driver): [`TableModel`] says what each value
//! reference reads and writes, [`Tabled`] turns it into an [`FmuModel`] with
//! the checks every variable gets (known reference, right type, finite and
//! in range, settable in this state) and its model description rows.

use std::ffi::CStr;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::component::{FmuModel, check_step_times, clamp_input, resolution_at};
use super::finite::non_finite_field;
use super::host::{Answer, Host, Machine, Refusal, refuse};
use super::types::*;
use super::variables::{Causality, Type, Variability, fixed_after_initialization, listed_codes};
use super::xml::{
    Declared, Header, escape, in_fmu, real_element, variable_rows, write_model_description,
};
use crate::params::shown;

/// A scalar value of one of the table's types.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scalar {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// The type, unit, range and start of a table variable.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    Real {
        unit: &'static str,
        display_unit: Option<&'static str>,
        min: f64,
        max: f64,
        start: f64,
    },
    Integer {
        min: i32,
        max: i32,
        start: i32,
        /// What each code in `min..=max` means, for an enumerated Integer.
        names: Option<fn(i32) -> Option<&'static str>>,
    },
    Boolean {
        start: bool,
    },
}

/// One variable of a table model; its value reference is its position.
pub struct TableVar {
    pub name: &'static str,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub kind: Kind,
}

/// A Real row of a table: name, causality, variability, unit, min, max, start, description.
macro_rules! real {
    ($name:literal, $causality:ident, $variability:ident, $unit:literal, $min:expr, $max:expr, $start:expr, $description:literal) => {
        $crate::fmi::table_model::TableVar {
            name: $name,
            description: $description,
            causality: $crate::fmi::variables::Causality::$causality,
            variability: $crate::fmi::variables::Variability::$variability,
            kind: $crate::fmi::table_model::Kind::Real {
                unit: $unit,
                display_unit: None,
                min: $min,
                max: $max,
                start: $start,
            },
        }
    };
}
pub(crate) use real;

/// Declares a table model's variables once, in value-reference order: the
/// table `VARIABLES` and `Vr`, the variables by name (`Vr::of(vr)`), so a
/// model reads and writes them by name in a match that names every one.
/// The table is made on first use, so a row's texts may be composed.
macro_rules! table_variables {
    ($($Vr:ident => $row:expr),+ $(,)?) => {
        /// A variable of the table by name; its value reference is its position.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Vr {
            $($Vr,)+
        }

        impl Vr {
            const ALL: [Vr; [$(stringify!($Vr)),+].len()] = [$(Vr::$Vr),+];

            /// The variable at a value reference the table has checked.
            fn of(vr: usize) -> Vr {
                Vr::ALL[vr]
            }
        }

        /// The variables in value-reference order.
        pub static VARIABLES: ::std::sync::LazyLock<[TableVar; [$(stringify!($Vr)),+].len()]> =
            ::std::sync::LazyLock::new(|| [$($row),+]);
    };
}
pub(crate) use table_variables;

/// What a table model provides; its physics lives in a module that knows nothing of FMI.
pub trait TableModel: Clone + Serialize + DeserializeOwned + Send + Default + 'static {
    /// The table, in value-reference order ([`table_variables!`]).
    fn variables() -> &'static [TableVar];
    fn guid() -> &'static str;
    /// The value of variable `vr` now.
    fn read(&self, vr: usize) -> Scalar;
    /// Writes an input or parameter, already checked against its range and type.
    fn write(&mut self, vr: usize, value: Scalar);
    /// The model's time, s.
    fn time(&self) -> f64;
    /// Sets the clock (`fmi2SetupExperiment`'s startTime).
    fn set_time(&mut self, t: f64);
    /// The longest step the model does in bounded work, s.
    fn max_step(&self) -> f64;
    fn step(&mut self, h: f64);
    /// The checks a deserialized state gets: a state this model can be in.
    fn check(&self) -> Result<(), String>;
    /// What has ended once nothing is left to simulate (FMI's fmi2Terminated).
    fn ended(&self) -> Option<&'static str> {
        None
    }
}

/// A table model as an FMU model: the model plus the experiment's end.
#[derive(Clone, Default, Serialize, Deserialize)]
pub struct Tabled<M> {
    pub model: M,
    stop_time: Option<f64>,
    /// The last input was clamped to its range (its message is logged).
    #[serde(skip)]
    input_clamped: bool,
}

fn variable<M: TableModel>(function: &str, vr: u32) -> Result<&'static TableVar, Refusal> {
    M::variables().get(vr as usize).ok_or_else(|| {
        Refusal(format!(
            "{function}: unknown value reference {vr} (the FMU has 0..{})",
            M::variables().len() - 1
        ))
    })
}

fn type_of(kind: &Kind) -> Type {
    match kind {
        Kind::Real { .. } => Type::Real,
        Kind::Integer { .. } => Type::Integer,
        Kind::Boolean { .. } => Type::Boolean,
    }
}

impl<M: TableModel> Tabled<M> {
    fn get(
        &self,
        function: &str,
        vrs: &[u32],
        mut put: impl FnMut(usize, Scalar) -> bool,
    ) -> Answer {
        for (k, &vr) in vrs.iter().enumerate() {
            let var = variable::<M>(function, vr)?;
            if !put(k, self.model.read(vr as usize)) {
                return refuse(format!(
                    "{function}: variable `{}` (value reference {vr}) is of type {:?}",
                    var.name,
                    type_of(&var.kind)
                ));
            }
        }
        Ok(fmi2OK)
    }

    /// Checks every value first, then writes them all: a refused call
    /// changes nothing. Inputs outside their range are clamped (`clamp_input`).
    fn set(&mut self, host: &mut Host, function: &str, vrs: &[u32], values: &[Scalar]) -> Answer {
        for (&vr, &value) in vrs.iter().zip(values) {
            let var = variable::<M>(function, vr)?;
            check_settable(host.machine, function, var)?;
            check_value(function, var, value, var.causality == Causality::Input)?;
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            let var = &M::variables()[vr as usize];
            let value = match (var.causality, var.kind, value) {
                (Causality::Input, Kind::Real { min, max, .. }, Scalar::Real(v)) => {
                    let clamped = &mut self.input_clamped;
                    Scalar::Real(clamp_input(host, var.name, v, (min, max), clamped))
                }
                _ => value,
            };
            self.model.write(vr as usize, value);
        }
        Ok(fmi2OK)
    }

    /// The first variable whose value is not finite or outside its declared range.
    fn out_of_range(model: &M) -> Result<(), Refusal> {
        for (vr, var) in M::variables().iter().enumerate() {
            check_value("state", var, model.read(vr), false)?;
        }
        Ok(())
    }
}

/// Inputs always; fixed parameters before the end of initialization; outputs never.
fn check_settable(machine: Machine, function: &str, var: &TableVar) -> Result<(), Refusal> {
    match (var.causality, var.variability) {
        (Causality::Output, _) => refuse(format!(
            "{function}: `{}` is an output and cannot be set",
            var.name
        )),
        (Causality::Parameter, Variability::Fixed) if machine == Machine::StepComplete => {
            refuse(fixed_after_initialization(function, var.name))
        }
        _ => Ok(()),
    }
}

/// A value of the variable's type, finite, and in its range unless it is
/// `clamped` there (an input).
fn check_value(
    function: &str,
    var: &TableVar,
    value: Scalar,
    clamped: bool,
) -> Result<(), Refusal> {
    let name = var.name;
    match (var.kind, value) {
        (Kind::Real { .. }, Scalar::Real(v)) if !v.is_finite() => refuse(format!(
            "{function}: `{name}` = {} is not a finite number",
            shown(v)
        )),
        (Kind::Real { min, max, .. }, Scalar::Real(v)) if !clamped && !(min..=max).contains(&v) => {
            refuse(format!(
                "{function}: `{name}` = {} is outside its range [{}, {}]",
                shown(v),
                shown(min),
                shown(max)
            ))
        }
        (
            Kind::Integer {
                min, max, names, ..
            },
            Scalar::Integer(v),
        ) if !(min..=max).contains(&v) => {
            refuse(integer_refusal(function, name, v, (min, max), names))
        }
        (Kind::Real { .. }, Scalar::Real(_))
        | (Kind::Integer { .. }, Scalar::Integer(_))
        | (Kind::Boolean { .. }, Scalar::Boolean(_)) => Ok(()),
        _ => refuse(format!(
            "{function}: variable `{name}` is of type {:?}",
            type_of(&var.kind)
        )),
    }
}

/// An Integer outside `min..=max`: with the codes and their names for an
/// enumerated one (a master's user needs them), else with the range.
fn integer_refusal(
    function: &str,
    name: &str,
    v: i32,
    (min, max): (i32, i32),
    names: Option<fn(i32) -> Option<&'static str>>,
) -> String {
    match names {
        Some(names) => {
            let codes: Vec<(i32, &str)> =
                (min..=max).map(|c| (c, names(c).unwrap_or("?"))).collect();
            format!(
                "{function}: `{name}` = {v} is not one of its codes; the codes are {}",
                listed_codes(&codes)
            )
        }
        None => format!("{function}: `{name}` = {v} is outside its range [{min}, {max}]"),
    }
}

impl<M: TableModel> FmuModel for Tabled<M> {
    type Snapshot = (Machine, Tabled<M>);

    fn guid() -> &'static str {
        M::guid()
    }

    fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) {
        self.model.set_time(start_time);
        self.stop_time = stop_time;
    }

    fn exit_initialization_mode(&mut self) -> Result<(), Refusal> {
        Ok(())
    }

    fn reset(&mut self) {
        *self = Self::default();
    }

    fn get_real(&mut self, _: &mut Host, vrs: &[u32], out: &mut [f64]) -> Answer {
        self.get("fmi2GetReal", vrs, |k, v| match v {
            Scalar::Real(x) => {
                out[k] = x;
                true
            }
            _ => false,
        })
    }

    fn get_integer(&mut self, _: &mut Host, vrs: &[u32], out: &mut [i32]) -> Answer {
        self.get("fmi2GetInteger", vrs, |k, v| match v {
            Scalar::Integer(x) => {
                out[k] = x;
                true
            }
            _ => false,
        })
    }

    fn get_boolean(&mut self, _: &mut Host, vrs: &[u32], out: &mut [bool]) -> Answer {
        self.get("fmi2GetBoolean", vrs, |k, v| match v {
            Scalar::Boolean(x) => {
                out[k] = x;
                true
            }
            _ => false,
        })
    }

    fn get_string(&mut self, _: &mut Host, vrs: &[u32], _: &mut [fmi2String]) -> Answer {
        no_strings::<M>("fmi2GetString", vrs)
    }

    fn set_real(&mut self, host: &mut Host, vrs: &[u32], values: &[f64]) -> Answer {
        let values: Vec<Scalar> = values.iter().map(|&v| Scalar::Real(v)).collect();
        self.set(host, "fmi2SetReal", vrs, &values)
    }

    fn set_integer(&mut self, host: &mut Host, vrs: &[u32], values: &[i32]) -> Answer {
        let values: Vec<Scalar> = values.iter().map(|&v| Scalar::Integer(v)).collect();
        self.set(host, "fmi2SetInteger", vrs, &values)
    }

    fn set_boolean(&mut self, host: &mut Host, vrs: &[u32], values: &[bool]) -> Answer {
        let values: Vec<Scalar> = values.iter().map(|&v| Scalar::Boolean(v)).collect();
        self.set(host, "fmi2SetBoolean", vrs, &values)
    }

    fn set_string(&mut self, _: &mut Host, vrs: &[u32], _: &[Option<&CStr>]) -> Answer {
        no_strings::<M>("fmi2SetString", vrs)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Answer {
        let h = check_step_times(self.model.time(), t, h, self.stop_time)?;
        let max = self.model.max_step();
        if h > max {
            return refuse(format!(
                "fmi2DoStep: communicationStepSize = {} s is longer than the {} s this model steps in bounded work: split it",
                shown(h),
                shown(max)
            ));
        }
        self.model.step(h);
        // Never fmi2OK with a value the model description rules out.
        Self::out_of_range(&self.model).map_err(|Refusal(m)| {
            Refusal(format!(
                "fmi2DoStep: the model left its declared ranges: {m}"
            ))
        })?;
        Ok(fmi2OK)
    }

    fn time(&self) -> f64 {
        self.model.time()
    }

    fn ended(&self) -> Option<&'static str> {
        self.model.ended()
    }

    fn snapshot(&self, machine: Machine) -> Self::Snapshot {
        (machine, self.clone())
    }

    fn restore(&mut self, snapshot: &Self::Snapshot) -> Machine {
        *self = snapshot.1.clone();
        snapshot.0
    }

    /// Every number finite, every variable in its declared range, the
    /// time by `stopTime`, and what the model itself requires.
    fn check(snapshot: &Self::Snapshot) -> Result<(), String> {
        if let Some(field) = non_finite_field(snapshot) {
            return Err(format!("`{field}` is not a finite number"));
        }
        let Tabled {
            model, stop_time, ..
        } = &snapshot.1;
        Self::out_of_range(model).map_err(|Refusal(m)| m)?;
        if stop_time.is_some_and(|stop| model.time() > stop + resolution_at(stop)) {
            return Err("its time is past its stopTime".into());
        }
        model.check()
    }
}

fn no_strings<M: TableModel>(function: &str, vrs: &[u32]) -> Answer {
    match vrs.first() {
        None => Ok(fmi2OK),
        Some(&vr) => {
            let var = variable::<M>(function, vr)?;
            refuse(format!(
                "{function}: variable `{}` (value reference {vr}) is of type {:?}",
                var.name,
                type_of(&var.kind)
            ))
        }
    }
}

/// The table as model description rows.
pub fn declared(vars: &[TableVar]) -> Vec<Declared> {
    vars.iter().map(declared_row).collect()
}

fn declared_row(v: &TableVar) -> Declared {
    let is_output = v.causality == Causality::Output;
    // FMI 2.0 forbids a start value with initial = calculated (outputs).
    let start = |s: String| {
        if is_output {
            String::new()
        } else {
            format!(" start=\"{s}\"")
        }
    };
    let (type_element, unit, display_unit, shown_start, shown_range) = match v.kind {
        Kind::Real {
            unit,
            display_unit,
            min,
            max,
            start: s,
        } => (
            real_element(unit, display_unit, &start(format!("{s}")), min, max),
            unit,
            display_unit,
            format!("{s}"),
            format!("{min} … {max}"),
        ),
        Kind::Integer {
            min, max, start: s, ..
        } => (
            format!(
                "<Integer{} min=\"{min}\" max=\"{max}\"/>",
                start(s.to_string())
            ),
            "",
            None,
            s.to_string(),
            format!("{min} … {max}"),
        ),
        Kind::Boolean { start: s } => (
            format!("<Boolean{}/>", start(s.to_string())),
            "",
            None,
            s.to_string(),
            String::new(),
        ),
    };
    Declared {
        name: v.name.into(),
        description: in_fmu(v.description),
        causality: v.causality,
        variability: v.variability,
        fmi_type: type_of(&v.kind),
        type_element,
        feedthrough: false,
        unit: unit.into(),
        display_unit,
        shown_start: if is_output {
            "(calculated)".into()
        } else {
            shown_start
        },
        shown_range,
    }
}

/// `model_description_xml()` and `guid()` of a table model's module, generated once.
macro_rules! texts_of {
    ($header:expr, $variables:expr) => {
        static TEXTS: std::sync::LazyLock<(String, String)> = std::sync::LazyLock::new(|| {
            $crate::fmi::table_model::model_description(&$header, &$variables[..])
        });

        pub fn model_description_xml() -> &'static str {
            &TEXTS.0
        }

        pub fn guid() -> &'static str {
            &TEXTS.1
        }
    };
}
pub(crate) use texts_of;

/// The model description and GUID of a table model.
pub fn model_description(header: &Header, vars: &[TableVar]) -> (String, String) {
    write_model_description(header, env!("CARGO_PKG_VERSION"), &declared(vars))
}

/// The documentation page of a table model: `about` is its own HTML section.
pub fn documentation(header: &Header, vars: &[TableVar], guid: &str, about: &str) -> String {
    include_str!("../../fmu/documentation/model.html")
        .replace("@NAME@", header.name)
        .replace("@TITLE@", header.title)
        .replace("@DESCRIPTION@", &escape(header.description))
        .replace("@VERSION@", env!("CARGO_PKG_VERSION"))
        .replace("@GUID@", guid)
        .replace("@ABOUT@", about)
        .replace("@VARIABLES@", &variable_rows(&declared(vars)))
}
