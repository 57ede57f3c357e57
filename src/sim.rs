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

/// Ok if `step` can be a run's sample step with `params`; else why not.
pub fn check_step(step: f64, params: &SystemParams) -> Result<(), String> {
    let period = params.controller.pwm_period;
    if step.is_finite() && step > 0.0 && step <= period {
        Ok(())
    } else {
        Err(format!(
            "must be > 0 and at most the PWM period ({period} s)"
        ))
    }
}

pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<Recording, ParamError> {
    let mut system = PedalSystem::new(options.params, 0.0)?;
    Ok(record(&mut system, scenario, options, Clock::Fresh))
}

/// The run's figures without keeping its samples: what a study of many
/// runs needs (no recording to allocate), computed as [`Recording::figures`] does.
pub fn figures(scenario: &Scenario, options: &RunOptions) -> Result<Figures, ParamError> {
    let mut sums = FigureSums::new(Some(&options.params));
    let has_vehicle = drive(scenario, options, |sample| sums.add(sample))?;
    Ok(sums.figures(has_vehicle))
}

/// The loop of every native run: hands each sample to `sink`, in time
/// order; true if a vehicle was attached (the scenario brakes one).
pub fn drive(
    scenario: &Scenario,
    options: &RunOptions,
    sink: impl FnMut(&Sample),
) -> Result<bool, ParamError> {
    let mut system = PedalSystem::new(options.params, 0.0)?;
    Ok(drive_on(&mut system, scenario, options, Clock::Fresh, sink))
}

/// A run of `scenario` on `system` as it is (a system that has driven other
/// scenarios before, at time `start` on the control grid), recorded with
/// its times starting at 0; `options.params` are the system's.
pub fn record_on(
    system: &mut PedalSystem,
    scenario: &Scenario,
    options: &RunOptions,
    start: f64,
) -> Recording {
    record(system, scenario, options, Clock::From(start))
}

fn record(
    system: &mut PedalSystem,
    scenario: &Scenario,
    options: &RunOptions,
    clock: Clock,
) -> Recording {
    let steps = (scenario.duration() / options.step).round() as usize;
    let mut samples = Vec::with_capacity(steps + 1);
    let has_vehicle = drive_on(system, scenario, options, clock, |s| samples.push(*s));
    Recording {
        scenario: scenario.name.clone(),
        samples,
        has_vehicle,
    }
}

/// How [`drive_on`] steps the system.
#[derive(Clone, Copy)]
enum Clock {
    /// A fresh system at time 0: by the sample step.
    Fresh,
    /// A system that has run before, from this time: [`step_to`]
    /// `start + k·step`; sample times are shifted to start at 0.
    From(f64),
}

/// Steps to the communication point `time`, as a master does that keeps
/// its own time `k·h`: a minute of 1 ms steps summed would drift past the
/// tolerance of the control grid (docs/model.md §6, Timing).
pub fn step_to(system: &mut PedalSystem, time: f64) {
    system.do_step(time - system.time());
}

fn drive_on(
    system: &mut PedalSystem,
    scenario: &Scenario,
    options: &RunOptions,
    clock: Clock,
    mut sink: impl FnMut(&Sample),
) -> bool {
    let step = options.step;
    let steps = (scenario.duration() / step).round() as usize;
    let initial_speed = scenario.initial_speed;
    let mut vehicle = match (options.vehicle, initial_speed) {
        (Some(kind), Some(speed)) => Some(Vehicle::new(kind, options.brake, speed)),
        _ => None,
    };
    let period = options.params.controller.pwm_period;
    let mut updates_before = 0u64;
    for k in 0..=steps {
        let t = k as f64 * step;
        system.set_pedal_displacement(scenario.displacement(t));
        if let Some(current) = &options.imposed_current {
            system.set_coil_drive(CoilDrive::Current(current(t)));
        }
        let mut outputs = system.outputs();
        if let Clock::From(start) = clock {
            outputs.time -= start;
        }
        // The scenario starts on the control grid, so its updates count from t = 0.
        let updates = ((t / period) + 1e-9).floor() as u64 + 1;
        let control_update = updates != updates_before;
        updates_before = updates;
        let (brake_torque, vehicle_speed) = vehicle
            .as_ref()
            .map(|v| (v.brake_torque, v.speed))
            .unwrap_or((0.0, 0.0));
        sink(&Sample {
            outputs,
            phase: scenario.phase(t),
            control_update,
            brake_torque,
            vehicle_speed,
        });
        if k < steps {
            match clock {
                Clock::Fresh => system.do_step(step),
                Clock::From(start) => step_to(system, start + (k + 1) as f64 * step),
            }
            if let Some(v) = vehicle.as_mut() {
                v.advance(outputs.brake_demand, step);
            }
        }
    }
    vehicle.is_some()
}

/// The figures a run is judged by (the paper's Fig. 12, 13(b) and 15).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Figures {
    /// Mean absolute force-tracking error against the BPCC over the pressing phase, N.
    pub mae_force: f64,
    /// Largest `|I1 − I|` at the control updates of the pressing phase, A.
    pub current_difference_max: f64,
    /// Mean `|I1 − I|` at the same updates, A.
    pub current_difference_mae: f64,
    /// From the first brake demand to standstill, s: only where a vehicle is
    /// attached, and None if it never stops.
    pub braking_time: Option<f64>,
    /// Largest pedal force the sensor read, N.
    pub peak_force: f64,
}

impl Figures {
    /// The figures' names, in the order of [`Figures::values`].
    pub const NAMES: [&'static str; 5] = [
        "mae_force",
        "current_difference_max",
        "current_difference_mae",
        "braking_time",
        "peak_force",
    ];

    /// The figures in the order of [`Figures::NAMES`]; None: no braking time.
    pub fn values(&self) -> [Option<f64>; 5] {
        [
            Some(self.mae_force),
            Some(self.current_difference_max),
            Some(self.current_difference_mae),
            self.braking_time,
            Some(self.peak_force),
        ]
    }
}

/// The figures summed up sample by sample, in time order, so a recording
/// and a run that keeps no samples get them bit for bit alike.
struct FigureSums {
    /// The curve the force is tracked against; None: no tracking error wanted.
    bpcc: Option<crate::controller::Bpcc>,
    tracking: Mean,
    current: Mean,
    current_max: f64,
    /// Time of the first sample with a brake demand, and of standstill after it.
    braking: (Option<f64>, Option<f64>),
    peak_force: f64,
}

impl FigureSums {
    fn new(params: Option<&SystemParams>) -> Self {
        Self {
            bpcc: params.map(|p| crate::controller::Bpcc::new(p.controller.bpcc)),
            tracking: Mean::default(),
            current: Mean::default(),
            current_max: 0.0,
            braking: (None, None),
            peak_force: f64::NEG_INFINITY,
        }
    }

    fn add(&mut self, s: &Sample) {
        let o = &s.outputs;
        if s.phase == Phase::Pressing {
            if let Some(bpcc) = &self.bpcc {
                self.tracking
                    .add((o.pedal_force - bpcc.force(o.pedal_displacement)).abs());
            }
            if s.control_update {
                let difference = (o.target_current - o.coil_current).abs();
                self.current_max = self.current_max.max(difference);
                self.current.add(difference);
            }
        }
        self.braking = match self.braking {
            (None, _) if o.brake_demand > 0.0 => (Some(o.time), None),
            (Some(start), None) if o.time > start && s.vehicle_speed <= 0.0 => {
                (Some(start), Some(o.time))
            }
            unchanged => unchanged,
        };
        self.peak_force = self.peak_force.max(o.pedal_force);
    }

    fn braking_time(&self) -> Option<f64> {
        match self.braking {
            (Some(start), Some(stop)) => Some(stop - start),
            _ => None,
        }
    }

    fn figures(&self, has_vehicle: bool) -> Figures {
        Figures {
            mae_force: self.tracking.value(),
            current_difference_max: self.current_max,
            current_difference_mae: self.current.value(),
            braking_time: self.braking_time().filter(|_| has_vehicle),
            peak_force: self.peak_force,
        }
    }
}

impl Recording {
    fn sums(&self, params: Option<&SystemParams>) -> FigureSums {
        let mut sums = FigureSums::new(params);
        self.samples.iter().for_each(|s| sums.add(s));
        sums
    }

    /// The run's figures (`params`: the run's, for the BPCC the error is measured against).
    pub fn figures(&self, params: &SystemParams) -> Figures {
        self.sums(Some(params)).figures(self.has_vehicle)
    }

    /// Mean absolute force-tracking error against the BPCC over the pressing
    /// phase (the paper's Fig. 12 figure), N.
    pub fn force_tracking_mae(&self, params: &SystemParams) -> f64 {
        self.figures(params).mae_force
    }

    /// Current difference `I1 − I` at the control updates of the pressing
    /// phase (Fig. 13(b)): `(max |ΔI|, mean |ΔI|)`, A.
    pub fn current_difference(&self) -> (f64, f64) {
        let f = self.sums(None).figures(self.has_vehicle);
        (f.current_difference_max, f.current_difference_mae)
    }

    /// Time from the first brake demand to standstill, s (None if it never
    /// stops). Read on a run without a vehicle, where the speed is 0, it is
    /// the first sample step after the demand.
    pub fn braking_time(&self) -> Option<f64> {
        self.sums(None).braking_time()
    }
}

/// A mean summed in order.
#[derive(Default)]
struct Mean {
    sum: f64,
    n: usize,
}

impl Mean {
    fn add(&mut self, value: f64) {
        self.sum += value;
        self.n += 1;
    }

    /// NaN when nothing was added.
    fn value(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.sum / self.n as f64
        }
    }
}
