//! Every number the simulation uses, as one typed struct tree.
//!
//! The tree is shared by the command-line tool, the parameter files (JSON,
//! versioned, see [`ParameterFile`]) and the FMU, so a calibrated model is
//! the same model everywhere. All quantities are SI. Defaults, ranges, units
//! and names live in the [`registry`]: this file only says where each value
//! sits and how the parts fit together (joint checks).

pub mod registry;

use serde::{Deserialize, Serialize};

use crate::controller::mode::ControllerMode;
use crate::effects::Effect;
use crate::versioned::{FileFormat, JsonMap, VersionedFile, VersionedFileError};

/// Pedal geometry and transmission (docs/model.md §1, Eq. 1–2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Kinematics {
    /// Pedal arm `r` from the shaft to the force point, m.
    pub pedal_arm: f64,
    /// Gear ratio `i` between pedal shaft and damper shaft, 1.
    pub gear_ratio: f64,
    /// Full stroke of the pedal at the force point, m.
    pub max_displacement: f64,
    /// Travel over which the elastic end stop at s = 0 hands the pedal's load
    /// (the spring preload first) over to the foot, m (docs/model.md §1, §4).
    pub stop_travel: f64,
}

impl Kinematics {
    /// Pedal force per damper torque, `i / r` (Eq. 1), 1/m.
    pub fn force_per_torque(&self) -> f64 {
        self.gear_ratio / self.pedal_arm
    }
}

/// Disk MR damper (docs/model.md §2, Eq. 3–4) and the flux density curve `B(I)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Damper {
    /// Effective inner radius `R1` of the working gap, m.
    pub inner_radius: f64,
    /// Effective outer radius `R2` of the working gap, m.
    pub outer_radius: f64,
    /// Working gap thickness `h`, m.
    pub gap: f64,
    /// Saturation flux density of `B(I) = B_sat·tanh((a·I + b·I²)/B_sat)`, T.
    pub flux_saturation: f64,
    /// Linear coefficient `a` of `B(I)`, T/A.
    pub flux_linear: f64,
    /// Quadratic coefficient `b` of `B(I)`, T/A².
    pub flux_quadratic: f64,
    /// Upper end of Eq. 4's validity: the flux density used in Eq. 4 is clamped here, T.
    pub flux_eq4_limit: f64,
    /// Pre-yield displacement `s_pre` of the Dahl-type pre-yield law, m.
    pub preyield_displacement: f64,
}

impl Damper {
    /// Geometric factor of the yield torque, `(4/3)·π·(R2³ − R1³)`, m³ (Eq. 3, first term).
    pub fn yield_torque_factor(&self) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * (self.outer_radius.powi(3) - self.inner_radius.powi(3))
    }

    /// An upper bound of the yield force at the pedal for any current, N: the
    /// flux density never exceeds `min(B_sat, flux_eq4_limit)`, and Eq. 4's
    /// polynomial (`plant::damper::yield_stress`) is bounded by the sum of
    /// its coefficients' magnitudes there. Here, not beside Eq. 4, because
    /// validating the parameters needs it and the plant is built from them.
    pub fn yield_force_bound(&self, kinematics: &Kinematics) -> f64 {
        let b = self.flux_saturation.min(self.flux_eq4_limit).max(0.0);
        let kpa = 0.84034 + b * (57.88768 + b * (126.059485 + b * (216.76608 + b * 85.27012)));
        kinematics.force_per_torque() * self.yield_torque_factor() * kpa * 1000.0
    }
}

/// Coil circuit driven by PWM (docs/model.md §5, Eq. 9–10).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coil {
    /// Supply voltage `U`, V.
    pub supply_voltage: f64,
    /// Coil resistance `R` at the reference temperature, Ω.
    pub resistance: f64,
    /// Coil inductance `L` (`τ = L/R`), H. Parameter of the `coil_lag` effect.
    pub inductance: f64,
}

impl Coil {
    /// Time constant `τ = L/R`, s.
    pub fn time_constant(&self) -> f64 {
        self.inductance / self.resistance
    }
}

/// Torsion return spring (docs/model.md §4, Eq. 5–8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spring {
    /// Stiffness at the pedal force point, N/m (Eq. 8: 0.015 N·m/mm at r = 0.15 m).
    pub stiffness: f64,
    /// Installed preload (pre-twist) at the force point, N; the end stop
    /// carries it at rest. At least the friction force, so the pedal returns.
    pub preload: f64,
}

/// Coulomb friction of bearings and rotary rings (docs/model.md §4, Fig. 5(a)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Sliding friction force at the pedal, N.
    pub force: f64,
    /// Pre-sliding displacement of the rate-independent (Dahl) friction law, m.
    pub presliding_displacement: f64,
}

/// Viscous torque of the MR fluid (second term of Eq. 3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Viscous {
    /// Apparent viscosity `η` of the MR fluid, Pa·s (SG-MRF2035: 0.24).
    pub viscosity: f64,
}

/// Magnetic hysteresis, rate-independent Duhem form (docs/model.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hysteresis {
    /// Weight `w` in `I_eff = I·(1 − w·z)`, 1.
    pub weight: f64,
    /// Rate `κ` in `dz/dt = κ·|dI/dt|·(sign(dI/dt) − z)`, 1/A.
    pub rate: f64,
}

/// Coil resistance rising with Joule heating (copper), first-order thermal mass.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thermal {
    /// Temperature coefficient of the coil resistance, 1/K (copper 0.00393).
    pub temperature_coefficient: f64,
    /// Thermal resistance coil → ambient, K/W.
    pub thermal_resistance: f64,
    /// Heat capacity of the coil, J/K.
    pub heat_capacity: f64,
    /// Coil temperature above the reference temperature at the start, K.
    pub initial_temperature_rise: f64,
}

/// Inertia of pedal, gears and rotor, seen at the pedal force point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inertia {
    /// Pedal arm and pedal shaft as an equivalent mass at the force point, kg.
    pub pedal_mass: f64,
    /// Rotor and gears as an equivalent mass at the force point while the
    /// clutch is engaged, kg (rotor `J ≈ 4.6e-4 kg·m²` times `(i/r)²`).
    pub rotor_mass: f64,
    /// Stiffness of the foot–pedal contact through which the mass follows
    /// the imposed displacement, N/m (docs/model.md §9).
    pub contact_stiffness: f64,
    /// Retardation time `c/k` of the foot–pedal contact (Kelvin–Voigt: its
    /// damping `c` over its stiffness `k`), s.
    pub contact_retardation_time: f64,
}

/// Which effects of the catalogue (docs/model.md §9) the plant has switched on.
///
/// In files a map `{"spring": true, ...}` with every effect named.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EffectSwitches {
    on: [bool; Effect::ALL.len()],
}

impl EffectSwitches {
    /// All effects off: the bare damper yield torque of Eq. 3's first term.
    pub fn none() -> Self {
        Self {
            on: [false; Effect::ALL.len()],
        }
    }

    pub fn get(&self, effect: Effect) -> bool {
        self.on[effect as usize]
    }

    pub fn set(&mut self, effect: Effect, on: bool) {
        self.on[effect as usize] = on;
    }

    /// Exactly the listed effects on.
    pub fn only(effects: &[Effect]) -> Self {
        let mut switches = Self::none();
        for &effect in effects {
            switches.set(effect, true);
        }
        switches
    }

    /// The effects that are on, in catalogue order.
    pub fn enabled(&self) -> Vec<Effect> {
        Effect::ALL.into_iter().filter(|&e| self.get(e)).collect()
    }
}

impl Serialize for EffectSwitches {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(Effect::ALL.len()))?;
        for effect in Effect::ALL {
            // The effect itself, not its name: bincode (FMU states) encodes
            // enums by index, JSON by name.
            map.serialize_entry(&effect, &self.get(effect))?;
        }
        map.end()
    }
}

impl<'de> Deserialize<'de> for EffectSwitches {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_map(SwitchesVisitor)
    }
}

/// Fills the switches entry by entry: no map is built (an FMU state loads
/// them on every deserialization).
struct SwitchesVisitor;

impl<'de> serde::de::Visitor<'de> for SwitchesVisitor {
    type Value = EffectSwitches;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a map from every effect to true or false")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        use serde::de::Error;
        let mut switches = EffectSwitches::none();
        let mut seen = [false; Effect::ALL.len()];
        while let Some((effect, on)) = map.next_entry::<Effect, bool>()? {
            switches.set(effect, on);
            seen[effect as usize] = true;
        }
        match Effect::ALL.into_iter().find(|&e| !seen[e as usize]) {
            Some(effect) => Err(A::Error::custom(format!(
                "missing effect switch `{effect}`"
            ))),
            None => Ok(switches),
        }
    }
}

/// The physical pedal simulator (everything but the controller and sensors).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantParams {
    pub effects: EffectSwitches,
    pub kinematics: Kinematics,
    pub damper: Damper,
    pub coil: Coil,
    pub spring: Spring,
    pub friction: Friction,
    pub viscous: Viscous,
    pub hysteresis: Hysteresis,
    pub thermal: Thermal,
    pub inertia: Inertia,
}

/// Number of breakpoints of the BPCC table.
pub const BPCC_POINTS: usize = 11;

/// Brake pedal characteristic curve: displacement → reference force (docs/model.md §7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BpccTable {
    /// Breakpoints, m, strictly increasing.
    pub displacement: [f64; BPCC_POINTS],
    /// Reference pedal force at each breakpoint, N.
    pub force: [f64; BPCC_POINTS],
}

/// PID gains of the `pid` comparison mode (docs/model.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain on the current error, A/A.
    pub kp: f64,
    /// Integral gain, 1/s.
    pub ki: f64,
    /// Derivative gain, s.
    pub kd: f64,
}

/// How the pedal simulator turns pedal displacement into the brake-by-wire
/// demand (docs/model.md §8, Fig. 17): zero over the pedal clearance (stage OA),
/// then linear to 1 at `full`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrakeDemandMap {
    /// Displacement where braking starts (end of the pedal clearance), m.
    pub start: f64,
    /// Displacement of full brake demand, m.
    pub full: f64,
}

impl BrakeDemandMap {
    /// Brake demand for a pedal displacement, 0 to 1.
    pub fn demand(&self, displacement: f64) -> f64 {
        ((displacement - self.start) / (self.full - self.start)).clamp(0.0, 1.0)
    }
}

/// The controller on the data acquisition and control card (docs/model.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerParams {
    pub mode: ControllerMode,
    /// PWM period = control period, s.
    pub pwm_period: f64,
    /// Current-tracking time `τ1` of Eq. 11–12, s.
    pub tracking_time: f64,
    /// RTZ dead band on the velocity estimate: ξ = 1 while `v ≥ −deadband`, m/s.
    pub rtz_deadband: f64,
    pub pid: PidGains,
    pub bpcc: BpccTable,
    /// The controller's nominal coil (Eq. 12–13 and the d–I relation).
    pub nominal_coil: Coil,
    /// Encoder counts per pedal-shaft revolution (after quadrature); 0 = ideal.
    pub encoder_counts_per_rev: f64,
    /// Encoder zero offset, m: the controller reads the displacement plus this.
    pub displacement_offset: f64,
    pub brake_demand: BrakeDemandMap,
    pub learned_map: LearnedMapParams,
}

/// Tuning of the `rtzrc-learned-map` mode (docs/model.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedMapParams {
    /// Fraction of a press's mean force error added to the correction at its release, 1 (0 = frozen).
    pub rate: f64,
    /// Largest correction at any node, N.
    pub limit: f64,
    /// Displacement prediction ahead of the encoder reading, in PWM periods, 1.
    pub lead: f64,
    /// Largest force error a plausible reading shows once a press has
    /// settled, as a fraction of the reference (plus 20 N), 1.
    pub plausible_error: f64,
}

/// What a real rig adds to the measurements (the virtual rig).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigNoise {
    /// Standard deviation of the force sensor noise, N.
    pub force_noise: f64,
    /// Standard deviation of the current sensor noise, A.
    pub current_noise: f64,
    /// Relative standard deviation of the friction force around its mean, 1.
    pub friction_fluctuation: f64,
    /// Correlation time of the friction fluctuation, s.
    pub friction_correlation_time: f64,
    /// Seed of the random generator.
    pub seed: u64,
    /// Force sensor zero offset, N: the reading is `gain·F + offset` (+ noise).
    pub force_offset: f64,
    /// Force sensor gain (calibration factor), 1.
    pub force_gain: f64,
    /// Current sensor zero offset, A; the controller's feedback reads it too.
    pub current_offset: f64,
}

impl RigNoise {
    /// No noise at all (the default).
    pub fn off() -> Self {
        SystemParams::default().noise
    }

    /// Typical levels of a laboratory rig like the paper's.
    pub fn typical() -> Self {
        Self {
            force_noise: 1.0,
            current_noise: 0.003,
            friction_fluctuation: 0.05,
            ..Self::off()
        }
    }
}

/// Everything the pedal simulator system needs: plant, controller, rig.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemParams {
    pub plant: PlantParams,
    pub controller: ControllerParams,
    pub noise: RigNoise,
}

impl Default for SystemParams {
    /// The registry's defaults.
    fn default() -> Self {
        static DEFAULT: std::sync::LazyLock<SystemParams> = std::sync::LazyLock::new(|| {
            SystemParams::deserialize(registry::default_tree())
                .expect("the registry declares every field of SystemParams")
        });
        *DEFAULT
    }
}

/// `Default` of each part: its place in `SystemParams::default()`.
macro_rules! default_from_registry {
    ($($part:ty => $($field:ident).+;)+) => {$(
        impl Default for $part {
            fn default() -> Self {
                SystemParams::default().$($field).+
            }
        }
    )+};
}

default_from_registry! {
    PlantParams => plant;
    EffectSwitches => plant.effects;
    Kinematics => plant.kinematics;
    Damper => plant.damper;
    Coil => plant.coil;
    Spring => plant.spring;
    Friction => plant.friction;
    Viscous => plant.viscous;
    Hysteresis => plant.hysteresis;
    Thermal => plant.thermal;
    Inertia => plant.inertia;
    ControllerParams => controller;
    BpccTable => controller.bpcc;
    PidGains => controller.pid;
    BrakeDemandMap => controller.brake_demand;
    LearnedMapParams => controller.learned_map;
    RigNoise => noise;
}

/// A problem with a parameter set, naming the parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{name}` = {}: {reason}", shown(*.value))]
pub struct ParamError {
    pub name: String,
    pub value: f64,
    pub reason: String,
}

/// A number as a person reads it: plain in the usual range, else in
/// exponent form (5e-324 would otherwise print as 330 characters).
/// Four significant digits: plain notation from 0.01 to 1e6, scientific outside.
pub fn significant(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() {
        format!("{x}")
    } else if (0.01..1e6).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// Every digit, for a message about a value that was refused.
pub fn shown(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The name of the parameter at `location` in [`SystemParams`].
fn named(location: &str) -> &'static str {
    &registry::at(location).name
}

/// Ok if `ok`; else the error `what` names: the parameter's location in
/// [`SystemParams`] and the reason (both only looked up and formatted on failure).
fn require<L: AsRef<str>>(
    ok: bool,
    value: f64,
    what: impl FnOnce() -> (L, String),
) -> Result<(), ParamError> {
    if ok {
        return Ok(());
    }
    let (location, reason) = what();
    Err(ParamError {
        name: named(location.as_ref()).to_string(),
        value,
        reason,
    })
}

impl SystemParams {
    /// Checks every parameter against its registry range, then the joint
    /// conditions no single range can say; the simulation relies on this.
    pub fn validate(&self) -> Result<(), ParamError> {
        for param in registry::registry() {
            param.check(self)?;
        }
        let d = &self.plant.damper;
        require(d.outer_radius > d.inner_radius, d.outer_radius, || {
            (
                "plant.damper.outer_radius",
                format!(
                    "must be greater than {}",
                    named("plant.damper.inner_radius")
                ),
            )
        })?;
        let bpcc = &self.controller.bpcc;
        for k in 1..BPCC_POINTS {
            require(
                bpcc.displacement[k] > bpcc.displacement[k - 1],
                bpcc.displacement[k],
                || {
                    (
                        format!("controller.bpcc.displacement[{k}]"),
                        "breakpoints must be strictly increasing".into(),
                    )
                },
            )?;
        }
        let demand = &self.controller.brake_demand;
        require(demand.full > demand.start, demand.full, || {
            (
                "controller.brake_demand.full",
                format!(
                    "must be greater than {}",
                    named("controller.brake_demand.start")
                ),
            )
        })?;
        let counts = self.controller.encoder_counts_per_rev;
        require(counts == 0.0 || counts >= 1.0, counts, || {
            (
                "controller.encoder_counts_per_rev",
                "must be 0 (ideal encoder) or at least 1 count per revolution".into(),
            )
        })?;
        self.check_output_limits()
    }

    /// The joint conditions that keep every output inside [`limits`] whatever
    /// the motion: the largest coil current, coil temperature and yield force
    /// these parameters can produce.
    fn check_output_limits(&self) -> Result<(), ParamError> {
        let p = &self.plant;
        let thermal = p.effects.get(Effect::Thermal);
        // The coldest coil has the lowest resistance (docs/model.md §5).
        let coldest = if thermal {
            1.0 + p.thermal.temperature_coefficient * p.thermal.initial_temperature_rise.min(0.0)
        } else {
            1.0
        };
        require(coldest >= 0.1, p.thermal.initial_temperature_rise, || {
            (
                "plant.thermal.initial_temperature_rise",
                "makes the coil resistance (nearly) vanish with this temperature_coefficient"
                    .into(),
            )
        })?;
        let resistance = p.coil.resistance * coldest;
        // What the current sensor can read: the largest current plus its offset.
        let current = p.coil.supply_voltage / resistance + self.noise.current_offset.abs();
        require(current <= limits::CURRENT, p.coil.supply_voltage, || {
            (
                "plant.coil.supply_voltage",
                "drives more than the coil_current range (100 A) through the coil resistance"
                    .into(),
            )
        })?;
        let heating = p.coil.supply_voltage.powi(2) / resistance * p.thermal.thermal_resistance;
        require(
            !thermal || heating <= limits::TEMPERATURE_RISE.1,
            p.thermal.thermal_resistance,
            || {
                (
                    "plant.thermal.thermal_resistance",
                    "lets the coil heat beyond 1000 K at full duty".into(),
                )
            },
        )?;
        // What the force sensor can read: the largest yield force through its gain and offset.
        let force = p.damper.yield_force_bound(&p.kinematics) * self.noise.force_gain
            + self.noise.force_offset.abs();
        require(force <= limits::FORCE, p.damper.outer_radius, || {
            ("plant.damper.outer_radius", "with this geometry and flux the yield force can exceed the pedal_force range (1e9 N)".into())
        })
    }
}

/// The ranges every output stays in for every parameter set that
/// [`SystemParams::validate`] accepts (the FMU declares them).
pub mod limits {
    /// Pedal force, N (either sign).
    pub const FORCE: f64 = 1.0e9;
    /// Coil current, A (either sign, as a sensor with noise may read it).
    pub const CURRENT: f64 = 100.0;
    /// Coil temperature above the reference, K.
    pub const TEMPERATURE_RISE: (f64, f64) = (-200.0, 1000.0);
}

/// The body of a parameter file, `{"format": "mrpedal-parameters",
/// "version": 2, "comment": "...", "parameters": {"friction_force": 6.6, ...}}`:
/// one entry per registry parameter, under its one name.
///
/// Every entry of `parameters` is optional: what is missing keeps its
/// registry default. Version 1 nested the same values by their place in
/// [`SystemParams`] (`{"plant": {"friction": {"force": 6.6}}}`); it is still read.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameters {
    #[serde(serialize_with = "by_name::write", deserialize_with = "by_name::read")]
    pub parameters: SystemParams,
}

impl FileFormat for Parameters {
    const FORMAT: &'static str = "mrpedal-parameters";
    const VERSION: u32 = 2;

    fn validate(&self) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        Ok(self.parameters.validate()?)
    }

    fn upgrade(version: u32, mut body: JsonMap) -> Result<JsonMap, String> {
        if version == 1
            && let Some(tree) = body.remove("parameters")
        {
            let params = over_defaults(tree).map_err(|e| e.to_string())?;
            body.insert("parameters".into(), by_name::values(&params).into());
        }
        Ok(body)
    }
}

/// The `parameters` object of a version-2 file: registry names to values.
mod by_name {
    use serde::de::Error as _;
    use serde::ser::SerializeMap;
    use serde::{Deserialize, Deserializer, Serializer};

    use super::SystemParams;
    use super::registry::{self, ParamValue};
    use crate::versioned::JsonMap;

    /// Every parameter of `p` by name, in registry order.
    pub fn values(p: &SystemParams) -> JsonMap {
        (registry::registry().iter())
            .map(|param| (param.name.clone(), param.value(p).to_json()))
            .collect()
    }

    pub fn write<S: Serializer>(p: &SystemParams, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(registry::registry().len()))?;
        for param in registry::registry() {
            map.serialize_entry(&param.name, &param.value(p).to_json())?;
        }
        map.end()
    }

    pub fn read<'de, D: Deserializer<'de>>(d: D) -> Result<SystemParams, D::Error> {
        let given = JsonMap::deserialize(d)?;
        let mut p = SystemParams::default();
        for (name, json) in &given {
            let param = registry::lookup(name).map_err(D::Error::custom)?;
            let value = ParamValue::from_json(param, json).map_err(D::Error::custom)?;
            param.set_value(&mut p, value).map_err(D::Error::custom)?;
        }
        Ok(p)
    }
}

/// A parameter file on disk (written by `mrpedal fit`/`calibrate`, read by
/// `simulate --params`, the measurement commands and the FMU's `parameter_file`).
pub type ParameterFile = VersionedFile<Parameters>;

/// The parameters of the file at `path`, validated.
pub fn load_parameter_file(path: &std::path::Path) -> Result<SystemParams, VersionedFileError> {
    Ok(ParameterFile::load(path)?.body.parameters)
}

/// `params` as the text of a parameter file.
pub fn parameter_file_json(params: SystemParams, comment: Option<String>) -> String {
    ParameterFile::new(Parameters { parameters: params }, comment)
        .to_json()
        .expect("parameters always serialize")
}

/// A version-1 (nested, partial) parameter tree merged over the registry's defaults.
fn over_defaults(given: serde_json::Value) -> Result<SystemParams, serde_json::Error> {
    let mut tree = registry::default_tree().clone();
    merge(&mut tree, given);
    SystemParams::deserialize(tree)
}

/// Overlays `given` on `base`: objects key by key, anything else replaces.
fn merge(base: &mut serde_json::Value, given: serde_json::Value) {
    use serde_json::Value;
    match (base, given) {
        (Value::Object(base), Value::Object(given)) => {
            for (key, value) in given {
                match base.get_mut(&key) {
                    Some(slot) => merge(slot, value),
                    None => {
                        base.insert(key, value);
                    }
                }
            }
        }
        (slot, value) => *slot = value,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        SystemParams::default().validate().unwrap();
    }

    fn parse(text: &str) -> Result<SystemParams, VersionedFileError> {
        Ok(ParameterFile::parse(text, "p.json")?.body.parameters)
    }

    #[test]
    fn parameter_file_round_trips_and_fills_defaults() {
        let mut p = SystemParams::default();
        p.controller.pid.kp = 2.5;
        let text = parameter_file_json(p, None);
        assert_eq!(parse(&text).unwrap(), p);

        let partial = r#"{"format":"mrpedal-parameters","version":1,
            "parameters":{"plant":{"friction":{"force":12.0}}}}"#;
        let q = parse(partial).unwrap();
        assert_eq!(q.plant.friction.force, 12.0);
        assert_eq!(q.plant.coil, Coil::default());
    }

    #[test]
    fn parameter_file_errors_name_the_problem() {
        let bad = r#"{"format":"mrpedal-parameters","version":1,
            "parameters":{"plant":{"coil":{"resistance":-1.0}}}}"#;
        let e = parse(bad).unwrap_err().to_string();
        assert!(e.contains("p.json") && e.contains("coil_resistance"), "{e}");
        let unknown = r#"{"format":"mrpedal-parameters","version":1,
            "parameters":{"plant":{"coil":{"resistence":1.0}}}}"#;
        let e = parse(unknown).unwrap_err().to_string();
        assert!(e.contains("resistence"), "{e}");
        let newer = r#"{"format":"mrpedal-parameters","version":99,"parameters":{}}"#;
        assert!(matches!(
            parse(newer),
            Err(VersionedFileError::Version { .. })
        ));
    }

    #[test]
    fn version_2_files_use_the_one_name_and_say_what_was_meant() {
        let mut p = SystemParams::default();
        p.plant.friction.force = 6.639;
        p.plant.effects.set(Effect::Thermal, true);
        p.controller.mode = ControllerMode::Pid;
        let text = parameter_file_json(p, None);
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(json["version"], 2);
        assert_eq!(json["parameters"]["friction_force"], 6.639);
        assert_eq!(json["parameters"]["enable_thermal"], true);
        assert_eq!(json["parameters"]["controller_mode"], "pid");
        assert_eq!(
            json["parameters"].as_object().unwrap().len(),
            registry::registry().len()
        );
        let v2 = |body: &str| {
            parse(&format!(
                r#"{{"format":"mrpedal-parameters","version":2,"parameters":{body}}}"#
            ))
        };
        assert_eq!(
            v2(r#"{"friction_force": 12}"#)
                .unwrap()
                .plant
                .friction
                .force,
            12.0
        );
        let e = v2(r#"{"plant.friction.force": 12}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("called `friction_force`"), "{e}");
        let e = v2(r#"{"friction_forc": 12}"#).unwrap_err().to_string();
        assert!(e.contains("did you mean `friction_force`"), "{e}");
        let e = v2(r#"{"enable_thermal": 1}"#).unwrap_err().to_string();
        assert!(
            e.contains("enable_thermal") && e.contains("true or false"),
            "{e}"
        );
        let e = v2(r#"{"controller_mode": "fast"}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("rtzrc-learned-map"), "{e}");
        let e = v2(r#"{"coil_resistance": -1}"#).unwrap_err().to_string();
        assert!(
            e.contains("coil_resistance") && e.contains("must be in"),
            "{e}"
        );
    }

    #[test]
    fn every_effect_has_a_switch_and_parameters() {
        for e in Effect::ALL {
            let switch = format!("enable_{}", e.name());
            assert!(registry::find(&switch).is_some(), "{switch}");
            assert!(
                registry::effect_parameters(e).next().is_some(),
                "{e} has no parameters"
            );
        }
    }
}
