//! The controller on the data acquisition and control card (Section 3,
//! Fig. 9–10, docs/model.md §6): once per PWM period it reads the encoder and the
//! current sensor and sets the PWM duty.

pub mod bpcc;
pub mod learned_map;
pub mod mode;

use serde::{Deserialize, Serialize};

use crate::params::ControllerParams;
pub use bpcc::Bpcc;
pub use learned_map::{ForceSensorStatus, LearnedMap};
pub use mode::ControllerMode;

/// Eq. 14 without ξ: the current for a pedal force on the ascending static curve, A.
pub fn eq14_current(force: f64) -> f64 {
    -0.0469 + force * (0.00343 + force * (-5.13951e-6 + force * 4.89031e-9))
}

/// The force for which Eq. 14 gives `current`: the static ascending curve
/// the paper fitted (bisection on the monotone cubic over 0–2000 N), N.
pub fn inverse_eq14(current: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 2000.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if eq14_current(mid) < current {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Eq. 12: the current command that reaches `target` (I1) within τ1 from the
/// measured `current` (I0), for the controller's nominal coil (docs/model.md §6).
pub fn eq12_command(params: &ControllerParams, target: f64, current: f64) -> f64 {
    let gain = 1.0 / (1.0 - (-params.tracking_time / params.nominal_coil.time_constant()).exp());
    (target - current) * gain + current
}

/// Step 6 before the clamp to [0, 1]: the fitted d–I relation d = I·R/U.
pub fn free_duty(params: &ControllerParams, command: f64) -> f64 {
    let coil = &params.nominal_coil;
    command * coil.resistance / coil.supply_voltage
}

/// What the controller decided at one update.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ControlOutput {
    /// Reference force `F_ref = BPCC(s)`, N.
    pub reference_force: f64,
    /// Velocity estimate from encoder samples, m/s.
    pub velocity_estimate: f64,
    /// RTZ coefficient ξ of Eq. 15 (true = 1).
    pub rtz_active: bool,
    /// Theoretical current `I1 = ξ·Eq14(F_ref)`, A.
    pub target_current: f64,
    /// Current command before conversion to duty (`I2` for tracking), A.
    pub current_command: f64,
    /// PWM duty, 1.
    pub duty: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Controller {
    pub params: ControllerParams,
    bpcc: Bpcc,
    previous_displacement: Option<f64>,
    integral: f64,
    previous_error: f64,
    /// What `rtzrc-learned-map` has learned, and its force sensor supervision.
    learned_map: LearnedMap,
    /// Control updates so far (the learned map's log counts in them).
    updates: u64,
    /// The last update's target was above 0 and its duty not clamped.
    command_was_free: bool,
    pub last: ControlOutput,
}

impl Controller {
    pub fn new(params: ControllerParams) -> Self {
        Self {
            params,
            bpcc: Bpcc::new(params.bpcc),
            previous_displacement: None,
            integral: 0.0,
            previous_error: 0.0,
            learned_map: LearnedMap::default(),
            updates: 0,
            command_was_free: false,
            last: ControlOutput::default(),
        }
    }

    /// Whether the controller's memory holds only finite numbers (a state
    /// restored from outside is checked with it).
    pub fn state_is_finite(&self) -> bool {
        let last = &self.last;
        self.bpcc == Bpcc::new(self.params.bpcc)
            && self.previous_displacement.is_none_or(f64::is_finite)
            && self.integral.is_finite()
            && self.previous_error.is_finite()
            && self.learned_map.is_finite(&self.params.learned_map)
            && [
                last.reference_force,
                last.velocity_estimate,
                last.target_current,
                last.current_command,
                last.duty,
            ]
            .iter()
            .all(|x| x.is_finite())
    }

    /// Take new tunable parameters without losing the controller's memory.
    ///
    /// A new BPCC table forgets the learned map: its corrections belong to
    /// the forces the old table asked for at each displacement.
    pub fn set_params(&mut self, params: ControllerParams) {
        if params.bpcc != self.params.bpcc {
            self.bpcc = Bpcc::new(params.bpcc);
            self.learned_map = LearnedMap::default();
        }
        self.learned_map.clamp_to(params.learned_map.limit);
        self.params = params;
    }

    pub fn bpcc(&self) -> &Bpcc {
        &self.bpcc
    }

    /// The `rtzrc-learned-map` mode's table, status and log (untouched in other modes).
    pub fn learned_map(&self) -> &LearnedMap {
        &self.learned_map
    }

    /// The learned map's log entries not taken before, oldest first (see
    /// [`LearnedMap::take_events`]); returns how many were lost.
    pub fn take_events(&mut self, each: impl FnMut(&learned_map::Event)) -> u64 {
        self.learned_map.take_events(each)
    }

    /// Encoder reading of a true displacement: shifted by its zero offset,
    /// quantized to whole counts.
    pub fn encoder(&self, displacement: f64, pedal_arm: f64) -> f64 {
        let displacement = displacement + self.params.displacement_offset;
        let counts = self.params.encoder_counts_per_rev;
        if counts > 0.0 {
            let step = std::f64::consts::TAU * pedal_arm / counts;
            (displacement / step).round() * step
        } else {
            displacement
        }
    }

    /// One control update (steps 1–6 of docs/model.md §6) from the sampled
    /// displacement (already through the encoder), the measured current and,
    /// for the modes that use it, the force sensor's reading at this instant
    /// (`None`: no reading).
    pub fn update(
        &mut self,
        displacement: f64,
        measured_current: f64,
        measured_force: Option<f64>,
    ) -> ControlOutput {
        let p = self.params;
        let velocity_estimate = match self.previous_displacement {
            Some(previous) => (displacement - previous) / p.pwm_period,
            None => 0.0,
        };
        self.previous_displacement = Some(displacement);

        let reference_force = self.bpcc.force(displacement);
        let rtz_active = !p.mode.uses_rtz() || velocity_estimate >= -p.rtz_deadband;
        let xi = if rtz_active { 1.0 } else { 0.0 };
        let aimed_force = if p.mode == ControllerMode::RtzrcLearnedMap {
            self.learned_aim(
                displacement,
                velocity_estimate,
                reference_force,
                rtz_active,
                measured_force,
            )
        } else {
            reference_force
        };
        let target_current = (xi * eq14_current(aimed_force)).max(0.0);
        let current_command = match p.mode {
            ControllerMode::Pid => self.pid_command(target_current, measured_current, rtz_active),
            mode if mode.uses_tracking() => eq12_command(&p, target_current, measured_current),
            _ => target_current,
        };
        let free_duty = free_duty(&p, current_command);
        let duty = free_duty.clamp(0.0, 1.0);
        self.command_was_free = target_current > 0.0 && duty == free_duty;
        self.updates += 1;
        self.last = ControlOutput {
            reference_force,
            velocity_estimate,
            rtz_active,
            target_current,
            current_command,
            duty,
        };
        self.last
    }

    /// The force `rtzrc-learned-map` aims at (docs/model.md §6): the BPCC one
    /// period ahead (where the pedal will be when Eq. 12 has reached the
    /// current) less the learned correction there; RTZRC's own `F_ref` while
    /// the force reading is absent or implausible.
    fn learned_aim(
        &mut self,
        displacement: f64,
        velocity_estimate: f64,
        reference_force: f64,
        rtz_active: bool,
        measured_force: Option<f64>,
    ) -> f64 {
        let p = &self.params;
        let reading = learned_map::Reading {
            force: measured_force,
            displacement,
            reference_force,
            rtz_active,
            moving_forward: velocity_estimate > 0.0,
            command_was_free: self.command_was_free,
        };
        let status = self
            .learned_map
            .observe(&self.bpcc, &p.learned_map, self.updates, reading);
        if status.is_fallback() {
            return reference_force;
        }
        // Forward only: while releasing ξ = 0 anyway, and a held pedal stays put.
        let lead = p.learned_map.lead * p.pwm_period * velocity_estimate.max(0.0);
        let aim = displacement + lead;
        self.bpcc.force(aim) - self.learned_map.correction_at(&self.bpcc, aim)
    }

    /// PID on the current error e = I1 − I0 (docs/model.md §6), with the
    /// integrator reset on release and conditional integration as anti-windup.
    fn pid_command(&mut self, target_current: f64, measured_current: f64, rtz_active: bool) -> f64 {
        let p = &self.params;
        let period = p.pwm_period;
        let max_current = p.nominal_coil.supply_voltage / p.nominal_coil.resistance;
        let error = target_current - measured_current;
        if !rtz_active {
            self.integral = 0.0;
            self.previous_error = error;
            return 0.0;
        }
        let derivative = (error - self.previous_error) / period;
        self.previous_error = error;
        let candidate = self.integral + error * period;
        let command = p.pid.kp * error + p.pid.ki * candidate + p.pid.kd * derivative;
        // Anti-windup: integrate only while the output is not pushing into a limit.
        let saturated = (command > max_current && error > 0.0) || (command < 0.0 && error < 0.0);
        if !saturated {
            self.integral = candidate;
        }
        p.pid.kp * error + p.pid.ki * self.integral + p.pid.kd * derivative
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq14_gives_the_paper_current_at_552_newton() {
        assert!((eq14_current(552.0) - 1.103).abs() < 0.002);
    }

    #[test]
    fn tracking_factor_is_about_five() {
        // Eq. 13: I2 = 5ΔI + I0 for τ1 = 20 ms, τ = 90 ms.
        let mut c = Controller::new(ControllerParams::default());
        c.update(0.05, 0.0, None);
        let out = c.update(0.05, 0.0, None);
        let factor = out.current_command / out.target_current;
        assert!((factor - 4.99).abs() < 0.05, "{factor}");
    }

    #[test]
    fn rtz_resets_the_target_on_release() {
        let mut c = Controller::new(ControllerParams::default());
        c.update(0.08, 0.5, None);
        let out = c.update(0.07, 0.5, None);
        assert!(!out.rtz_active);
        assert_eq!(out.target_current, 0.0);
        assert_eq!(out.duty, 0.0);
        let mut open = Controller::new(ControllerParams {
            mode: ControllerMode::OpenLoop,
            ..Default::default()
        });
        open.update(0.08, 0.5, None);
        assert!(open.update(0.07, 0.5, None).target_current > 0.0);
    }

    #[test]
    fn mode_names_round_trip() {
        for m in ControllerMode::ALL {
            assert_eq!(ControllerMode::from_name(m.name()), Some(m));
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(json, format!("\"{}\"", m.name()));
            assert_eq!(ControllerMode::from_code(m.code()), Some(m));
        }
    }
}
