//! A bare MR damper on a test machine (issue 5): the damper part of the
//! pedal model expressed at the damper rod, for characterising a damper
//! before it goes into a pedal (the paper's Fig. 5 experiments are of that
//! kind) and for real records such as Dyke's white-noise tests.
//!
//! The machine imposes displacement and velocity; the force is measured at
//! the damper, in both directions; the command is a coil current or a driver
//! voltage. The simplest model is Bingham's (MODEL.md §2 at the rod): a yield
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

use crate::measurement::Measurement;
use crate::measurement::model::{
    ColumnDef, Drive, EffectInfo, ModelUnderTest, ParamHandle, Prediction, Quantity, RegimeFamily,
    Transform,
};
use crate::measurement::regimes::{classify, local_slope};
use crate::plant::approach;

/// Every number of the damper model, SI; the command `u` in A or V.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DamperEffects {
    pub preyield_hysteresis: bool,
    pub command_lag: bool,
    pub lag_asymmetry: bool,
    pub yield_saturation: bool,
    pub accumulator: bool,
    pub inertia: bool,
}

/// The catalogue: name, one line of physics, the parameters it calibrates.
const EFFECTS: [(&str, &str); 6] = [
    (
        "preyield_hysteresis",
        "pre-yield hysteresis of the MR fluid (rate-independent Bouc-Wen in displacement): force-velocity loops, low-velocity roll-off",
    ),
    (
        "command_lag",
        "current driver and coil lag behind the command (first order)",
    ),
    (
        "lag_asymmetry",
        "the driver and coil follow a falling command at another pace than a rising one",
    ),
    (
        "yield_saturation",
        "yield force saturating with the command (magnetic saturation of the fluid)",
    ),
    (
        "accumulator",
        "gas accumulator: stiffness and pre-charge force",
    ),
    ("inertia", "moving mass of rod and piston"),
];

/// Parameter ids (rig-private).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Id {
    YieldForce,
    YieldPerCommand,
    Viscous,
    ViscousPerCommand,
    PreyieldDisplacement,
    PreyieldShape,
    CommandLag,
    CommandLagFall,
    SaturationCommand,
    AccumulatorStiffness,
    AccumulatorForce,
    MovingMass,
}

const IDS: [Id; 12] = [
    Id::YieldForce,
    Id::YieldPerCommand,
    Id::Viscous,
    Id::ViscousPerCommand,
    Id::PreyieldDisplacement,
    Id::PreyieldShape,
    Id::CommandLag,
    Id::CommandLagFall,
    Id::SaturationCommand,
    Id::AccumulatorStiffness,
    Id::AccumulatorForce,
    Id::MovingMass,
];

/// The columns of a damper record.
pub const DAMPER_COLUMNS: [ColumnDef; 4] = [
    ColumnDef {
        name: "displacement",
        quantity: Quantity::Length,
        required: true,
    },
    ColumnDef {
        name: "force",
        quantity: Quantity::Force,
        required: true,
    },
    ColumnDef {
        name: "command",
        quantity: Quantity::Command,
        required: true,
    },
    ColumnDef {
        name: "velocity",
        quantity: Quantity::Velocity,
        required: false,
    },
];

/// Version of the damper parameter file format.
pub const DAMPER_FILE_VERSION: u32 = 1;
pub const DAMPER_FILE_FORMAT: &str = "mrpedal-damper-parameters";

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DamperFile {
    format: String,
    version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    comment: Option<String>,
    /// `A` or `V`: what the command was when the parameters were fitted.
    command_unit: String,
    parameters: DamperRigParams,
}

/// The bare damper as a [`ModelUnderTest`].
#[derive(Clone, Debug)]
pub struct DamperRigModel {
    pub params: DamperRigParams,
    /// `A` or `V`.
    pub command_unit: &'static str,
}

impl DamperRigModel {
    /// The Bingham model (no effect on) with the command in `command_unit` (`A` or `V`).
    pub fn bingham(command_unit: &str) -> Result<Self, String> {
        let unit = match command_unit {
            "A" => "A",
            "V" => "V",
            other => return Err(format!("--command-unit `{other}`: use A or V")),
        };
        Ok(Self {
            params: DamperRigParams::default(),
            command_unit: unit,
        })
    }

    /// A saved damper parameter file.
    pub fn from_json(text: &str, source: &str) -> Result<Self, String> {
        let file: DamperFile = serde_json::from_str(text)
            .map_err(|e| format!("{source}: not a damper parameter file: {e}"))?;
        if file.format != DAMPER_FILE_FORMAT {
            return Err(format!(
                "{source}: format is `{}`, expected `{DAMPER_FILE_FORMAT}`",
                file.format
            ));
        }
        if file.version > DAMPER_FILE_VERSION {
            return Err(format!(
                "{source}: version {} is newer than this build understands ({DAMPER_FILE_VERSION})",
                file.version
            ));
        }
        let mut model = Self::bingham(&file.command_unit)?;
        model.params = file.parameters;
        Ok(model)
    }

    fn field(&mut self, id: Id) -> &mut f64 {
        let p = &mut self.params;
        match id {
            Id::YieldForce => &mut p.yield_force,
            Id::YieldPerCommand => &mut p.yield_force_per_command,
            Id::Viscous => &mut p.viscous,
            Id::ViscousPerCommand => &mut p.viscous_per_command,
            Id::PreyieldDisplacement => &mut p.preyield_displacement,
            Id::PreyieldShape => &mut p.preyield_shape,
            Id::CommandLag => &mut p.command_lag,
            Id::CommandLagFall => &mut p.command_lag_fall,
            Id::SaturationCommand => &mut p.saturation_command,
            Id::AccumulatorStiffness => &mut p.accumulator_stiffness,
            Id::AccumulatorForce => &mut p.accumulator_force,
            Id::MovingMass => &mut p.moving_mass,
        }
    }

    fn switch(&mut self, effect: &str) -> Result<&mut bool, String> {
        let e = &mut self.params.effects;
        Ok(match effect {
            "preyield_hysteresis" => &mut e.preyield_hysteresis,
            "command_lag" => &mut e.command_lag,
            "lag_asymmetry" => &mut e.lag_asymmetry,
            "yield_saturation" => &mut e.yield_saturation,
            "accumulator" => &mut e.accumulator,
            "inertia" => &mut e.inertia,
            other => {
                return Err(format!(
                    "unknown damper effect `{other}`; known: {}",
                    EFFECTS.map(|(n, _)| n).join(", ")
                ));
            }
        })
    }

    fn handle(&self, id: Id, effect: Option<&str>) -> ParamHandle {
        let u = self.command_unit;
        let (name, unit, transform, scale, lower, upper): (&str, &'static str, _, f64, f64, f64) =
            match id {
                Id::YieldForce => ("yield_force", "N", Transform::Linear, 100.0, -1e4, 1e5),
                Id::YieldPerCommand => (
                    "yield_force_per_command",
                    if u == "A" { "N/A" } else { "N/V" },
                    Transform::Linear,
                    400.0,
                    -1e5,
                    1e6,
                ),
                Id::Viscous => ("viscous", "N.s/m", Transform::Linear, 2000.0, -1e5, 1e6),
                Id::ViscousPerCommand => (
                    "viscous_per_command",
                    if u == "A" { "N.s/m/A" } else { "N.s/m/V" },
                    Transform::Linear,
                    400.0,
                    -1e5,
                    1e6,
                ),
                Id::PreyieldDisplacement => (
                    "preyield_displacement",
                    "m",
                    Transform::Log,
                    2e-4,
                    1e-6,
                    0.02,
                ),
                Id::PreyieldShape => ("preyield_shape", "1", Transform::Linear, 0.2, 0.05, 1.0),
                Id::CommandLag => ("command_lag", "s", Transform::Log, 0.01, 1e-4, 1.0),
                Id::CommandLagFall => ("command_lag_fall", "s", Transform::Log, 0.01, 1e-4, 1.0),
                Id::SaturationCommand => (
                    "saturation_command",
                    if u == "A" { "A" } else { "V" },
                    Transform::Log,
                    2.0,
                    0.05,
                    100.0,
                ),
                Id::AccumulatorStiffness => (
                    "accumulator_stiffness",
                    "N/m",
                    Transform::Linear,
                    2000.0,
                    -1e6,
                    1e6,
                ),
                Id::AccumulatorForce => (
                    "accumulator_force",
                    "N",
                    Transform::Linear,
                    100.0,
                    -1e5,
                    1e5,
                ),
                Id::MovingMass => ("moving_mass", "kg", Transform::Linear, 1.0, -100.0, 1000.0),
            };
        ParamHandle {
            name: name.to_string(),
            unit,
            effect: effect.map(str::to_string),
            id: IDS.iter().position(|&x| x == id).unwrap_or(0),
            transform,
            scale,
            lower,
            upper,
        }
    }

    /// Predicted force for the record, N.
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
        "damper"
    }

    fn columns(&self) -> Vec<ColumnDef> {
        DAMPER_COLUMNS.to_vec()
    }

    fn effects(&self) -> Vec<EffectInfo> {
        EFFECTS
            .iter()
            .map(|(name, description)| EffectInfo {
                name: name.to_string(),
                description: description.to_string(),
            })
            .collect()
    }

    fn is_enabled(&self, effect: &str) -> bool {
        self.clone().switch(effect).map(|s| *s).unwrap_or(false)
    }

    fn set_enabled(&mut self, effect: &str, on: bool) -> Result<(), String> {
        *self.switch(effect)? = on;
        Ok(())
    }

    fn effect_parameters(&self, effect: &str) -> Vec<ParamHandle> {
        let ids: &[Id] = match effect {
            "preyield_hysteresis" => &[Id::PreyieldDisplacement, Id::PreyieldShape],
            "command_lag" => &[Id::CommandLag],
            "lag_asymmetry" => &[Id::CommandLagFall],
            "yield_saturation" => &[Id::SaturationCommand],
            "accumulator" => &[Id::AccumulatorStiffness, Id::AccumulatorForce],
            "inertia" => &[Id::MovingMass],
            _ => &[],
        };
        ids.iter()
            .map(|&id| self.handle(id, Some(effect)))
            .collect()
    }

    fn base_parameters(&self) -> Vec<ParamHandle> {
        [
            Id::YieldForce,
            Id::YieldPerCommand,
            Id::Viscous,
            Id::ViscousPerCommand,
        ]
        .iter()
        .map(|&id| self.handle(id, None))
        .collect()
    }

    fn get(&self, param: &ParamHandle) -> f64 {
        *self.clone().field(IDS[param.id])
    }

    fn set(&mut self, param: &ParamHandle, value: f64) {
        *self.field(IDS[param.id]) = value;
    }

    fn simulate(&self, data: &Measurement, _drive: Drive) -> Result<Prediction, String> {
        let x = data.require("displacement")?;
        let command = data.require("command")?;
        let v = match data.channel("velocity") {
            Some(v) => v.to_vec(),
            None => local_slope(&data.time, x, 0.002),
        };
        Ok(Prediction {
            force: self.force(&data.time, x, &v, command),
            current: None,
        })
    }

    /// The machine imposes the motion and the command: there is no controller to close a loop.
    fn drives(&self) -> Vec<Drive> {
        vec![Drive::OpenLoop]
    }

    fn regimes(&self, data: &Measurement) -> Vec<RegimeFamily> {
        let x = data.channel("displacement").unwrap_or(&[]);
        let v = match data.channel("velocity") {
            Some(v) => v.to_vec(),
            None => local_slope(&data.time, x, 0.002),
        };
        let command = data.channel("command").unwrap_or(&[]);
        let slope = local_slope(&data.time, command, 0.003);
        let peak = command
            .iter()
            .fold(0.0f64, |m, c| m.max(c.abs()))
            .max(1e-12);
        let speed = v.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
        let direction = classify(
            "direction",
            &["extension (v > 0)", "compression (v < 0)"],
            v.iter().map(|&v| Some(if v >= 0.0 { 0 } else { 1 })),
        );
        let velocity = classify(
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
        );
        let level = classify(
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
        );
        // A command switch shows as a steep local slope: more than the full range in 50 ms.
        let steep = peak / 0.05;
        let transient = classify(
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
        );
        vec![direction, velocity, level, transient]
    }

    fn parameter_file(&self, comment: Option<String>) -> String {
        let file = DamperFile {
            format: DAMPER_FILE_FORMAT.to_string(),
            version: DAMPER_FILE_VERSION,
            comment,
            command_unit: self.command_unit.to_string(),
            parameters: self.params,
        };
        serde_json::to_string_pretty(&file).expect("parameters always serialize")
    }

    fn clone_box(&self) -> Box<dyn ModelUnderTest> {
        Box::new(self.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let mut m = DamperRigModel::bingham("V").unwrap();
        m.params.effects.command_lag = true;
        m.params.command_lag = 0.007;
        let text = m.parameter_file(Some("test".into()));
        let back = DamperRigModel::from_json(&text, "x.json").unwrap();
        assert_eq!(back.params, m.params);
        assert_eq!(back.command_unit, "V");
        assert!(DamperRigModel::bingham("W").is_err());
    }

    #[test]
    fn bingham_force_is_yield_times_sign_plus_viscous() {
        let m = DamperRigModel::bingham("A").unwrap();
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
