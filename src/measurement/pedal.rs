//! The pedal simulator of the paper as a [`ModelUnderTest`]: the record's
//! pedal displacement drives [`PedalSystem`]; closed loop, the model's own
//! controller sets the PWM duty; open loop, the measured coil current is imposed.

use super::data::Measurement;
use super::model::{
    ColumnDef, Drive, EffectInfo, ModelUnderTest, ParamHandle, Prediction, Quantity, RegimeFamily,
};
use super::regimes::{classify, local_slope};
use crate::effects::Effect;
use crate::params::registry::{self, Param};
use crate::params::{ParameterFile, PlantParams, RigNoise, SystemParams};
use crate::system::{CoilDrive, PedalSystem};

/// The pedal simulator with its parameters and effect switches.
#[derive(Clone, Debug)]
pub struct PedalModel {
    pub params: SystemParams,
}

/// The columns of a pedal record (MODEL.md §10).
pub const PEDAL_COLUMNS: [ColumnDef; 7] = [
    ColumnDef {
        name: "pedal_displacement",
        quantity: Quantity::Length,
        required: true,
    },
    ColumnDef {
        name: "pedal_force",
        quantity: Quantity::Force,
        required: true,
    },
    ColumnDef {
        name: "coil_current",
        quantity: Quantity::Current,
        required: true,
    },
    ColumnDef {
        name: "pedal_velocity",
        quantity: Quantity::Velocity,
        required: false,
    },
    ColumnDef {
        name: "pwm_duty",
        quantity: Quantity::Ratio,
        required: false,
    },
    ColumnDef {
        name: "brake_torque",
        quantity: Quantity::Torque,
        required: false,
    },
    ColumnDef {
        name: "vehicle_speed",
        quantity: Quantity::Velocity,
        required: false,
    },
];

/// Half width of the local line that smooths the measured current in open loop, s
/// (short against the 20 ms control period, so the steps stay sharp).
const OPEN_LOOP_SMOOTHING: f64 = 0.003;

/// Velocity below this counts as holding, m/s.
const HOLD_VELOCITY: f64 = 2e-3;

impl PedalModel {
    pub fn new(params: SystemParams) -> Self {
        Self { params }
    }

    fn effect(name: &str) -> Result<Effect, String> {
        Effect::from_name(name).ok_or_else(|| {
            format!(
                "unknown effect `{name}`; known effects: {}",
                Effect::ALL.map(|e| e.name()).join(", ")
            )
        })
    }

    /// The registry entry of a rig-private id (its index in the registry).
    fn accessor(id: usize) -> &'static Param {
        &registry::registry()[id]
    }

    /// Sets a real parameter by its path (`plant.spring.stiffness`, or
    /// `spring.stiffness`) or FMI name, as `--effect-param` does.
    pub fn set_by_path(&mut self, path: &str, value: f64) -> Result<(), String> {
        let param = registry::find(path)
            .or_else(|| registry::find(&format!("plant.{path}")))
            .filter(|p| p.get(&self.params).is_some())
            .ok_or_else(|| {
                format!(
                    "unknown parameter `{path}`; effect parameters: {}",
                    Effect::ALL
                        .iter()
                        .flat_map(|e| e.parameters())
                        .map(|p| p.path.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?;
        param.set(&mut self.params, value);
        Ok(())
    }
}

impl ModelUnderTest for PedalModel {
    fn rig(&self) -> &'static str {
        "pedal"
    }

    fn columns(&self) -> Vec<ColumnDef> {
        PEDAL_COLUMNS.to_vec()
    }

    fn effects(&self) -> Vec<EffectInfo> {
        Effect::ALL
            .iter()
            .map(|e| EffectInfo {
                name: e.name().to_string(),
                description: e.description().to_string(),
            })
            .collect()
    }

    fn is_enabled(&self, effect: &str) -> bool {
        Effect::from_name(effect).is_some_and(|e| self.params.plant.effects.get(e))
    }

    fn set_enabled(&mut self, effect: &str, on: bool) -> Result<(), String> {
        let e = Self::effect(effect)?;
        self.params.plant.effects.set(e, on);
        Ok(())
    }

    fn effect_parameters(&self, effect: &str) -> Vec<ParamHandle> {
        let Some(e) = Effect::from_name(effect) else {
            return Vec::new();
        };
        // The parameters one record can identify: those with fit bounds.
        registry::registry()
            .iter()
            .enumerate()
            .filter(|(_, p)| p.effect == Some(e))
            .filter_map(|(id, p)| {
                let fit = p.fit()?;
                Some(ParamHandle {
                    name: p.path.clone(),
                    unit: p.unit(),
                    effect: Some(e.name().to_string()),
                    id,
                    transform: fit.transform,
                    scale: fit.scale,
                    lower: fit.lower,
                    upper: fit.upper,
                })
            })
            .collect()
    }

    fn get(&self, param: &ParamHandle) -> f64 {
        Self::accessor(param.id)
            .get(&self.params)
            .expect("fitted parameters are real")
    }

    fn set(&mut self, param: &ParamHandle, value: f64) {
        Self::accessor(param.id).set(&mut self.params, value);
    }

    fn simulate(&self, data: &Measurement, drive: Drive) -> Result<Prediction, String> {
        let s = data.require("pedal_displacement")?;
        let raw_current = data.require("coil_current")?;
        // Open loop, the measured current drives the plant: sensor noise on it would
        // otherwise stir the rate-independent hysteresis state at every sample.
        let smoothed;
        let measured_current = if drive == Drive::OpenLoop {
            smoothed = super::regimes::local_line(&data.time, raw_current, OPEN_LOOP_SMOOTHING)
                .into_iter()
                .map(|(v, _)| v)
                .collect::<Vec<f64>>();
            smoothed.as_slice()
        } else {
            raw_current
        };
        let t = &data.time;
        let mut params = self.params;
        params.noise = RigNoise::off();
        let mut system = PedalSystem::new(params, t[0]).map_err(|e| e.to_string())?;
        let n = t.len();
        let mut force = Vec::with_capacity(n);
        let mut current = Vec::with_capacity(n);
        if drive == Drive::OpenLoop {
            system.set_coil_drive(CoilDrive::Current(measured_current[0]));
        }
        for k in 0..n {
            system.set_pedal_displacement(s[k]);
            let out = system.outputs();
            force.push(out.pedal_force);
            current.push(out.true_coil_current);
            if k + 1 < n {
                if drive == Drive::OpenLoop {
                    // The measured current at the end of the step holds over it:
                    // the plant reaches the sample's current at the sample's time.
                    system.set_coil_drive(CoilDrive::Current(measured_current[k + 1]));
                }
                system.do_step(t[k + 1] - t[k]);
            }
        }
        Ok(Prediction {
            force,
            current: (drive == Drive::ClosedLoop).then_some(current),
        })
    }

    fn regimes(&self, data: &Measurement) -> Vec<RegimeFamily> {
        let s = data.channel("pedal_displacement").unwrap_or(&[]);
        let v = match data.channel("pedal_velocity") {
            Some(v) => v.to_vec(),
            None => local_slope(&data.time, s, 0.010),
        };
        let i = data.channel("coil_current").unwrap_or(&[]);
        let di = local_slope(&data.time, i, 0.020);
        let phase = classify(
            "phase",
            &["pressing", "holding", "releasing"],
            v.iter().map(|&v| {
                Some(if v > HOLD_VELOCITY {
                    0
                } else if v < -HOLD_VELOCITY {
                    2
                } else {
                    1
                })
            }),
        );
        // The paper's three ramp velocities are 30, 50, 80 mm/s: split between them.
        let velocity = classify(
            "velocity",
            &["low (<40 mm/s)", "medium (40-65 mm/s)", "high (>65 mm/s)"],
            v.iter().map(|&v| {
                let a = v.abs();
                if a <= HOLD_VELOCITY {
                    None
                } else if a < 0.040 {
                    Some(0)
                } else if a < 0.065 {
                    Some(1)
                } else {
                    Some(2)
                }
            }),
        );
        let stage = classify(
            "bpcc_stage",
            &["OA (0-20 mm)", "AB (20-70 mm)", "BC (70-120 mm)"],
            s.iter().map(|&s| {
                Some(if s < 0.020 {
                    0
                } else if s < 0.070 {
                    1
                } else {
                    2
                })
            }),
        );
        let current = classify(
            "current",
            &["rising", "steady", "falling"],
            di.iter().map(|&d| {
                Some(if d > 0.2 {
                    0
                } else if d < -0.2 {
                    2
                } else {
                    1
                })
            }),
        );
        vec![phase, velocity, stage, current]
    }

    fn parameter_file(&self, comment: Option<String>) -> String {
        let mut params = self.params;
        params.noise = RigNoise::off();
        ParameterFile::new(params, comment).to_json()
    }

    fn clone_box(&self) -> Box<dyn ModelUnderTest> {
        Box::new(self.clone())
    }
}

/// The pedal's plant parameters with exactly `effects` on.
pub fn plant_with(effects: &[Effect]) -> PlantParams {
    PlantParams {
        effects: crate::params::EffectSwitches::only(effects),
        ..Default::default()
    }
}
