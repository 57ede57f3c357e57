//! The parameter registry: every parameter of [`SystemParams`] declared once,
//! with its one name (parameter files, command line, JSON and FMU alike),
//! where it sits in the struct tree, its unit, default,
//! accepted (physical) range, fit bounds, tunability, the effect it belongs
//! to and its description.
//!
//! Everything else is derived from this table: `SystemParams::default()`,
//! `SystemParams::validate`, the effects catalogue's parameter lists, the
//! FMU's parameter variables (names, start values, ranges, getters and
//! setters), the parameter file's defaults and the measurement workflow's fit
//! specs. The order is the FMU's value-reference order: append new entries
//! at the end.

use std::sync::LazyLock;

use serde_json::Value;

use super::SystemParams;
use crate::controller::mode::ControllerMode;
use crate::effects::Effect;

/// How the optimiser moves a fitted parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transform {
    /// θ = x (may cross zero).
    Linear,
    /// θ = exp(x): stays positive, steps are relative.
    Log,
}

/// Fit bounds of a parameter a measurement can identify (inside its range).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    pub transform: Transform,
    /// Typical magnitude: finite-difference steps and detectability tests use it.
    pub scale: f64,
    pub lower: f64,
    pub upper: f64,
}

/// Where a real parameter lives in [`SystemParams`].
#[derive(Clone, Copy)]
pub struct Field {
    pub get: fn(&SystemParams) -> f64,
    pub set: fn(&mut SystemParams, f64),
}

/// What kind of value a parameter holds.
#[derive(Clone, Copy)]
pub enum Kind {
    Real {
        unit: &'static str,
        /// Unit a tool shows by default (e.g. mm for m).
        display_unit: Option<&'static str>,
        default: f64,
        /// Accepted values, inclusive: every path into the model checks it.
        range: (f64, f64),
        /// Values a rig like the paper's plausibly has, inside `range`: the
        /// measurement workflow moves a candidate effect over it before it says
        /// "the data cannot tell", and warns about fitted values outside it.
        plausible: Option<(f64, f64)>,
        fit: Option<Fit>,
        field: Field,
    },
    /// The on/off switch of the parameter's effect.
    Switch { default: bool },
    /// The controller mode.
    Mode { default: ControllerMode },
    /// The seed of the virtual rig's random generator.
    Seed { default: u64, max: u64 },
}

/// One parameter.
pub struct Param {
    /// Its one name: in parameter files, on the command line, in JSON output
    /// and as the FMU variable, e.g. `spring_stiffness`.
    pub name: String,
    /// Where the value sits in [`SystemParams`], e.g. `plant.spring.stiffness`
    /// (the serde tree; parameter files of version 1 used it as the name).
    pub location: String,
    /// Position in [`registry`] (the FMU's value-reference order of parameters).
    pub index: usize,
    pub kind: Kind,
    /// May change between communication steps of a running simulation.
    pub tunable: bool,
    /// The effect it belongs to (its switch, or one of its magnitudes).
    pub effect: Option<Effect>,
    pub description: String,
}

impl std::fmt::Debug for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Param({})", self.name)
    }
}

impl Param {
    /// The value of a real parameter in `p`.
    pub fn get(&self, p: &SystemParams) -> Option<f64> {
        match self.kind {
            Kind::Real { field, .. } => Some((field.get)(p)),
            _ => None,
        }
    }

    /// Writes a real parameter into `p`; false if it is not a real parameter.
    pub fn set(&self, p: &mut SystemParams, value: f64) -> bool {
        match self.kind {
            Kind::Real { field, .. } => {
                (field.set)(p, value);
                true
            }
            _ => false,
        }
    }

    pub fn unit(&self) -> &'static str {
        match self.kind {
            Kind::Real { unit, .. } => unit,
            _ => "",
        }
    }

    pub fn range(&self) -> Option<(f64, f64)> {
        match self.kind {
            Kind::Real { range, .. } => Some(range),
            _ => None,
        }
    }

    pub fn fit(&self) -> Option<Fit> {
        match self.kind {
            Kind::Real { fit, .. } => fit,
            _ => None,
        }
    }

    /// The plausible values of a real parameter, if declared.
    pub fn plausible(&self) -> Option<(f64, f64)> {
        match self.kind {
            Kind::Real { plausible, .. } => plausible,
            _ => None,
        }
    }

    /// The value this parameter has in `p`, whatever its kind.
    pub fn value(&self, p: &SystemParams) -> ParamValue {
        match self.kind {
            Kind::Real { field, .. } => ParamValue::Real((field.get)(p)),
            Kind::Switch { .. } => ParamValue::Switch(p.plant.effects.get(self.switched())),
            Kind::Mode { .. } => ParamValue::Mode(p.controller.mode),
            Kind::Seed { .. } => ParamValue::Seed(p.noise.seed),
        }
    }

    /// Writes `value` into `p`; an error if it is of another kind (unchecked
    /// against the range: [`SystemParams::validate`] does that).
    pub fn set_value(&self, p: &mut SystemParams, value: ParamValue) -> Result<(), String> {
        match (self.kind, value) {
            (Kind::Real { field, .. }, ParamValue::Real(v)) => (field.set)(p, v),
            (Kind::Switch { .. }, ParamValue::Switch(on)) => {
                p.plant.effects.set(self.switched(), on)
            }
            (Kind::Mode { .. }, ParamValue::Mode(mode)) => p.controller.mode = mode,
            (Kind::Seed { .. }, ParamValue::Seed(seed)) => p.noise.seed = seed,
            _ => return Err(format!("`{}` takes {}", self.name, self.kind_text())),
        }
        Ok(())
    }

    /// Copies this parameter's value from `from` into `to`.
    pub fn copy(&self, from: &SystemParams, to: &mut SystemParams) {
        self.set_value(to, self.value(from))
            .expect("a value has its own parameter's kind");
    }

    /// What a value of this parameter is, for messages and listings.
    pub fn kind_text(&self) -> String {
        match self.kind {
            Kind::Real { unit, .. } => format!("a number in {unit}"),
            Kind::Switch { .. } => "true or false".into(),
            Kind::Mode { .. } => format!(
                "a controller mode ({})",
                ControllerMode::ALL.map(|m| m.name()).join(", ")
            ),
            Kind::Seed { max, .. } => format!("an integer in [0, {max}]"),
        }
    }

    /// The effect a switch turns on.
    fn switched(&self) -> Effect {
        self.effect.expect("a switch belongs to its effect")
    }

    /// The default value.
    pub fn default_value(&self) -> ParamValue {
        match self.kind {
            Kind::Real { default, .. } => ParamValue::Real(default),
            Kind::Switch { default } => ParamValue::Switch(default),
            Kind::Mode { default } => ParamValue::Mode(default),
            Kind::Seed { default, .. } => ParamValue::Seed(default),
        }
    }

    /// Checks the value this parameter has in `p` against its range; the
    /// message is formatted only when the check fails (instantiation and
    /// state loading check every parameter).
    pub fn check(&self, p: &SystemParams) -> Result<(), super::ParamError> {
        let (value, ok) = match self.kind {
            Kind::Real { field, range, .. } => {
                let v = (field.get)(p);
                (v, v.is_finite() && range.0 <= v && v <= range.1)
            }
            Kind::Seed { max, .. } => (p.noise.seed as f64, p.noise.seed <= max),
            Kind::Switch { .. } | Kind::Mode { .. } => return Ok(()),
        };
        if ok {
            return Ok(());
        }
        let reason = match self.kind {
            Kind::Real { range, .. } => format!("must be in [{}, {}]", range.0, range.1),
            Kind::Seed { max, .. } => format!("must be in [0, {max}]"),
            Kind::Switch { .. } | Kind::Mode { .. } => unreachable!("always valid"),
        };
        Err(super::ParamError {
            name: self.name.clone(),
            value,
            reason,
        })
    }
}

/// A parameter's value, of whichever kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamValue {
    Real(f64),
    Switch(bool),
    Mode(ControllerMode),
    Seed(u64),
}

impl ParamValue {
    /// As written in parameter files and JSON output: a number, a boolean or a mode's name.
    pub fn to_json(self) -> Value {
        match self {
            ParamValue::Real(v) => Value::from(v),
            ParamValue::Switch(on) => Value::from(on),
            ParamValue::Mode(mode) => Value::from(mode.name()),
            ParamValue::Seed(seed) => Value::from(seed),
        }
    }

    /// Reads `json` as a value of `param`; the error says what was expected.
    pub fn from_json(param: &Param, json: &Value) -> Result<Self, String> {
        let wrong = || format!("`{}` = {json} is not {}", param.name, param.kind_text());
        match param.kind {
            Kind::Real { .. } => json.as_f64().map(ParamValue::Real),
            Kind::Switch { .. } => json.as_bool().map(ParamValue::Switch),
            Kind::Mode { .. } => (json.as_str())
                .and_then(ControllerMode::from_name)
                .map(ParamValue::Mode),
            Kind::Seed { .. } => json.as_u64().map(ParamValue::Seed),
        }
        .ok_or_else(wrong)
    }
}

/// Every parameter, in the FMU's value-reference order.
pub fn registry() -> &'static [Param] {
    static REGISTRY: LazyLock<Vec<Param>> = LazyLock::new(build);
    &REGISTRY
}

/// A parameter by its name (`spring_stiffness`).
pub fn find(name: &str) -> Option<&'static Param> {
    registry().iter().find(|p| p.name == name.trim())
}

/// A parameter by its name, or an error that says what was probably meant:
/// the new name of a version-1 location (`plant.spring.stiffness`) or the
/// closest name.
pub fn lookup(name: &str) -> Result<&'static Param, String> {
    if let Some(p) = find(name) {
        return Ok(p);
    }
    let name = name.trim();
    if let Some(p) = registry().iter().find(|p| p.location == name) {
        return Err(format!(
            "unknown parameter `{name}`: it is called `{}` now (`mrpedal params` lists every name)",
            p.name
        ));
    }
    let closest = registry()
        .iter()
        .map(|p| (strsim::jaro_winkler(name, &p.name), p))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .filter(|(score, _)| *score > 0.85);
    Err(match closest {
        Some((_, p)) => format!("unknown parameter `{name}`; did you mean `{}`?", p.name),
        None => format!("unknown parameter `{name}` (`mrpedal params` lists every name)"),
    })
}

/// A parameter by where it sits in [`SystemParams`] (`plant.spring.stiffness`).
pub fn at(location: &str) -> &'static Param {
    (registry().iter().find(|p| p.location == location))
        .unwrap_or_else(|| panic!("the registry declares `{location}`"))
}

/// The parameters of an effect (its switch excluded), in registry order.
pub fn effect_parameters(effect: Effect) -> impl Iterator<Item = &'static Param> {
    registry()
        .iter()
        .filter(move |p| p.effect == Some(effect) && matches!(p.kind, Kind::Real { .. }))
}

/// The default parameter tree: `SystemParams::default()` deserializes it,
/// a parameter file is merged over it.
pub(super) fn default_tree() -> &'static Value {
    static TREE: LazyLock<Value> = LazyLock::new(|| {
        let mut tree = Value::Object(Default::default());
        for p in registry() {
            insert(&mut tree, &p.location, p.default_value().to_json());
        }
        tree
    });
    &TREE
}

/// Puts `value` at a dotted path with optional `[k]` indices.
fn insert(tree: &mut Value, path: &str, value: Value) {
    let mut node = tree;
    for segment in path.split('.') {
        let (key, index) = match segment.split_once('[') {
            Some((key, rest)) => (key, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (segment, None),
        };
        let object = node.as_object_mut().expect("registry paths form a tree");
        node = object.entry(key).or_insert(match index {
            Some(_) => Value::Array(Vec::new()),
            None => Value::Object(Default::default()),
        });
        if let Some(k) = index {
            let array = node.as_array_mut().expect("an indexed path is an array");
            if array.len() <= k {
                array.resize(k + 1, Value::Null);
            }
            node = &mut array[k];
        }
    }
    *node = value;
}

/// `field!(plant.spring.stiffness)`: the path and the accessors of a field.
macro_rules! field {
    ($($segment:tt)+) => {
        (
            stringify!($($segment)+),
            Field {
                get: |p| p.$($segment)+,
                set: |p, v| p.$($segment)+ = v,
            },
        )
    };
}

/// The unit a tool shows by default for a quantity in `unit`: millimetres
/// and milliseconds read better on a pedal.
pub fn display_unit(unit: &str) -> Option<&'static str> {
    match unit {
        "m" => Some("mm"),
        "m/s" => Some("mm/s"),
        "s" => Some("ms"),
        _ => None,
    }
}

/// A real parameter called `name`, stored at `location`.
fn real(
    (location, field): (&str, Field),
    name: &str,
    unit: &'static str,
    default: f64,
    range: (f64, f64),
    description: &str,
) -> Param {
    Param {
        name: name.to_string(),
        location: location.to_string(),
        index: 0,
        kind: Kind::Real {
            unit,
            display_unit: display_unit(unit),
            default,
            range,
            plausible: None,
            fit: None,
            field,
        },
        tunable: false,
        effect: None,
        description: description.to_string(),
    }
}

impl Param {
    fn tunable(mut self) -> Self {
        self.tunable = true;
        self
    }

    fn of(mut self, effect: Effect) -> Self {
        self.effect = Some(effect);
        self
    }

    fn plausible_within(mut self, lower: f64, upper: f64) -> Self {
        if let Kind::Real {
            ref mut plausible, ..
        } = self.kind
        {
            *plausible = Some((lower, upper));
        }
        self
    }

    fn fitted(mut self, transform: Transform, scale: f64, (lower, upper): (f64, f64)) -> Self {
        if let Kind::Real { ref mut fit, .. } = self.kind {
            *fit = Some(Fit {
                transform,
                scale,
                lower,
                upper,
            });
        }
        self
    }
}

fn switch(effect: Effect, default: bool) -> Param {
    Param {
        name: format!("enable_{}", effect.name()),
        location: format!("plant.effects.{}", effect.name()),
        index: 0,
        kind: Kind::Switch { default },
        tunable: false,
        effect: Some(effect),
        description: format!("switch on: {}", effect.description()),
    }
}

/// The BPCC table of the paper's Fig. 6 as the controller's default (docs/model.md §7).
const BPCC_DISPLACEMENT_MM: [f64; 11] = [
    0.0, 10.0, 20.0, 40.0, 60.0, 70.0, 80.0, 90.0, 100.0, 110.0, 120.0,
];
const BPCC_FORCE_N: [f64; 11] = [
    10.0, 20.0, 30.0, 55.0, 90.0, 120.0, 170.0, 235.0, 310.0, 400.0, 500.0,
];

/// Const-generic accessors so each breakpoint has a plain `fn` pointer.
fn bpcc_entries() -> Vec<Param> {
    fn displacement<const K: usize>() -> Field {
        Field {
            get: |p| p.controller.bpcc.displacement[K],
            set: |p, v| p.controller.bpcc.displacement[K] = v,
        }
    }
    fn force<const K: usize>() -> Field {
        Field {
            get: |p| p.controller.bpcc.force[K],
            set: |p, v| p.controller.bpcc.force[K] = v,
        }
    }
    macro_rules! fields {
        ($f:ident: $($k:literal)+) => { [$($f::<$k>()),+] };
    }
    let displacements = fields!(displacement: 0 1 2 3 4 5 6 7 8 9 10);
    let forces = fields!(force: 0 1 2 3 4 5 6 7 8 9 10);
    let mut out = Vec::new();
    for (k, field) in displacements.into_iter().enumerate() {
        out.push(
            real(
                (&format!("controller.bpcc.displacement[{k}]"), field),
                &format!("bpcc_displacement_{k}"),
                "m",
                BPCC_DISPLACEMENT_MM[k] * 1.0e-3,
                (-1.0, 1.0),
                "BPCC breakpoint: pedal displacement (strictly increasing over the table)",
            )
            .tunable(),
        );
    }
    for (k, field) in forces.into_iter().enumerate() {
        out.push(real(
            (&format!("controller.bpcc.force[{k}]"), field),
            &format!("bpcc_force_{k}"),
            "N",
            BPCC_FORCE_N[k],
            // A foot pushes, and 2000 N is beyond any driver; Eq. 14 maps it to 25 A.
            (0.0, 2000.0),
            "BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)",
        ).tunable());
    }
    out
}

fn build() -> Vec<Param> {
    let mut r = vec![Param {
        name: "controller_mode".into(),
        location: "controller.mode".into(),
        index: 0,
        kind: Kind::Mode {
            default: ControllerMode::Rtzrc,
        },
        tunable: false,
        effect: None,
        description: format!(
            "which controller runs: {} (docs/model.md §6)",
            ControllerMode::ALL
                .map(|m| format!("{} {}", m.code(), m.name()))
                .join(", ")
        ),
    }];
    r.extend(controller_timing());
    r.extend(bpcc_entries());
    r.extend(controller_hardware());
    r.extend(plant_core());
    r.extend(Effect::ALL.map(|e| switch(e, e != Effect::Thermal)));
    r.extend(effect_magnitudes());
    r.extend(rig_noise());
    r.extend(pedal_return_and_contact());
    r.extend(sensor_faults());
    // The rtzrc-learned-map mode's tuning, appended so that earlier value references stay.
    r.extend(learned_map_entries());
    for (index, p) in r.iter_mut().enumerate() {
        p.index = index;
    }
    r
}

fn controller_timing() -> Vec<Param> {
    vec![
        real(
            field!(controller.pwm_period),
            "pwm_period",
            "s",
            0.020,
            (1.0e-4, 1.0),
            "PWM period = control period (control updates at n*pwm_period exactly)",
        ),
        real(
            field!(controller.tracking_time),
            "tracking_time",
            "s",
            0.020,
            (1.0e-4, 10.0),
            "current-tracking time tau1 of Eq. 11-12",
        )
        .tunable(),
        real(
            field!(controller.rtz_deadband),
            "rtz_deadband",
            "m/s",
            0.0,
            (0.0, 1.0),
            "RTZ dead band on the velocity estimate: xi = 1 while v >= -deadband",
        )
        .tunable(),
        real(
            field!(controller.pid.kp),
            "pid_kp",
            "1",
            1.0,
            (-1.0e6, 1.0e6),
            "proportional gain of the pid mode (current command per current error)",
        )
        .tunable(),
        real(
            field!(controller.pid.ki),
            "pid_ki",
            "1/s",
            10.0,
            (-1.0e6, 1.0e6),
            "integral gain of the pid mode",
        )
        .tunable(),
        real(
            field!(controller.pid.kd),
            "pid_kd",
            "s",
            0.0,
            (-1.0e6, 1.0e6),
            "derivative gain of the pid mode",
        )
        .tunable(),
    ]
}

fn controller_hardware() -> Vec<Param> {
    vec![
        real(
            field!(controller.nominal_coil.supply_voltage),
            "controller_supply_voltage",
            "V",
            24.0,
            (1.0e-3, 1.0e4),
            "supply voltage U of the controller's nominal coil model (Eq. 12-13, d = I*R/U)",
        ),
        real(
            field!(controller.nominal_coil.resistance),
            "controller_coil_resistance",
            "Ohm",
            10.0,
            (1.0e-3, 1.0e4),
            "coil resistance R of the controller's nominal coil model",
        ),
        real(
            field!(controller.nominal_coil.inductance),
            "controller_coil_inductance",
            "H",
            0.9,
            (1.0e-6, 1.0e3),
            "coil inductance L of the controller's nominal coil model (tau = L/R)",
        ),
        real(
            field!(controller.encoder_counts_per_rev),
            "encoder_counts_per_rev",
            "1",
            10_000.0,
            (0.0, 1.0e9),
            "encoder counts per pedal-shaft revolution after quadrature; 0 = ideal encoder, else at least 1 (values in (0, 1) are refused)",
        ),
        real(
            field!(controller.brake_demand.start),
            "brake_demand_start",
            "m",
            0.020,
            (0.0, 1.0),
            "pedal displacement where the brake demand starts (end of the pedal clearance)",
        ),
        real(
            field!(controller.brake_demand.full),
            "brake_demand_full",
            "m",
            0.120,
            (1.0e-6, 1.0),
            "pedal displacement of full brake demand; greater than brake_demand_start",
        ),
    ]
}

/// Geometry, damper and coil. Like the other lists here, a table of
/// declarations, one entry per parameter: it is as long as the model has parameters.
fn plant_core() -> Vec<Param> {
    vec![
        real(
            field!(plant.kinematics.pedal_arm),
            "pedal_arm",
            "m",
            0.150,
            (1.0e-3, 10.0),
            "pedal arm r from the shaft to the force point (Eq. 1-2)",
        ),
        real(
            field!(plant.kinematics.gear_ratio),
            "gear_ratio",
            "1",
            4.0,
            (1.0e-3, 1.0e3),
            "gear ratio i between pedal shaft and damper shaft (Eq. 1-2)",
        ),
        real(
            field!(plant.kinematics.max_displacement),
            "max_displacement",
            "m",
            0.120,
            (1.0e-3, 10.0),
            "full stroke of the pedal at the force point",
        ),
        real(
            field!(plant.damper.inner_radius),
            "damper_inner_radius",
            "m",
            0.0200,
            (0.0, 10.0),
            "effective inner radius R1 of the MR damper working gap (Eq. 3)",
        ),
        real(
            field!(plant.damper.outer_radius),
            "damper_outer_radius",
            "m",
            0.0553,
            (1.0e-6, 10.0),
            "effective outer radius R2 of the MR damper working gap (Eq. 3); greater than damper_inner_radius, and the largest yield force (through the force sensor's gain and offset) within the 1e9 N of pedal_force",
        ),
        real(
            field!(plant.damper.gap),
            "damper_gap",
            "m",
            0.0010,
            (1.0e-7, 1.0),
            "working gap thickness h (Eq. 3)",
        ),
        // B(I) is fitted with hysteresis on (friction, spring and its preload
        // included) so that the static ascending force stays within ±4.1 % of
        // the inverse of Eq. 14 over 0.2–1.1 A and gives 552 N at 1.1 A:
        // about 0.35 T/A (docs/model.md §2).
        real(
            field!(plant.damper.flux_saturation),
            "flux_saturation",
            "T",
            1.6,
            (1.0e-6, 100.0),
            "saturation flux density B_sat of B(I) = B_sat*tanh((a*I + b*I^2)/B_sat)",
        ),
        real(
            field!(plant.damper.flux_linear),
            "flux_linear",
            "T/A",
            0.338_38,
            (0.0, 100.0),
            "linear coefficient a of B(I)",
        ),
        real(
            field!(plant.damper.flux_quadratic),
            "flux_quadratic",
            "T/A2",
            0.041_703,
            (0.0, 100.0),
            "quadratic coefficient b of B(I)",
        ),
        real(
            field!(plant.damper.flux_eq4_limit),
            "flux_eq4_limit",
            "T",
            1.0,
            (1.0e-6, 100.0),
            "upper end of Eq. 4's validity: the flux density used in Eq. 4 is clamped here",
        ),
        real(
            field!(plant.damper.preyield_displacement),
            "preyield_displacement",
            "m",
            0.5e-3,
            (1.0e-9, 1.0),
            "pre-yield displacement s_pre of the Dahl-type pre-yield law of the damper",
        ),
        real(
            field!(plant.coil.supply_voltage),
            "supply_voltage",
            "V",
            24.0,
            (1.0e-3, 1.0e4),
            "supply voltage U of the coil driver (Eq. 9); U over the coldest coil_resistance, plus |sensor_current_offset|, must stay within the 100 A of coil_current",
        ),
        real(
            field!(plant.coil.resistance),
            "coil_resistance",
            "Ohm",
            10.0,
            (1.0e-3, 1.0e4),
            "coil resistance R at the reference temperature (Eq. 9)",
        ),
        real(
            field!(plant.coil.inductance),
            "coil_inductance",
            "H",
            0.9,
            (1.0e-6, 1.0e3),
            "coil inductance L (tau = L/R = 90 ms by default), parameter of the coil_lag effect",
        )
        .of(Effect::CoilLag)
        .fitted(Transform::Log, 0.9, (0.005, 20.0))
        .plausible_within(0.1, 5.0),
    ]
}

fn effect_magnitudes() -> Vec<Param> {
    use Effect::*;
    use Transform::{Linear, Log};
    vec![
        real(field!(plant.spring.stiffness), "spring_stiffness", "N/m", 100.0, (0.0, 1.0e6),
            "return spring stiffness at the force point (spring effect)")
            .tunable().of(Spring).fitted(Linear, 100.0, (0.0, 20_000.0)).plausible_within(20.0, 1000.0),
        // Friction + spring preload + spring over 10–20 mm is the paper's
        // "about 16 N at 0 A": 6.5 + 8 + 1.5 N (docs/model.md §4).
        real(field!(plant.friction.force), "friction_force", "N", 6.5, (0.0, 1.0e4),
            "sliding friction force at the pedal (friction effect)")
            .tunable().of(Friction).fitted(Linear, 6.5, (0.0, 500.0)).plausible_within(2.0, 80.0),
        real(field!(plant.friction.presliding_displacement), "friction_presliding_displacement", "m",
            0.2e-3, (1.0e-9, 1.0), "displacement over which friction builds up after a reversal (friction effect)")
            .tunable().of(Friction),
        real(field!(plant.viscous.viscosity), "viscosity", "Pa.s", 0.24, (0.0, 1.0e3),
            "apparent viscosity eta of the MR fluid (viscous effect)")
            .tunable().of(Viscous).fitted(Linear, 0.24, (0.0, 50.0)).plausible_within(0.05, 2.0),
        real(field!(plant.hysteresis.weight), "hysteresis_weight", "1", 0.06, (0.0, 0.999),
            "weight w of the effective current I*(1 - w*z) (hysteresis effect)")
            .tunable().of(Hysteresis).fitted(Linear, 0.06, (0.0, 0.5)).plausible_within(0.0, 0.3),
        real(field!(plant.hysteresis.rate), "hysteresis_rate", "1/A", 8.0, (0.0, 1.0e4),
            "rate kappa of the branch change with the current (hysteresis effect)")
            .tunable().of(Hysteresis).fitted(Log, 8.0, (0.2, 500.0)).plausible_within(1.0, 100.0),
        real(field!(plant.thermal.temperature_coefficient), "temperature_coefficient", "1/K", 0.003_93,
            (0.0, 0.01), "relative change of the coil resistance per kelvin (thermal effect)")
            .tunable().of(Thermal),
        real(field!(plant.thermal.thermal_resistance), "thermal_resistance", "K/W", 5.0, (1.0e-6, 1.0e6),
            "thermal resistance coil to ambient (thermal effect); with the effect on, supply_voltage^2 / coil_resistance times this must stay within 1000 K").tunable().of(Thermal),
        real(field!(plant.thermal.heat_capacity), "heat_capacity", "J/K", 60.0, (1.0e-6, 1.0e9),
            "heat capacity of the coil (thermal effect)").tunable().of(Thermal),
        // A record of seconds sees the coil warm or cold, hardly its heating.
        real(field!(plant.thermal.initial_temperature_rise), "initial_temperature_rise", "K", 0.0,
            (-199.0, 1000.0), "coil temperature above the reference at the start (thermal effect)")
            .of(Thermal).fitted(Linear, 20.0, (-100.0, 300.0)).plausible_within(0.0, 80.0),
        real(field!(plant.inertia.pedal_mass), "pedal_mass", "kg", 0.22, (0.0, 1.0e3),
            "pedal arm and shaft as an equivalent mass at the force point (inertia effect); a moving mass below 1e-6 kg counts as none")
            .tunable().of(Inertia).fitted(Linear, 0.22, (0.0, 100.0)).plausible_within(0.02, 2.0),
        // Rotor J ≈ 4.6e-4 kg·m² times (i/r)².
        real(field!(plant.inertia.rotor_mass), "rotor_mass", "kg", 0.33, (0.0, 1.0e3),
            "rotor and gears as an equivalent mass at the force point while the clutch is engaged (inertia effect); a moving mass below 1e-6 kg counts as none")
            .tunable().of(Inertia).fitted(Linear, 0.33, (0.0, 100.0)).plausible_within(0.02, 3.0),
    ]
}

/// Spring preload, end stop and foot–pedal contact (docs/model.md §1, §4, §9):
/// after the rig noise so that earlier value references stay.
fn pedal_return_and_contact() -> Vec<Param> {
    use Effect::*;
    vec![
        // 1.5 N above the friction: the pedal returns by itself from anywhere,
        // with a margin for the rig's friction fluctuation.
        real(field!(plant.spring.preload), "spring_preload", "N", 8.0, (0.0, 1.0e4),
            "installed preload (pre-twist) of the return spring at the force point, carried by the end stop at rest (spring effect)")
            .tunable().of(Spring).fitted(Transform::Linear, 8.0, (0.0, 200.0)).plausible_within(0.0, 60.0),
        // A rubber bumper of about 160 N/mm under the 8 N preload.
        real(field!(plant.kinematics.stop_travel), "stop_travel", "m", 0.05e-3, (0.0, 0.01),
            "travel over which the elastic end stop at 0 m hands the pedal's load over to the foot (0 N at rest on the stop)"),
        // About 37 Hz with pedal and rotor, 59 Hz with the pedal alone: slow
        // enough for 1 ms samples to resolve the inertial pulse (§9).
        real(field!(plant.inertia.contact_stiffness), "contact_stiffness", "N/m", 3.0e4, (1.0e-3, 1.0e9),
            "stiffness of the foot-pedal contact through which the pedal mass follows the imposed displacement (inertia effect)")
            .tunable().of(Inertia),
        // Damping 81 N·s/m: ratio 0.32 with the rotor, 0.50 without; above
        // 0.5 the pulse would start at its peak and coarse steps miss it (§9).
        real(field!(plant.inertia.contact_retardation_time), "contact_retardation_time", "s", 2.7e-3,
            (0.0, 1.0), "retardation time c/k of the foot-pedal contact, its damping over its stiffness (inertia effect)")
            .tunable().of(Inertia),
    ]
}

fn rig_noise() -> Vec<Param> {
    vec![
        real(
            field!(noise.force_noise),
            "noise_force",
            "N",
            0.0,
            (0.0, 1.0e4),
            "standard deviation of the force sensor noise of the virtual rig (0 = off); the reading saturates at the sensor's full scale, +-1e9 N",
        ),
        real(
            field!(noise.current_noise),
            "noise_current",
            "A",
            0.0,
            (0.0, 100.0),
            "standard deviation of the current sensor noise of the virtual rig (0 = off); the reading saturates at the sensor's full scale, +-100 A",
        ),
        real(
            field!(noise.friction_fluctuation),
            "noise_friction_fluctuation",
            "1",
            0.0,
            (0.0, 10.0),
            "relative standard deviation of the friction force around its mean (0 = off)",
        ),
        real(
            field!(noise.friction_correlation_time),
            "noise_friction_correlation_time",
            "s",
            0.05,
            (1.0e-6, 1.0e3),
            "correlation time of the friction fluctuation",
        ),
        Param {
            name: "noise_seed".into(),
            location: "noise.seed".into(),
            index: 0,
            kind: Kind::Seed {
                default: 1,
                max: i32::MAX as u64,
            },
            tunable: false,
            effect: None,
            description: "seed of the virtual rig's random generator".into(),
        },
    ]
}

// Sensor faults of the virtual rig, appended as one block after the first
// edition (FMU value references of the earlier entries stay where they are).
// Defaults: no offset, gain 1. The measurement workflow fits them as the
// `sensor_*` candidates (docs/model.md §14).
fn sensor_faults() -> Vec<Param> {
    use Transform::Linear;
    vec![
        real(field!(noise.force_offset), "sensor_force_offset", "N", 0.0, (-1.0e4, 1.0e4),
            "force sensor zero offset: the reading is gain*force + offset (+ noise)")
            .tunable().fitted(Linear, 1.0, (-1.0e3, 1.0e3)).plausible_within(-20.0, 20.0),
        real(field!(noise.force_gain), "sensor_force_gain", "1", 1.0, (0.01, 100.0),
            "force sensor gain (calibration factor): the reading is gain*force + offset (+ noise)")
            .tunable().fitted(Linear, 0.05, (0.2, 5.0)).plausible_within(0.9, 1.1),
        real(field!(controller.displacement_offset), "sensor_displacement_offset", "m", 0.0, (-0.1, 0.1),
            "encoder zero offset: the controller reads the pedal displacement plus this")
            .tunable().fitted(Linear, 1.0e-3, (-0.02, 0.02)).plausible_within(-3.0e-3, 3.0e-3),
        real(field!(noise.current_offset), "sensor_current_offset", "A", 0.0, (-10.0, 10.0),
            "current sensor zero offset: the reading (and the controller's feedback) is current + offset (+ noise)")
            .tunable().fitted(Linear, 0.01, (-1.0, 1.0)).plausible_within(-0.05, 0.05),
    ]
}

/// Tuning of the `rtzrc-learned-map` mode (docs/model.md §6): all tunable, so
/// learning can be frozen (`rate` 0) or bounded differently mid-run.
fn learned_map_entries() -> Vec<Param> {
    // Defaults: learning settles within a few presses (the error shrinks
    // 0.4 times per press); the limit is twice the largest correction any
    // robustness case needs (30 N, hysteresis weight x 2); a plausible
    // reading stays 4 times further from the reference than any case shows.
    vec![
        real(
            field!(controller.learned_map.rate),
            "learned_map_rate",
            "1",
            0.6,
            (0.0, 1.0),
            "rtzrc-learned-map: fraction of a press's mean force error at a node added to its correction at the release (0 = learning frozen)",
        )
        .tunable(),
        real(
            field!(controller.learned_map.limit),
            "learned_map_limit",
            "N",
            60.0,
            (0.0, 500.0),
            "rtzrc-learned-map: largest force correction the learned map may hold at any displacement",
        )
        .tunable(),
        real(
            field!(controller.learned_map.lead),
            "learned_map_lead",
            "1",
            1.0,
            (0.0, 5.0),
            "rtzrc-learned-map: displacement prediction ahead of the encoder reading, in PWM periods (1: where the pedal is when Eq. 12 reaches the current)",
        )
        .tunable(),
        real(
            field!(controller.learned_map.plausible_error),
            "learned_map_plausible_error",
            "1",
            0.25,
            (0.0, 100.0),
            "rtzrc-learned-map: largest force error of a plausible force reading in a settled press, as a fraction of the reference force (plus 20 N); beyond it, or with no reading, the mode falls back to RTZRC",
        )
        .tunable(),
    ]
}
