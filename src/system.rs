//! The pedal simulator as a whole: plant, controller and sensors on one
//! clock. This is what the FMU wraps and what every command-line run steps.
//!
//! Semantics (the same natively and through FMI):
//! - The displacement set at time `t` is the pedal position from `t` on
//!   (held until the next sample). Velocity is the backward difference over
//!   the time since the previous sample.
//! - Control updates fall at `t = n·pwm_period` exactly, inside a step if
//!   need be. The update at `t` sees the displacement set at `t`.
//! - Everything that happens at `t` (the new input, a control update due at
//!   `t`, the sensor readings) is part of the state at `t`: the outputs
//!   reflect it before `do_step` is called. See [`PedalSystem::settle`].
//!
//! Nothing here allocates: a step costs a handful of `exp` calls.

use serde::{Deserialize, Serialize};

use crate::controller::{ControlOutput, Controller};
use crate::params::{ParamError, SystemParams, shown};
use crate::plant::{ForceBreakdown, Plant};
use crate::rig::Rig;

/// Signals of the pedal simulator at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Time, s.
    pub time: f64,
    /// Pedal displacement (true), m.
    pub pedal_displacement: f64,
    /// Pedal velocity (true, backward difference of the input), m/s.
    pub pedal_velocity: f64,
    /// Pedal force as the force sensor reads it, N.
    pub pedal_force: f64,
    /// Coil current as the current sensor reads it, A.
    pub coil_current: f64,
    /// PWM duty in force, 1.
    pub pwm_duty: f64,
    /// Reference force of the BPCC at the last control update, N.
    pub reference_force: f64,
    /// Controller's velocity estimate at the last control update, m/s.
    pub pedal_velocity_estimate: f64,
    /// RTZ coefficient ξ at the last control update.
    pub rtz_active: bool,
    /// Theoretical current I1 at the last control update, A.
    pub target_current: f64,
    /// Brake-by-wire demand, 0 to 1.
    pub brake_demand: f64,
    /// True coil current, A.
    pub true_coil_current: f64,
    /// True pedal force split by origin, N.
    pub force: ForceBreakdown,
    /// Coil temperature above the reference, K.
    pub coil_temperature_rise: f64,
}

/// How the coil is driven between control updates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum CoilDrive {
    /// The controller's PWM duty (the pedal simulator as built).
    Controller,
    /// An imposed current (current-source bench test, or a measured current
    /// replayed to isolate the plant); the controller still runs and reports.
    Current(f64),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PedalSystem {
    params: SystemParams,
    plant: Plant,
    controller: Controller,
    rig: Rig,
    start_time: f64,
    time: f64,
    /// Time of the displacement sample the plant holds.
    input_time: f64,
    /// Displacement set for `time` and not yet applied.
    pending_input: Option<f64>,
    /// Index `n` of the next control update at `n·pwm_period`.
    next_control: u64,
    /// Whether the sensor readings and a due control update at `time` are done.
    settled: bool,
    drive: CoilDrive,
    control: ControlOutput,
    brake_demand: f64,
    /// True force at the present instant (valid once settled).
    force: ForceBreakdown,
    measured_force: f64,
    measured_current: f64,
    /// A current reading given from outside for the present instant (a
    /// record's, replayed): what the controller reads if it updates now.
    /// Transient: never part of a saved state.
    #[serde(skip)]
    given_current_reading: Option<f64>,
    #[serde(skip)]
    given_force_reading: Option<f64>,
}

/// Times closer than this fraction of a PWM period count as the same instant,
/// so accumulated floating-point steps (20 × 1 ms) land on the control grid.
const TIME_EPSILON: f64 = 1e-9;

/// A step ending this close to a control instant (as a fraction of the
/// period, 20 ns by default) ends exactly on it: a master's time summed over
/// 10⁵ steps drifts by more than [`TIME_EPSILON`], and the update due there
/// would otherwise run inside the step, before the sample set for that instant.
const GRID_SNAP: f64 = 1e-6;

/// The latest time the model represents, s (about 31 years): control
/// instants `n·T` keep `n` far below 2^53 for any PWM period of at least
/// 0.1 ms, and a microsecond is still resolved.
pub const MAX_TIME: f64 = 1.0e9;

/// Where a step of `step` from `time` ends: on the control grid (period
/// `period`) when within [`GRID_SNAP`] of it, s.
pub fn step_end(time: f64, step: f64, period: f64) -> f64 {
    let end = time + step;
    let grid = (end / period).round() * period;
    if (end - grid).abs() <= GRID_SNAP * period {
        grid
    } else {
        end
    }
}

/// At most this many control updates inside one [`PedalSystem::do_step`]
/// (about 0.1 s of work): a longer step is refused, so one call's work is bounded.
pub const MAX_UPDATES_PER_STEP: f64 = 1.0e6;

/// Why a step cannot be taken.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("step size {} s must be finite and > 0", shown(*.0))]
    NotPositive(f64),
    #[error("the step would end at {} s, beyond the {} s the model represents", shown(*.0), shown(MAX_TIME))]
    BeyondMaxTime(f64),
    #[error("step size {} s is below the time resolution at t = {} s", shown(*.step), shown(*.time))]
    BelowResolution { time: f64, step: f64 },
    #[error("step size {} s spans {} control updates, more than {} per call: split it into shorter steps", shown(*.step), shown(*.updates), shown(MAX_UPDATES_PER_STEP))]
    TooManyUpdates { step: f64, updates: f64 },
}

impl PedalSystem {
    /// A system at rest at `start_time`, pedal at 0.
    pub fn new(params: SystemParams, start_time: f64) -> Result<Self, ParamError> {
        params.validate()?;
        let mut system = Self {
            params,
            plant: Plant::new(params.plant),
            controller: Controller::new(params.controller),
            rig: Rig::new(params.noise),
            start_time,
            time: start_time,
            input_time: start_time,
            pending_input: None,
            next_control: 0,
            settled: false,
            drive: CoilDrive::Controller,
            control: ControlOutput::default(),
            brake_demand: 0.0,
            force: ForceBreakdown::default(),
            measured_force: 0.0,
            measured_current: 0.0,
            given_current_reading: None,
            given_force_reading: None,
        };
        system.reset();
        Ok(system)
    }

    /// Back to rest at the start time with the present parameters.
    pub fn reset(&mut self) {
        self.plant = Plant::new(self.params.plant);
        self.controller = Controller::new(self.params.controller);
        self.rig = Rig::new(self.params.noise);
        self.time = self.start_time;
        self.input_time = self.start_time;
        self.pending_input = None;
        let period = self.params.controller.pwm_period;
        self.next_control = (self.start_time / period - TIME_EPSILON).ceil().max(0.0) as u64;
        self.settled = false;
        self.control = ControlOutput::default();
        self.brake_demand = 0.0;
        self.force = ForceBreakdown::default();
        self.measured_force = 0.0;
        self.measured_current = 0.0;
        self.given_current_reading = None;
        self.given_force_reading = None;
    }

    pub fn params(&self) -> &SystemParams {
        &self.params
    }

    /// The time the system started at (or restarts at on [`Self::reset`]), s.
    pub fn start_time(&self) -> f64 {
        self.start_time
    }

    /// Whether a state restored from outside (an FMU state's bytes) is one
    /// this model can be in: valid parameters shared by all parts, finite
    /// times, and a plant state inside its physical bounds.
    pub fn check_state(&self) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        self.check_state_given_valid_params()
    }

    /// [`Self::check_state`] for a system whose parameters were validated
    /// already (an FMU state checks them once, as the instance's).
    pub fn check_state_given_valid_params(&self) -> Result<(), String> {
        if self.plant.params != self.params.plant
            || self.controller.params != self.params.controller
            || self.rig.noise != self.params.noise
        {
            return Err("its parts disagree about the parameters".into());
        }
        let period = self.params.controller.pwm_period;
        // Control instants are n·T with n ≥ 0: before t = 0 (a negative
        // start time) the first one, at 0, is further ahead than a period.
        let next = self.control_time(self.next_control);
        let control_ok = if self.next_control == 0 {
            self.time <= period * (1.0 + 1e-6)
        } else {
            (next - self.time).abs() <= period * (1.0 + 1e-6)
        };
        let pending_ok = self
            .pending_input
            .is_none_or(|s| (0.0..=self.params.plant.kinematics.max_displacement).contains(&s));
        let times_ok = self.time.abs() <= MAX_TIME
            && self.start_time.abs() <= MAX_TIME
            && self.start_time <= self.input_time
            && self.input_time <= self.time
            && control_ok
            && pending_ok;
        if !times_ok {
            return Err(format!(
                "its times (t = {}, control update {}) are inconsistent",
                shown(self.time),
                self.next_control
            ));
        }
        let st = &self.plant.state;
        let unit = |x: f64| (-1.0..=1.0).contains(&x);
        let stroke = self.params.plant.kinematics.max_displacement;
        let physical = (0.0..=stroke).contains(&st.displacement)
            && st.velocity.is_finite()
            && st.acceleration.is_finite()
            && st.contact_compression.is_finite()
            && st.contact_compression_rate.is_finite()
            && (0.0..=1.0).contains(&st.preyield)
            && unit(st.friction_state)
            && unit(st.hysteresis_state)
            && st.current.abs() <= crate::params::limits::CURRENT
            && (crate::params::limits::TEMPERATURE_RISE.0
                ..=crate::params::limits::TEMPERATURE_RISE.1)
                .contains(&st.temperature_rise)
            && self.controller.state_is_finite()
            && self.plant.friction_scale.is_finite()
            && self.plant.friction_scale >= 0.0;
        if physical {
            Ok(())
        } else {
            Err("its plant or controller state is outside physical bounds".into())
        }
    }

    /// New parameters mid-run: the state is kept, the physics and the
    /// controller use the new values from now on. The PWM period cannot change mid-run.
    pub fn set_params(&mut self, params: SystemParams) -> Result<(), ParamError> {
        params.validate()?;
        if params.controller.pwm_period != self.params.controller.pwm_period {
            return Err(ParamError {
                name: crate::params::registry::at("controller.pwm_period")
                    .name
                    .clone(),
                value: params.controller.pwm_period,
                reason: "cannot change during a run (reset first)".into(),
            });
        }
        self.params = params;
        self.plant.params = params.plant;
        self.controller.set_params(params.controller);
        self.rig.set_noise(params.noise);
        self.settled = false;
        Ok(())
    }

    /// Parameters changed before the run starts (nothing has happened yet):
    /// rebuild everything from them, as at instantiation.
    pub fn set_initial_params(
        &mut self,
        params: SystemParams,
        start_time: f64,
    ) -> Result<(), ParamError> {
        params.validate()?;
        self.params = params;
        self.start_time = start_time;
        self.reset();
        Ok(())
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// What the controller did on its own since the last call (the learned
    /// map's fallbacks), for a reader such as the FMU's logger; returns how
    /// many entries were lost before they were taken.
    pub fn take_controller_events(
        &mut self,
        each: impl FnMut(&crate::controller::learned_map::Event),
    ) -> u64 {
        self.controller.take_events(each)
    }

    /// Drive the coil from the controller (default) or with an imposed current.
    pub fn set_coil_drive(&mut self, drive: CoilDrive) {
        self.drive = drive;
        self.settled = false;
    }

    /// The current sensor's reading at the present instant, as a record
    /// holds it (replaying a record whose controller read that sensor): the
    /// controller uses it if it updates now, instead of the rig's reading.
    pub fn set_current_reading(&mut self, reading: f64) {
        self.given_current_reading = Some(reading);
        self.settled = false;
    }

    /// The force sensor's reading at the present instant, as a record holds
    /// it: a mode that reads the force sensor uses it if it updates now. The
    /// outputs keep the model's own reading.
    pub fn set_force_reading(&mut self, reading: f64) {
        self.given_force_reading = Some(reading);
        self.settled = false;
    }

    /// The pedal displacement from now on, m. Applied when the state settles.
    pub fn set_pedal_displacement(&mut self, displacement: f64) {
        self.pending_input = Some(displacement);
        self.settled = false;
    }

    fn control_time(&self, n: u64) -> f64 {
        n as f64 * self.params.controller.pwm_period
    }

    fn control_due(&self) -> bool {
        let period = self.params.controller.pwm_period;
        self.control_time(self.next_control) <= self.time + TIME_EPSILON * period
    }

    /// Applies what happens at the present instant: the pending displacement,
    /// a control update due now, the sensor readings. Idempotent.
    pub fn settle(&mut self) {
        if self.settled {
            return;
        }
        if let Some(s) = self.pending_input.take() {
            let dt = self.time - self.input_time;
            if dt > 0.0 {
                self.plant.move_to(s, dt);
            } else {
                // A sample at the time of the previous one replaces it (initial
                // position, or a correction): no motion, no velocity.
                self.plant.state.displacement = s;
            }
            self.input_time = self.time;
        }
        self.measured_current = match self.given_current_reading.take() {
            Some(reading) => reading,
            None => self.rig.current_reading(self.plant.state.current),
        };
        // The force does not depend on the duty set at this instant, so it is
        // read first: a mode that uses the force sensor sees this reading.
        self.force = self.plant.force_breakdown();
        self.measured_force = self.rig.force_reading(self.force.total());
        let read = self
            .given_force_reading
            .take()
            .unwrap_or(self.measured_force);
        if self.control_due() {
            self.run_control(Some(read));
        }
        self.settled = true;
    }

    fn run_control(&mut self, measured_force: Option<f64>) {
        let arm = self.params.plant.kinematics.pedal_arm;
        let encoder = self.controller.encoder(self.plant.state.displacement, arm);
        self.control = self
            .controller
            .update(encoder, self.measured_current, measured_force);
        self.brake_demand = self.params.controller.brake_demand.demand(encoder);
        self.next_control += 1;
    }

    /// Advances the plant by `dt` under the present coil drive, no events.
    fn integrate(&mut self, dt: f64) {
        if dt <= 0.0 {
            return;
        }
        self.plant.friction_scale = self.rig.friction_scale(dt);
        match self.drive {
            CoilDrive::Controller => self.plant.drive_duty(self.control.duty, dt),
            CoilDrive::Current(current) => self.plant.drive_current(current, dt),
        }
        self.time += dt;
    }

    /// Whether a step of `step` seconds from now can be taken: positive,
    /// resolved by the clock, within [`MAX_TIME`] and [`MAX_UPDATES_PER_STEP`].
    pub fn check_step(&self, step: f64) -> Result<(), StepError> {
        if !(step.is_finite() && step > 0.0) {
            return Err(StepError::NotPositive(step));
        }
        let end = self.time + step;
        if end > MAX_TIME {
            return Err(StepError::BeyondMaxTime(end));
        }
        if ((end - self.time) - step).abs() > 1e-6 * step {
            return Err(StepError::BelowResolution {
                time: self.time,
                step,
            });
        }
        let updates = step / self.params.controller.pwm_period;
        if updates > MAX_UPDATES_PER_STEP {
            return Err(StepError::TooManyUpdates { step, updates });
        }
        Ok(())
    }

    /// Advances time by `step` seconds, running control updates at their
    /// exact instants inside the step. A step that [`Self::check_step`]
    /// refuses does nothing.
    pub fn do_step(&mut self, step: f64) {
        if self.check_step(step).is_err() {
            return;
        }
        self.settle();
        let period = self.params.controller.pwm_period;
        let end = step_end(self.time, step, period);
        loop {
            let next = self.control_time(self.next_control);
            if next >= end - TIME_EPSILON * period {
                break;
            }
            self.integrate(next - self.time);
            self.time = next;
            self.measured_current = self.rig.current_reading(self.plant.state.current);
            // Only a mode that reads the force sensor draws a reading here, so
            // the rig's random sequence of the other modes stays as it was.
            let force = (self.params.controller.mode.uses_force_sensor())
                .then(|| self.rig.force_reading(self.plant.pedal_force()));
            self.run_control(force);
        }
        self.integrate(end - self.time);
        self.time = end;
        self.settled = false;
    }

    /// The outputs at the present instant, settling first.
    pub fn outputs(&mut self) -> Outputs {
        self.settle();
        self.current_outputs()
    }

    /// The outputs at the present instant without changing `self` (settles a copy if need be).
    pub fn peek_outputs(&self) -> Outputs {
        if self.settled {
            self.current_outputs()
        } else {
            let mut copy = self.clone();
            copy.settle();
            copy.current_outputs()
        }
    }

    /// The outputs as last computed, without settling: what a saved state holds.
    pub fn last_outputs(&self) -> Outputs {
        self.current_outputs()
    }

    fn current_outputs(&self) -> Outputs {
        let st = &self.plant.state;
        Outputs {
            time: self.time,
            pedal_displacement: st.displacement,
            pedal_velocity: st.velocity,
            pedal_force: self.measured_force,
            coil_current: self.measured_current,
            pwm_duty: self.control.duty,
            reference_force: self.control.reference_force,
            pedal_velocity_estimate: self.control.velocity_estimate,
            rtz_active: self.control.rtz_active,
            target_current: self.control.target_current,
            brake_demand: self.brake_demand,
            true_coil_current: st.current,
            force: self.force,
            coil_temperature_rise: st.temperature_rise,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(system: &mut PedalSystem, step: f64, until: f64) -> Vec<Outputs> {
        let mut out = Vec::new();
        let mut t = 0.0;
        while t < until - 1e-12 {
            system.set_pedal_displacement((0.05 * t).min(0.1));
            out.push(system.outputs());
            system.do_step(step);
            t += step;
        }
        out
    }

    #[test]
    fn control_updates_fall_on_the_grid_for_any_step() {
        let mut fine = PedalSystem::new(SystemParams::default(), 0.0).unwrap();
        let mut coarse = fine.clone();
        let a = ramp(&mut fine, 0.001, 1.0);
        let b = ramp(&mut coarse, 0.007, 1.0);
        // Same number of control updates.
        assert_eq!(fine.next_control, 50);
        assert_eq!(coarse.next_control, 1 + (1.001f64 / 0.02).floor() as u64);
        assert!(!a.is_empty() && !b.is_empty());
    }

    #[test]
    fn tracking_reaches_the_target_within_one_period() {
        let mut p = SystemParams::default();
        p.controller.encoder_counts_per_rev = 0.0;
        let mut system = PedalSystem::new(p, 0.0).unwrap();
        system.set_pedal_displacement(0.06);
        let first = system.outputs();
        assert!(first.pwm_duty < 1.0, "duty saturates: {}", first.pwm_duty);
        system.do_step(0.020);
        let after = system.outputs();
        let target = first.target_current;
        assert!(
            (after.true_coil_current - target).abs() < 1e-9,
            "{} vs {target}",
            after.true_coil_current
        );
    }

    #[test]
    fn peek_does_not_change_the_state() {
        let mut system = PedalSystem::new(SystemParams::default(), 0.0).unwrap();
        system.set_pedal_displacement(0.01);
        let before = system.clone();
        let peeked = system.peek_outputs();
        assert_eq!(system, before);
        assert_eq!(system.outputs(), peeked);
    }
}
