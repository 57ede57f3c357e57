//! A bare MR damper on a test machine (`--rig damper`): the damper part of the
//! pedal model expressed at the damper rod, for characterising a damper
//! before it goes into a pedal (the paper's Fig. 5 experiments are of that
//! kind) and for real records such as Dyke's white-noise tests.
//!
//! The machine imposes displacement and velocity; the force is measured at
//! the damper, in both directions; the command is a coil current or a driver
//! voltage. The simplest model is Bingham's (docs/model.md §2 at the rod): a yield
//! force rising with the command times the sign of the velocity, plus a
//! viscous term rising with the command,
//!
//! `F = (f_y0 + f_y1·u)·sgn(v) + (c_0 + c_1·u)·v`.
//!
//! The switchable effects are those real dampers show:
//! - `preyield_hysteresis`: the sign is replaced by a rate-independent
//!   Bouc–Wen state (n = 1) in displacement, the same pre-yield law as the
//!   pedal's MR fluid (`dz/dx = (1 − |z|·(β·sgn(ẋz) + 1 − β))/x_pre`), which
//!   makes the force–velocity loops and their low-velocity roll-off;
//! - `command_lag`: the current driver and the coil lag the command
//!   (first order, exact between samples, as the pedal's `coil_lag`);
//! - `yield_saturation`: the MR fluid saturates, `u → u_sat·tanh(u/u_sat)`
//!   (as `B(I)` does in the pedal);
//! - `accumulator`: gas-accumulator stiffness and pre-charge force, `k·x + f_0`;
//! - `inertia`: moving mass, `m·a` (as the pedal's `inertia`).

use serde::{Deserialize, Serialize};

use super::{RigEntry, RigOptions};
use crate::catalogue::Catalogue;
use crate::measurement::data::Measurement;
use crate::measurement::error::{MeasurementError, Result};
use crate::measurement::model::{
    Channels, ColumnDef, Drive, EffectId, EffectInfo, ModelUnderTest, ParamId, ParamInfo,
    Prediction, Quantity, RegimeFamily,
};
use crate::measurement::regimes::{classify, local_slope};
use crate::plant::approach;
use crate::versioned::{FileFormat, VersionedFile};

mod registry;
pub use registry::{DamperEffect, DamperSensor};
use registry::{AMPERE_PARAMETERS, EFFECTS, PARAMETERS, VOLT_PARAMETERS};

/// The damper in the rig list.
pub const RIG: RigEntry = RigEntry {
    name: "damper",
    description: "a bare MR damper on a test machine (displacement, force, command)",
    build,
};

/// Bingham's model with the command in `--command-unit`, or a saved damper file.
fn build(options: &RigOptions, _record: Option<&Measurement>) -> Result<Box<dyn ModelUnderTest>> {
    if options.controller.is_some() {
        return Err(MeasurementError::option(
            "--controller",
            "an option of the pedal rig; a test machine imposes motion and command",
        ));
    }
    let unit = options.command_unit.map(CommandUnit::parse).transpose()?;
    let model = match options.params {
        Some(path) => {
            let model = DamperRigModel::from_file(VersionedFile::load(path)?);
            if let Some(u) = unit
                && u != model.command_unit
            {
                return Err(MeasurementError::option(
                    format!("--command-unit {}", u.name()),
                    format!(
                        "{} was fitted with the command in {}; drop --command-unit or refit",
                        path.display(),
                        model.command_unit.name()
                    ),
                ));
            }
            model
        }
        None => DamperRigModel::bingham(unit.unwrap_or(CommandUnit::Ampere)),
    };
    Ok(Box::new(model))
}

crate::catalogue! {
    serde;
    /// What the command is: a coil current or a driver voltage.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, schemars::JsonSchema)]
    pub enum CommandUnit {
        Ampere = "A": "coil current",
        Volt = "V": "driver voltage",
    }
}

impl CommandUnit {
    pub fn parse(text: &str) -> Result<Self> {
        Self::named(text.trim()).ok_or_else(|| {
            let each = Self::ALL.map(|u| format!("{} ({})", u.name(), u.description()));
            MeasurementError::option(
                format!("--command-unit `{}`", text.trim()),
                format!("use {}", each.join(" or ")),
            )
        })
    }

    fn quantity(self) -> Quantity {
        match self {
            Self::Ampere => Quantity::Current,
            Self::Volt => Quantity::Voltage,
        }
    }
}

/// Every number of the damper model, SI; the command `u` in A or V.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DamperRigParams {
    pub effects: DamperEffects,
    /// Yield force at zero command, N.
    pub yield_force: f64,
    /// Yield force per command unit, N/A or N/V.
    pub yield_force_per_command: f64,
    /// Viscous coefficient at zero command, N·s/m.
    pub viscous: f64,
    /// Viscous coefficient per command unit, N·s/m per A or V.
    pub viscous_per_command: f64,
    /// Pre-yield displacement `x_pre` of the Bouc–Wen law, m.
    pub preyield_displacement: f64,
    /// Bouc–Wen shape β ∈ [0, 1] (0.5: Dahl; larger: faster unloading).
    pub preyield_shape: f64,
    /// Time constant of the driver and coil behind the command, s
    /// (while the command rises, when `lag_asymmetry` is on).
    pub command_lag: f64,
    /// Time constant while the command falls, with `lag_asymmetry`, s.
    pub command_lag_fall: f64,
    /// Command at which the yield force saturates, A or V.
    pub saturation_command: f64,
    /// Accumulator stiffness, N/m.
    pub accumulator_stiffness: f64,
    /// Accumulator pre-charge force, N.
    pub accumulator_force: f64,
    /// Moving mass, kg.
    pub moving_mass: f64,
    /// The machine's sensors, as the `sensor_*` candidates fit them.
    pub sensor: DamperSensors,
}

/// What the machine's sensors add to the record: `F_read = gain·F + offset`,
/// the displacement and the command read with a zero offset each.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DamperSensors {
    /// Force reading at zero force, N.
    pub force_offset: f64,
    /// Force reading per newton, 1.
    pub force_gain: f64,
    /// Displacement reading at the true zero, m.
    pub displacement_offset: f64,
    /// Command reading at zero command, A or V.
    pub command_offset: f64,
}

impl Default for DamperSensors {
    /// Sensors that read true.
    fn default() -> Self {
        Self {
            force_offset: 0.0,
            force_gain: 1.0,
            displacement_offset: 0.0,
            command_offset: 0.0,
        }
    }
}

impl Default for DamperRigParams {
    /// Starting values of the order of Spencer et al.'s prototype damper (1997).
    fn default() -> Self {
        Self {
            effects: DamperEffects::default(),
            yield_force: 100.0,
            yield_force_per_command: 450.0,
            viscous: 2000.0,
            viscous_per_command: 400.0,
            preyield_displacement: 2e-4,
            preyield_shape: 0.5,
            command_lag: 0.01,
            command_lag_fall: 0.01,
            saturation_command: 2.0,
            accumulator_stiffness: 2000.0,
            accumulator_force: 0.0,
            moving_mass: 1.0,
            sensor: DamperSensors::default(),
        }
    }
}

/// The effect switches as the parameter file stores them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DamperEffects {
    pub preyield_hysteresis: bool,
    pub command_lag: bool,
    pub lag_asymmetry: bool,
    pub yield_saturation: bool,
    pub accumulator: bool,
    pub inertia: bool,
}

impl DamperEffects {
    fn switch(&mut self, effect: DamperEffect) -> &mut bool {
        match effect {
            DamperEffect::PreyieldHysteresis => &mut self.preyield_hysteresis,
            DamperEffect::CommandLag => &mut self.command_lag,
            DamperEffect::LagAsymmetry => &mut self.lag_asymmetry,
            DamperEffect::YieldSaturation => &mut self.yield_saturation,
            DamperEffect::Accumulator => &mut self.accumulator,
            DamperEffect::Inertia => &mut self.inertia,
        }
    }

    pub fn get(&self, effect: DamperEffect) -> bool {
        *self.clone().switch(effect)
    }

    pub fn set(&mut self, effect: DamperEffect, on: bool) {
        *self.switch(effect) = on;
    }
}

/// The columns of a damper record; the command's quantity is its unit's.
/// Plausible spreads: a stroke of a tenth of a millimetre to a metre, a
/// force of at least a newton, a command below 100 A or 1000 V.
fn columns(unit: CommandUnit) -> Vec<ColumnDef> {
    let command = match unit {
        CommandUnit::Ampere => (1e-3, 1.0, 100.0),
        CommandUnit::Volt => (1e-3, 2.0, 1000.0),
    };
    vec![
        ColumnDef::required("displacement", Quantity::Length).spanning(1e-4, 0.01, 1.0),
        ColumnDef::required("force", Quantity::Force).spanning(1.0, 1000.0, 1e6),
        ColumnDef::required("command", unit.quantity()).spanning(command.0, command.1, command.2),
        ColumnDef::optional("velocity", Quantity::Velocity).spanning(1e-4, 0.1, 100.0),
    ]
}

/// The damper's parameter file (`mrpedal-damper-parameters`, version 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DamperFile {
    /// What the command was when the parameters were fitted.
    pub command_unit: CommandUnit,
    pub parameters: DamperRigParams,
}

impl FileFormat for DamperFile {
    const FORMAT: &'static str = "mrpedal-damper-parameters";
    const VERSION: u32 = 1;
}

/// The bare damper as a [`ModelUnderTest`].
#[derive(Clone, Debug)]
pub struct DamperRigModel {
    pub params: DamperRigParams,
    pub command_unit: CommandUnit,
    /// Which sensor faults ([`DamperSensor::ALL`] order) the model has; off,
    /// a fault is taken at its default whatever `params.sensor` holds.
    pub sensors: [bool; DamperSensor::ALL.len()],
}

impl DamperRigModel {
    /// The Bingham model (no effect on) with the command in `command_unit`.
    pub fn bingham(command_unit: CommandUnit) -> Self {
        Self::new(DamperRigParams::default(), command_unit)
    }

    /// The model of `params`; a sensor fault away from its default is switched on.
    pub fn new(params: DamperRigParams, command_unit: CommandUnit) -> Self {
        let default = DamperRigParams::default();
        let sensors = DamperSensor::ALL.map(|s| {
            let get = s.field().get;
            get(&params) != get(&default)
        });
        Self {
            params,
            command_unit,
            sensors,
        }
    }

    /// The model a saved damper parameter file holds.
    pub fn from_file(file: VersionedFile<DamperFile>) -> Self {
        Self::new(file.body.parameters, file.body.command_unit)
    }

    /// The sensors as the model has them: the faults that are off read true.
    pub fn effective_sensors(&self) -> DamperSensors {
        let (mut params, default) = (self.params, DamperRigParams::default());
        for (s, on) in DamperSensor::ALL.into_iter().zip(self.sensors) {
            if !on {
                let field = s.field();
                (field.set)(&mut params, (field.get)(&default));
            }
        }
        params.sensor
    }

    /// The damper's force for true motion and command, N (no sensor in between).
    pub fn force(&self, time: &[f64], x: &[f64], v: &[f64], command: &[f64]) -> Vec<f64> {
        // Acceleration as the local slope of the velocity over ±1 ms: a plain
        // difference of a measured velocity would feed its noise, amplified, into m·a.
        let acceleration = if self.params.effects.inertia {
            local_slope(time, v, 0.001)
        } else {
            Vec::new()
        };
        let p = &self.params;
        let fx = &p.effects;
        let n = time.len();
        let mut out = Vec::with_capacity(n);
        let mut u = command.first().copied().unwrap_or(0.0);
        let mut z = 0.0;
        for k in 0..n {
            let dt = if k > 0 { time[k] - time[k - 1] } else { 0.0 };
            // The command sample holds over the interval; the lagged command follows it exactly.
            if k == 0 || !(fx.command_lag || fx.lag_asymmetry) {
                u = command[k];
            } else {
                let target = command[k - 1];
                let falling = target.abs() < u.abs();
                let lag = match (falling && fx.lag_asymmetry, fx.command_lag) {
                    (true, _) => p.command_lag_fall,
                    (false, true) => p.command_lag,
                    (false, false) => 0.0, // only the fall lags
                };
                u = if lag > 0.0 {
                    approach(u, target, dt / lag)
                } else {
                    target
                };
            }
            let mut level = u.abs();
            if fx.yield_saturation {
                level = p.saturation_command * (level / p.saturation_command).tanh();
            }
            let direction = if fx.preyield_hysteresis {
                if k > 0 {
                    z = bouc_wen(
                        z,
                        x[k] - x[k - 1],
                        p.preyield_displacement,
                        p.preyield_shape,
                    );
                }
                z
            } else if v[k] > 0.0 {
                1.0
            } else if v[k] < 0.0 {
                -1.0
            } else {
                0.0
            };
            let mut f = (p.yield_force + p.yield_force_per_command * level) * direction
                + (p.viscous + p.viscous_per_command * level) * v[k];
            if fx.accumulator {
                f += p.accumulator_stiffness * x[k] + p.accumulator_force;
            }
            if fx.inertia {
                f += p.moving_mass * acceleration[k];
            }
            out.push(f);
        }
        out
    }
}

/// The rate-independent Bouc–Wen law with n = 1 over a displacement
/// increment `dx`, exact: with `w = z·sgn(dx)` and `ξ = |dx|/x_pre`,
/// `dw/dξ = 1 − w` while `w ≥ 0` (loading) and `dw/dξ = 1 + (1 − 2β)·w`
/// while `w < 0` (unloading).
fn bouc_wen(z: f64, dx: f64, x_pre: f64, beta: f64) -> f64 {
    if dx == 0.0 {
        return z;
    }
    let sign = dx.signum();
    let mut w = z * sign;
    let mut xi = dx.abs() / x_pre;
    if w < 0.0 {
        let a = 1.0 - 2.0 * beta;
        // Distance to w = 0 and the state after min(ξ, that distance).
        let to_zero = if a.abs() < 1e-12 {
            -w
        } else if 1.0 + a * w > 0.0 {
            -(1.0 + a * w).ln() / a
        } else {
            f64::INFINITY // β = 0 at z = ∓1: the state never unloads
        };
        if xi < to_zero {
            w = if a.abs() < 1e-12 {
                w + xi
            } else {
                (w + 1.0 / a) * (a * xi).exp() - 1.0 / a
            };
            return w * sign;
        }
        xi -= to_zero;
        w = 0.0;
    }
    w = approach(w, 1.0, xi);
    w * sign
}

impl ModelUnderTest for DamperRigModel {
    fn rig(&self) -> &'static str {
        RIG.name
    }

    fn columns(&self) -> Vec<ColumnDef> {
        columns(self.command_unit)
    }

    fn channels(&self) -> Channels {
        Channels {
            force: "force",
            command: "command",
            displacement: "displacement",
            velocity: Some("velocity"),
        }
    }

    fn effects(&self) -> &'static [EffectInfo] {
        &EFFECTS
    }

    fn parameters(&self) -> &'static [ParamInfo] {
        match self.command_unit {
            CommandUnit::Ampere => &AMPERE_PARAMETERS,
            CommandUnit::Volt => &VOLT_PARAMETERS,
        }
    }

    fn is_enabled(&self, effect: EffectId) -> bool {
        match DamperEffect::ALL.get(effect.0) {
            Some(&e) => self.params.effects.get(e),
            None => self.sensors[effect.0 - DamperEffect::ALL.len()],
        }
    }

    fn set_enabled(&mut self, effect: EffectId, on: bool) {
        match DamperEffect::ALL.get(effect.0) {
            Some(&e) => self.params.effects.set(e, on),
            None => self.sensors[effect.0 - DamperEffect::ALL.len()] = on,
        }
    }

    fn get(&self, param: ParamId) -> f64 {
        (PARAMETERS[param.0].field.get)(&self.params)
    }

    fn set(&mut self, param: ParamId, value: f64) {
        (PARAMETERS[param.0].field.set)(&mut self.params, value);
    }

    /// The record holds the sensors' readings: the damper sees the true motion
    /// and command, the load cell reads its gain and offset on the true force.
    fn simulate(&self, data: &Measurement, _drive: Drive) -> Result<Prediction> {
        let sensor = self.effective_sensors();
        let shifted = |reading: &[f64], offset: f64| -> Vec<f64> {
            reading.iter().map(|r| r - offset).collect()
        };
        let x = shifted(data.require("displacement")?, sensor.displacement_offset);
        let command = shifted(data.require("command")?, sensor.command_offset);
        let force = self.force(&data.time, &x, &self.velocity(data), &command);
        Ok(Prediction {
            force: force
                .into_iter()
                .map(|f| sensor.force_gain * f + sensor.force_offset)
                .collect(),
            current: None,
        })
    }

    /// The machine imposes the motion and the command: there is no controller to close a loop.
    fn drives(&self) -> &'static [Drive] {
        &[Drive::OpenLoop]
    }

    fn velocity(&self, data: &Measurement) -> Vec<f64> {
        match data.channel("velocity") {
            Some(v) => v.to_vec(),
            None => local_slope(
                &data.time,
                data.channel("displacement").unwrap_or(&[]),
                0.002,
            ),
        }
    }

    fn regimes(&self, data: &Measurement) -> Vec<RegimeFamily> {
        let v = self.velocity(data);
        let command = data.channel("command").unwrap_or(&[]);
        vec![
            direction_regimes(&v),
            velocity_regimes(&v),
            command_regimes(command),
            command_change_regimes(&data.time, command),
        ]
    }

    /// A few loops of a white-noise test: legible where the whole record is a blur.
    fn report_window(&self) -> Option<f64> {
        Some(0.15)
    }

    /// The parameters the model runs with: a sensor fault that is off at its default.
    fn parameter_file(&self, comment: Option<String>) -> Result<String> {
        let file = DamperFile {
            command_unit: self.command_unit,
            parameters: DamperRigParams {
                sensor: self.effective_sensors(),
                ..self.params
            },
        };
        Ok(VersionedFile::new(file, comment).to_json()?)
    }

    fn clone_box(&self) -> Box<dyn ModelUnderTest> {
        Box::new(self.clone())
    }
}

fn direction_regimes(v: &[f64]) -> RegimeFamily {
    classify(
        "direction",
        &["extension (v > 0)", "compression (v < 0)"],
        v.iter().map(|&v| Some(if v >= 0.0 { 0 } else { 1 })),
    )
}

/// Speed relative to the record's largest.
fn velocity_regimes(v: &[f64]) -> RegimeFamily {
    let speed = v.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
    classify(
        "velocity",
        &[
            "near reversal (|v| < 5 % of max)",
            "low (5-25 %)",
            "medium (25-50 %)",
            "high (> 50 %)",
        ],
        v.iter().map(|&v| {
            let r = v.abs() / speed;
            Some(if r < 0.05 {
                0
            } else if r < 0.25 {
                1
            } else if r < 0.5 {
                2
            } else {
                3
            })
        }),
    )
}

fn peak(command: &[f64]) -> f64 {
    command
        .iter()
        .fold(0.0f64, |m, c| m.max(c.abs()))
        .max(1e-12)
}

/// Command level relative to the record's largest.
fn command_regimes(command: &[f64]) -> RegimeFamily {
    let peak = peak(command);
    classify(
        "command",
        &["low (< 1/3 of max)", "mid", "high (> 2/3 of max)"],
        command.iter().map(|&c| {
            let r = c.abs() / peak;
            Some(if r < 1.0 / 3.0 {
                0
            } else if r < 2.0 / 3.0 {
                1
            } else {
                2
            })
        }),
    )
}

fn command_change_regimes(time: &[f64], command: &[f64]) -> RegimeFamily {
    let slope = local_slope(time, command, 0.003);
    // A command switch shows as a steep local slope: more than the full range in 50 ms.
    let steep = peak(command) / 0.05;
    classify(
        "command_change",
        &["rising", "steady", "falling"],
        slope.iter().map(|&d| {
            Some(if d > steep {
                0
            } else if d < -steep {
                2
            } else {
                1
            })
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measurement::model::EffectKind;

    #[test]
    fn bouc_wen_with_half_shape_is_dahl_and_saturates() {
        // β = 0.5: dz/dx = (1 − z·sgn(dx))/x_pre, the pedal's pre-yield law.
        let x_pre = 1e-3;
        let mut z = 0.0;
        let mut dahl = 0.0;
        for _ in 0..100 {
            z = bouc_wen(z, 1e-4, x_pre, 0.5);
            dahl = approach(dahl, 1.0, 0.1);
        }
        assert!((z - dahl).abs() < 1e-12);
        // Reversal: unloading from +1 reaches 0 after x_pre (β = 0.5: dw/dξ = 1).
        let back = bouc_wen(1.0, -x_pre, x_pre, 0.5);
        assert!(back.abs() < 1e-12, "{back}");
        // Any shape: a long travel saturates at ±1, and splitting the travel changes nothing.
        for beta in [0.05, 0.3, 0.5, 0.8, 1.0] {
            assert!((bouc_wen(-1.0, 0.05, x_pre, beta) - 1.0).abs() < 1e-9);
            let one = bouc_wen(-0.7, 1.3e-3, x_pre, beta);
            let two = bouc_wen(bouc_wen(-0.7, 0.4e-3, x_pre, beta), 0.9e-3, x_pre, beta);
            assert!((one - two).abs() < 1e-12, "β = {beta}: {one} vs {two}");
        }
    }

    #[test]
    fn parameter_file_round_trips() {
        let mut m = DamperRigModel::bingham(CommandUnit::Volt);
        m.set_enabled(DamperEffect::CommandLag.id(), true);
        m.params.command_lag = 0.007;
        let text = m.parameter_file(Some("test".into())).unwrap();
        let back = DamperRigModel::from_file(VersionedFile::parse(&text, "x.json").unwrap());
        assert_eq!(back.params, m.params);
        assert!(back.params.effects.command_lag);
        assert_eq!(back.command_unit, CommandUnit::Volt);
        assert!(CommandUnit::parse("W").is_err());
        // The catalogue's names are the file's field paths, but for the
        // sensors, nested in the file (`sensor_force_offset` at `sensor.force_offset`).
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        let at = |name: &str| {
            name.replacen("sensor_", "sensor.", 1)
                .split('.')
                .fold(&value["parameters"], |node, key| &node[key])
                .clone()
        };
        for p in m.parameters() {
            assert!(at(p.name).is_number(), "{}", p.name);
        }
        for e in m.effects() {
            match e.kind {
                EffectKind::Physical => {
                    assert!(value["parameters"]["effects"][e.name].is_boolean(), "{}", e.name)
                }
                // A sensor fault is on when its value is not the default.
                EffectKind::Sensor => assert!(at(e.name).is_number(), "{}", e.name),
            }
        }
    }

    #[test]
    fn sensor_faults_read_the_true_force_and_round_trip() {
        let mut m = DamperRigModel::bingham(CommandUnit::Ampere);
        let (t, x, v, u) = ([0.0, 0.001], [0.0, 1e-5], [0.01, 0.01], [1.0, 1.0]);
        let truth = m.force(&t, &x, &v, &u);
        let mut data = Measurement {
            time: t.to_vec(),
            ..Default::default()
        };
        for (name, values) in [("displacement", &x), ("velocity", &v), ("command", &u)] {
            data.channels.insert(name.into(), values.to_vec());
        }
        m.params.sensor.force_gain = 1.1;
        m.params.sensor.force_offset = 5.0;
        // Off, the faults are ignored; on, the load cell reads 1.1·F + 5.
        let off = m.simulate(&data, Drive::OpenLoop).unwrap().force;
        assert_eq!(off, truth);
        m.set_enabled(m.effect("sensor_force_gain").unwrap(), true);
        m.set_enabled(m.effect("sensor_force_offset").unwrap(), true);
        let on = m.simulate(&data, Drive::OpenLoop).unwrap().force;
        assert!((on[0] - (1.1 * truth[0] + 5.0)).abs() < 1e-9);
        let text = m.parameter_file(None).unwrap();
        let back = DamperRigModel::from_file(VersionedFile::parse(&text, "x.json").unwrap());
        assert_eq!(back.sensors, [true, true, false, false]);
    }

    #[test]
    fn bingham_force_is_yield_times_sign_plus_viscous() {
        let m = DamperRigModel::bingham(CommandUnit::Ampere);
        let f = m.force(&[0.0, 0.001], &[0.0, 1e-5], &[0.01, -0.01], &[1.0, 1.0]);
        let p = m.params;
        assert!(
            (f[0]
                - (p.yield_force
                    + p.yield_force_per_command
                    + (p.viscous + p.viscous_per_command) * 0.01))
                .abs()
                < 1e-9
        );
        assert!(
            (f[1]
                + (p.yield_force
                    + p.yield_force_per_command
                    + (p.viscous + p.viscous_per_command) * 0.01))
                .abs()
                < 1e-9
        );
    }
}
