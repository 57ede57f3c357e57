//! Every number the simulation uses, with the defaults of `MODEL.md`.
//!
//! One struct tree is shared by the command-line tool, the parameter files
//! (JSON, versioned, see [`ParameterFile`]) and the FMU, so a calibrated
//! model is the same model everywhere. All quantities are SI.

use serde::{Deserialize, Serialize};

use crate::controller::ControllerMode;
use crate::effects::Effect;

/// Pedal geometry and transmission (MODEL.md §1, Eq. 1–2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Kinematics {
    /// Pedal arm `r` from the shaft to the force point, m.
    pub pedal_arm: f64,
    /// Gear ratio `i` between pedal shaft and damper shaft, 1.
    pub gear_ratio: f64,
    /// Full stroke of the pedal at the force point, m.
    pub max_displacement: f64,
}

impl Default for Kinematics {
    fn default() -> Self {
        Self {
            pedal_arm: 0.150,
            gear_ratio: 4.0,
            max_displacement: 0.120,
        }
    }
}

impl Kinematics {
    /// Pedal force per damper torque, `i / r` (Eq. 1), 1/m.
    pub fn force_per_torque(&self) -> f64 {
        self.gear_ratio / self.pedal_arm
    }
}

/// Disk MR damper (MODEL.md §2, Eq. 3–4) and the flux density curve `B(I)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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

impl Default for Damper {
    fn default() -> Self {
        Self {
            inner_radius: 0.0200,
            outer_radius: 0.0553,
            gap: 0.0010,
            // Fitted (with hysteresis on, friction and spring included) so the
            // static ascending force stays within ±3.7 % of the inverse of
            // Eq. 14 over 0.2–1.1 A and gives 552 N at 1.1 A; about 0.35 T/A.
            flux_saturation: 1.6,
            flux_linear: 0.334_717,
            flux_quadratic: 0.045_129,
            flux_eq4_limit: 1.0,
            preyield_displacement: 0.5e-3,
        }
    }
}

/// Coil circuit driven by PWM (MODEL.md §5, Eq. 9–10).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Coil {
    /// Supply voltage `U`, V.
    pub supply_voltage: f64,
    /// Coil resistance `R` at the reference temperature, Ω.
    pub resistance: f64,
    /// Coil inductance `L` (`τ = L/R`), H. Parameter of the `coil_lag` effect.
    pub inductance: f64,
}

impl Default for Coil {
    fn default() -> Self {
        Self {
            supply_voltage: 24.0,
            resistance: 10.0,
            inductance: 0.9,
        }
    }
}

impl Coil {
    /// Time constant `τ = L/R`, s.
    pub fn time_constant(&self) -> f64 {
        self.inductance / self.resistance
    }
}

/// Torsion return spring (MODEL.md §4, Eq. 5–8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Spring {
    /// Stiffness at the pedal force point, N/m (Eq. 8: 0.015 N·m/mm at r = 0.15 m).
    pub stiffness: f64,
}

impl Default for Spring {
    fn default() -> Self {
        Self { stiffness: 100.0 }
    }
}

/// Coulomb friction of bearings and rotary rings (MODEL.md §4, Fig. 5(a)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Friction {
    /// Sliding friction force at the pedal, N.
    pub force: f64,
    /// Pre-sliding displacement of the rate-independent (Dahl) friction law, m.
    pub presliding_displacement: f64,
}

impl Default for Friction {
    fn default() -> Self {
        Self {
            // 15 N plus the spring near the start of the stroke makes the
            // paper's "about 16 N at 0 A".
            force: 15.0,
            presliding_displacement: 0.2e-3,
        }
    }
}

/// Viscous torque of the MR fluid (second term of Eq. 3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Viscous {
    /// Apparent viscosity `η` of the MR fluid, Pa·s (SG-MRF2035: 0.24).
    pub viscosity: f64,
}

impl Default for Viscous {
    fn default() -> Self {
        Self { viscosity: 0.24 }
    }
}

/// Magnetic hysteresis, rate-independent Duhem form (MODEL.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Hysteresis {
    /// Weight `w` in `I_eff = I·(1 − w·z)`, 1.
    pub weight: f64,
    /// Rate `κ` in `dz/dt = κ·|dI/dt|·(sign(dI/dt) − z)`, 1/A.
    pub rate: f64,
}

impl Default for Hysteresis {
    fn default() -> Self {
        Self {
            weight: 0.06,
            rate: 8.0,
        }
    }
}

/// Coil resistance rising with Joule heating (copper), first-order thermal mass.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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

impl Default for Thermal {
    fn default() -> Self {
        Self {
            temperature_coefficient: 0.003_93,
            thermal_resistance: 5.0,
            heat_capacity: 60.0,
            initial_temperature_rise: 0.0,
        }
    }
}

/// Inertia of pedal, gears and rotor, seen at the pedal force point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Inertia {
    /// Pedal arm and pedal shaft as an equivalent mass at the force point, kg.
    pub pedal_mass: f64,
    /// Rotor and gears as an equivalent mass at the force point while the
    /// clutch is engaged, kg (rotor `J ≈ 4.6e-4 kg·m²` times `(i/r)²`).
    pub rotor_mass: f64,
}

impl Default for Inertia {
    fn default() -> Self {
        Self {
            pedal_mass: 0.22,
            rotor_mass: 0.33,
        }
    }
}

/// Which effects of MODEL.md §9 the plant has switched on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EffectSwitches {
    pub spring: bool,
    pub friction: bool,
    pub viscous: bool,
    pub coil_lag: bool,
    pub hysteresis: bool,
    pub thermal: bool,
    pub inertia: bool,
}

impl Default for EffectSwitches {
    /// The pedal as built: everything on except the slow thermal drift,
    /// which is negligible within a run of seconds from a cold coil.
    fn default() -> Self {
        Self {
            spring: true,
            friction: true,
            viscous: true,
            coil_lag: true,
            hysteresis: true,
            thermal: false,
            inertia: true,
        }
    }
}

impl EffectSwitches {
    /// All effects off: the bare damper yield torque of Eq. 3's first term.
    pub fn none() -> Self {
        Self {
            spring: false,
            friction: false,
            viscous: false,
            coil_lag: false,
            hysteresis: false,
            thermal: false,
            inertia: false,
        }
    }

    pub fn get(&self, effect: Effect) -> bool {
        match effect {
            Effect::Spring => self.spring,
            Effect::Friction => self.friction,
            Effect::Viscous => self.viscous,
            Effect::CoilLag => self.coil_lag,
            Effect::Hysteresis => self.hysteresis,
            Effect::Thermal => self.thermal,
            Effect::Inertia => self.inertia,
        }
    }

    pub fn set(&mut self, effect: Effect, on: bool) {
        let slot = match effect {
            Effect::Spring => &mut self.spring,
            Effect::Friction => &mut self.friction,
            Effect::Viscous => &mut self.viscous,
            Effect::CoilLag => &mut self.coil_lag,
            Effect::Hysteresis => &mut self.hysteresis,
            Effect::Thermal => &mut self.thermal,
            Effect::Inertia => &mut self.inertia,
        };
        *slot = on;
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

/// The physical pedal simulator (everything but the controller and sensors).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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

/// Brake pedal characteristic curve: displacement → reference force (MODEL.md §7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BpccTable {
    /// Breakpoints, m, strictly increasing.
    pub displacement: [f64; BPCC_POINTS],
    /// Reference pedal force at each breakpoint, N.
    pub force: [f64; BPCC_POINTS],
}

impl Default for BpccTable {
    fn default() -> Self {
        let mm = [
            0.0, 10.0, 20.0, 40.0, 60.0, 70.0, 80.0, 90.0, 100.0, 110.0, 120.0,
        ];
        Self {
            displacement: mm.map(|x| x * 1e-3),
            force: [
                10.0, 20.0, 30.0, 55.0, 90.0, 120.0, 170.0, 235.0, 310.0, 400.0, 500.0,
            ],
        }
    }
}

/// PID gains of the `pid` comparison mode (MODEL.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain on the current error, A/A.
    pub kp: f64,
    /// Integral gain, 1/s.
    pub ki: f64,
    /// Derivative gain, s.
    pub kd: f64,
}

impl Default for PidGains {
    fn default() -> Self {
        Self {
            kp: 1.0,
            ki: 10.0,
            kd: 0.0,
        }
    }
}

/// How the pedal simulator turns pedal displacement into the brake-by-wire
/// demand (MODEL.md §8, Fig. 17): zero over the pedal clearance (stage OA),
/// then linear to 1 at `full`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BrakeDemandMap {
    /// Displacement where braking starts (end of the pedal clearance), m.
    pub start: f64,
    /// Displacement of full brake demand, m.
    pub full: f64,
}

impl Default for BrakeDemandMap {
    fn default() -> Self {
        Self {
            start: 0.020,
            full: 0.120,
        }
    }
}

impl BrakeDemandMap {
    /// Brake demand for a pedal displacement, 0 to 1.
    pub fn demand(&self, displacement: f64) -> f64 {
        ((displacement - self.start) / (self.full - self.start)).clamp(0.0, 1.0)
    }
}

/// The controller on the data acquisition and control card (MODEL.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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
    pub brake_demand: BrakeDemandMap,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            mode: ControllerMode::Rtzrc,
            pwm_period: 0.020,
            tracking_time: 0.020,
            rtz_deadband: 0.0,
            pid: PidGains::default(),
            bpcc: BpccTable::default(),
            nominal_coil: Coil::default(),
            encoder_counts_per_rev: 10_000.0,
            brake_demand: BrakeDemandMap::default(),
        }
    }
}

/// What a real rig adds to the measurements (the virtual rig).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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
}

impl RigNoise {
    /// No noise at all (the FMU's default).
    pub fn off() -> Self {
        Self {
            force_noise: 0.0,
            current_noise: 0.0,
            friction_fluctuation: 0.0,
            friction_correlation_time: 0.05,
            seed: 1,
        }
    }

    /// Typical levels of a laboratory rig like the paper's.
    pub fn typical() -> Self {
        Self {
            force_noise: 1.0,
            current_noise: 0.003,
            friction_fluctuation: 0.05,
            friction_correlation_time: 0.05,
            seed: 1,
        }
    }

    pub fn is_off(&self) -> bool {
        self.force_noise == 0.0 && self.current_noise == 0.0 && self.friction_fluctuation == 0.0
    }
}

impl Default for RigNoise {
    fn default() -> Self {
        Self::off()
    }
}

/// Everything the pedal simulator system needs: plant, controller, rig.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SystemParams {
    pub plant: PlantParams,
    pub controller: ControllerParams,
    pub noise: RigNoise,
}

/// A problem with a parameter set, naming the parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{name}` = {value}: {reason}")]
pub struct ParamError {
    pub name: String,
    pub value: f64,
    pub reason: &'static str,
}

fn check(name: &str, value: f64, ok: bool, reason: &'static str) -> Result<(), ParamError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ParamError {
            name: name.to_string(),
            value,
            reason,
        })
    }
}

fn positive(name: &str, value: f64) -> Result<(), ParamError> {
    check(name, value, value > 0.0, "must be finite and > 0")
}

fn non_negative(name: &str, value: f64) -> Result<(), ParamError> {
    check(name, value, value >= 0.0, "must be finite and >= 0")
}

impl SystemParams {
    /// Checks every parameter; the simulation relies on this having passed.
    pub fn validate(&self) -> Result<(), ParamError> {
        let p = &self.plant;
        positive("plant.kinematics.pedal_arm", p.kinematics.pedal_arm)?;
        positive("plant.kinematics.gear_ratio", p.kinematics.gear_ratio)?;
        positive(
            "plant.kinematics.max_displacement",
            p.kinematics.max_displacement,
        )?;
        non_negative("plant.damper.inner_radius", p.damper.inner_radius)?;
        check(
            "plant.damper.outer_radius",
            p.damper.outer_radius,
            p.damper.outer_radius > p.damper.inner_radius,
            "must be greater than inner_radius",
        )?;
        positive("plant.damper.gap", p.damper.gap)?;
        positive("plant.damper.flux_saturation", p.damper.flux_saturation)?;
        non_negative("plant.damper.flux_linear", p.damper.flux_linear)?;
        non_negative("plant.damper.flux_quadratic", p.damper.flux_quadratic)?;
        positive("plant.damper.flux_eq4_limit", p.damper.flux_eq4_limit)?;
        positive(
            "plant.damper.preyield_displacement",
            p.damper.preyield_displacement,
        )?;
        positive("plant.coil.supply_voltage", p.coil.supply_voltage)?;
        positive("plant.coil.resistance", p.coil.resistance)?;
        positive("plant.coil.inductance", p.coil.inductance)?;
        check(
            "plant.spring.stiffness",
            p.spring.stiffness,
            p.spring.stiffness.is_finite(),
            "must be finite",
        )?;
        check(
            "plant.friction.force",
            p.friction.force,
            p.friction.force.is_finite(),
            "must be finite",
        )?;
        positive(
            "plant.friction.presliding_displacement",
            p.friction.presliding_displacement,
        )?;
        check(
            "plant.viscous.viscosity",
            p.viscous.viscosity,
            p.viscous.viscosity.is_finite(),
            "must be finite",
        )?;
        check(
            "plant.hysteresis.weight",
            p.hysteresis.weight,
            (0.0..1.0).contains(&p.hysteresis.weight),
            "must be in [0, 1)",
        )?;
        non_negative("plant.hysteresis.rate", p.hysteresis.rate)?;
        check(
            "plant.thermal.temperature_coefficient",
            p.thermal.temperature_coefficient,
            p.thermal.temperature_coefficient.is_finite(),
            "must be finite",
        )?;
        positive(
            "plant.thermal.thermal_resistance",
            p.thermal.thermal_resistance,
        )?;
        positive("plant.thermal.heat_capacity", p.thermal.heat_capacity)?;
        check(
            "plant.thermal.initial_temperature_rise",
            p.thermal.initial_temperature_rise,
            p.thermal.initial_temperature_rise > -200.0,
            "must be finite and above -200 K",
        )?;
        check(
            "plant.inertia.pedal_mass",
            p.inertia.pedal_mass,
            p.inertia.pedal_mass.is_finite(),
            "must be finite",
        )?;
        check(
            "plant.inertia.rotor_mass",
            p.inertia.rotor_mass,
            p.inertia.rotor_mass.is_finite(),
            "must be finite",
        )?;

        let c = &self.controller;
        positive("controller.pwm_period", c.pwm_period)?;
        positive("controller.tracking_time", c.tracking_time)?;
        non_negative("controller.rtz_deadband", c.rtz_deadband)?;
        check(
            "controller.pid.kp",
            c.pid.kp,
            c.pid.kp.is_finite(),
            "must be finite",
        )?;
        check(
            "controller.pid.ki",
            c.pid.ki,
            c.pid.ki.is_finite(),
            "must be finite",
        )?;
        check(
            "controller.pid.kd",
            c.pid.kd,
            c.pid.kd.is_finite(),
            "must be finite",
        )?;
        positive(
            "controller.nominal_coil.supply_voltage",
            c.nominal_coil.supply_voltage,
        )?;
        positive(
            "controller.nominal_coil.resistance",
            c.nominal_coil.resistance,
        )?;
        positive(
            "controller.nominal_coil.inductance",
            c.nominal_coil.inductance,
        )?;
        non_negative(
            "controller.encoder_counts_per_rev",
            c.encoder_counts_per_rev,
        )?;
        for k in 0..BPCC_POINTS {
            check(
                &format!("controller.bpcc.force[{k}]"),
                c.bpcc.force[k],
                c.bpcc.force[k].is_finite(),
                "must be finite",
            )?;
            let x = c.bpcc.displacement[k];
            let ok = k == 0 || x > c.bpcc.displacement[k - 1];
            check(
                &format!("controller.bpcc.displacement[{k}]"),
                x,
                ok,
                "breakpoints must be finite and strictly increasing",
            )?;
        }

        non_negative("controller.brake_demand.start", c.brake_demand.start)?;
        check(
            "controller.brake_demand.full",
            c.brake_demand.full,
            c.brake_demand.full > c.brake_demand.start,
            "must be greater than brake_demand.start",
        )?;

        let n = &self.noise;
        non_negative("noise.force_noise", n.force_noise)?;
        non_negative("noise.current_noise", n.current_noise)?;
        non_negative("noise.friction_fluctuation", n.friction_fluctuation)?;
        positive(
            "noise.friction_correlation_time",
            n.friction_correlation_time,
        )?;
        Ok(())
    }
}

/// Version of the parameter-file format written by this build.
pub const PARAMETER_FILE_VERSION: u32 = 1;

/// A parameter file on disk: `{"format": "mrpedal-parameters", "version": 1, "parameters": {...}}`.
///
/// Every field of `parameters` is optional; what is missing keeps its default.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterFile {
    pub format: String,
    pub version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comment: Option<String>,
    pub parameters: SystemParams,
}

/// The `format` tag every parameter file carries.
pub const PARAMETER_FILE_FORMAT: &str = "mrpedal-parameters";

#[derive(Debug, thiserror::Error)]
pub enum ParameterFileError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a valid parameter file: {source}")]
    Json {
        path: String,
        source: serde_json::Error,
    },
    #[error("{path}: format is `{found}`, expected `{PARAMETER_FILE_FORMAT}`")]
    Format { path: String, found: String },
    #[error(
        "{path}: version {found} is newer than this build understands ({PARAMETER_FILE_VERSION})"
    )]
    Version { path: String, found: u32 },
    #[error("{path}: {source}")]
    Invalid { path: String, source: ParamError },
}

impl ParameterFile {
    pub fn new(parameters: SystemParams, comment: Option<String>) -> Self {
        Self {
            format: PARAMETER_FILE_FORMAT.to_string(),
            version: PARAMETER_FILE_VERSION,
            comment,
            parameters,
        }
    }

    /// Parses and validates a parameter file's text; `path` only names it in errors.
    pub fn parse(text: &str, path: &str) -> Result<SystemParams, ParameterFileError> {
        let file: ParameterFile =
            serde_json::from_str(text).map_err(|source| ParameterFileError::Json {
                path: path.to_string(),
                source,
            })?;
        if file.format != PARAMETER_FILE_FORMAT {
            return Err(ParameterFileError::Format {
                path: path.to_string(),
                found: file.format,
            });
        }
        if file.version > PARAMETER_FILE_VERSION {
            return Err(ParameterFileError::Version {
                path: path.to_string(),
                found: file.version,
            });
        }
        file.parameters
            .validate()
            .map_err(|source| ParameterFileError::Invalid {
                path: path.to_string(),
                source,
            })?;
        Ok(file.parameters)
    }

    pub fn load(path: &std::path::Path) -> Result<SystemParams, ParameterFileError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ParameterFileError::Io {
            path: shown.clone(),
            source,
        })?;
        Self::parse(&text, &shown)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("parameters always serialize")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        SystemParams::default().validate().unwrap();
    }

    #[test]
    fn parameter_file_round_trips_and_fills_defaults() {
        let mut p = SystemParams::default();
        p.controller.pid.kp = 2.5;
        let text = ParameterFile::new(p, None).to_json();
        assert_eq!(ParameterFile::parse(&text, "x.json").unwrap(), p);

        let partial = r#"{"format":"mrpedal-parameters","version":1,
            "parameters":{"plant":{"friction":{"force":12.0}}}}"#;
        let q = ParameterFile::parse(partial, "p.json").unwrap();
        assert_eq!(q.plant.friction.force, 12.0);
        assert_eq!(q.plant.coil, Coil::default());
    }

    #[test]
    fn parameter_file_errors_name_the_problem() {
        let bad = r#"{"format":"mrpedal-parameters","version":1,
            "parameters":{"plant":{"coil":{"resistance":-1.0}}}}"#;
        let e = ParameterFile::parse(bad, "p.json").unwrap_err().to_string();
        assert!(
            e.contains("p.json") && e.contains("plant.coil.resistance"),
            "{e}"
        );
        let unknown = r#"{"format":"mrpedal-parameters","version":1,
            "parameters":{"plant":{"coil":{"resistence":1.0}}}}"#;
        let e = ParameterFile::parse(unknown, "p.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("resistence"), "{e}");
        let newer = r#"{"format":"mrpedal-parameters","version":99,"parameters":{}}"#;
        assert!(matches!(
            ParameterFile::parse(newer, "p.json"),
            Err(ParameterFileError::Version { .. })
        ));
    }
}
