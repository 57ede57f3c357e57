//! Runs a scenario natively: the driver's displacement into the pedal
//! simulator, its brake demand into the vehicle, every sample recorded.
//!
//! The loop is exactly an FMI master's: set the input at `t`, read the
//! outputs, step. A native run and the FMU stepped at the same `dt` agree.

use serde::Serialize;

use crate::params::{ParamError, SystemParams};
use crate::scenario::{Phase, Scenario};
use crate::system::{CoilDrive, Outputs, PedalSystem};
use crate::vehicle::{MrBrake, Vehicle, VehicleKind};

/// Default sample step of a native run, s (1 kHz, as a DAQ would record).
pub const DEFAULT_STEP: f64 = 0.001;

#[derive(Clone, Copy, Debug, Serialize)]
pub struct Sample {
    pub outputs: Outputs,
    pub phase: Phase,
    /// A control update happened at this sample.
    pub control_update: bool,
    /// Brake torque and vehicle speed, for runs with a vehicle.
    pub brake_torque: f64,
    pub vehicle_speed: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Recording {
    pub scenario: String,
    pub samples: Vec<Sample>,
    pub has_vehicle: bool,
}

/// How to run a scenario.
#[derive(Clone)]
pub struct RunOptions {
    pub params: SystemParams,
    /// Sample step, s; must divide nothing in particular (control updates fall on their own grid).
    pub step: f64,
    /// The braking side, for scenarios that have an initial speed.
    pub vehicle: Option<VehicleKind>,
    pub brake: MrBrake,
    /// Imposed coil current against time instead of the controller's PWM (bench tests).
    pub imposed_current: Option<std::sync::Arc<dyn Fn(f64) -> f64 + Send + Sync>>,
}

impl RunOptions {
    pub fn new(params: SystemParams) -> Self {
        Self {
            params,
            step: DEFAULT_STEP,
            vehicle: None,
            brake: MrBrake::default(),
            imposed_current: None,
        }
    }
}

pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<Recording, ParamError> {
    let mut system = PedalSystem::new(options.params, 0.0)?;
    let step = options.step;
    let steps = (scenario.duration() / step).round() as usize;
    let initial_speed = scenario.initial_speed;
    let mut vehicle = match (options.vehicle, initial_speed) {
        (Some(kind), Some(speed)) => Some(Vehicle::new(kind, options.brake, speed)),
        _ => None,
    };
    let period = options.params.controller.pwm_period;
    let mut samples = Vec::with_capacity(steps + 1);
    let mut updates_before = 0u64;
    for k in 0..=steps {
        let t = k as f64 * step;
        system.set_pedal_displacement(scenario.displacement(t));
        if let Some(current) = &options.imposed_current {
            system.set_coil_drive(CoilDrive::Current(current(t)));
        }
        let outputs = system.outputs();
        let updates = ((t / period) + 1e-9).floor() as u64 + 1;
        let control_update = updates != updates_before;
        updates_before = updates;
        let (brake_torque, vehicle_speed) = vehicle
            .as_ref()
            .map(|v| (v.brake_torque, v.speed))
            .unwrap_or((0.0, 0.0));
        samples.push(Sample {
            outputs,
            phase: scenario.phase(t),
            control_update,
            brake_torque,
            vehicle_speed,
        });
        if k < steps {
            system.do_step(step);
            if let Some(v) = vehicle.as_mut() {
                v.advance(outputs.brake_demand, step);
            }
        }
    }
    Ok(Recording {
        scenario: scenario.name.clone(),
        samples,
        has_vehicle: vehicle.is_some(),
    })
}

impl Recording {
    /// Mean absolute force-tracking error against the BPCC over the pressing
    /// phase (the paper's Fig. 12 figure), N.
    pub fn force_tracking_mae(&self, params: &SystemParams) -> f64 {
        let bpcc = crate::controller::Bpcc::new(params.controller.bpcc);
        mean(
            self.samples
                .iter()
                .filter(|s| s.phase == Phase::Pressing)
                .map(|s| (s.outputs.pedal_force - bpcc.force(s.outputs.pedal_displacement)).abs()),
        )
    }

    /// Current difference `I1 − I` at the control updates of the pressing
    /// phase (Fig. 13(b)): `(max |ΔI|, mean |ΔI|)`, A.
    pub fn current_difference(&self) -> (f64, f64) {
        let diffs: Vec<f64> = self
            .samples
            .iter()
            .filter(|s| s.phase == Phase::Pressing && s.control_update)
            .map(|s| (s.outputs.target_current - s.outputs.coil_current).abs())
            .collect();
        let max = diffs.iter().copied().fold(0.0, f64::max);
        (max, mean(diffs.into_iter()))
    }

    /// Time from the first brake demand to standstill, s (None if it never stops).
    pub fn braking_time(&self) -> Option<f64> {
        let start = self.samples.iter().find(|s| s.outputs.brake_demand > 0.0)?;
        let stop = self
            .samples
            .iter()
            .find(|s| s.outputs.time > start.outputs.time && s.vehicle_speed <= 0.0)?;
        Some(stop.outputs.time - start.outputs.time)
    }
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}
