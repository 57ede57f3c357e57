//! The controller on the data acquisition and control card (Section 3,
//! Fig. 9–10, docs/model.md §6): once per PWM period it reads the encoder and the
//! current sensor and sets the PWM duty.

pub mod bpcc;

use serde::{Deserialize, Serialize};

use crate::params::ControllerParams;
pub use bpcc::Bpcc;

/// Which controller runs (docs/model.md §6, the paper's Figs. 12–13).
///
/// The names (`open-loop`, `rtzrc`, ...) are the kebab-case of the variants,
/// in files, on the command line and in the FMU's enumeration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerMode {
    /// "Without control algorithm": duty from Eq. 14 directly, no RTZ, no tracking.
    OpenLoop,
    /// The paper's controller: RTZ (Eq. 15) plus real-time current tracking (Eq. 12).
    Rtzrc,
    /// PID on the current error, with RTZ, anti-windup and integrator reset.
    Pid,
    /// RTZ alone.
    RtzOnly,
    /// Current tracking alone.
    TrackingOnly,
}

impl ControllerMode {
    pub const ALL: [ControllerMode; 5] = [
        ControllerMode::OpenLoop,
        ControllerMode::Rtzrc,
        ControllerMode::Pid,
        ControllerMode::RtzOnly,
        ControllerMode::TrackingOnly,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ControllerMode::OpenLoop => "open-loop",
            ControllerMode::Rtzrc => "rtzrc",
            ControllerMode::Pid => "pid",
            ControllerMode::RtzOnly => "rtz-only",
            ControllerMode::TrackingOnly => "tracking-only",
        }
    }

    /// The FMU's code of the mode: its 1-based position in [`Self::ALL`].
    pub fn code(self) -> i32 {
        Self::ALL.iter().position(|&m| m == self).expect("in ALL") as i32 + 1
    }

    pub fn from_code(code: i32) -> Option<Self> {
        usize::try_from(code - 1)
            .ok()
            .and_then(|k| Self::ALL.get(k).copied())
    }

    /// One line: what the mode does (docs/model.md §6).
    pub fn description(self) -> &'static str {
        match self {
            ControllerMode::OpenLoop => {
                "without control algorithm: duty from Eq. 14 directly, no RTZ, no current tracking"
            }
            ControllerMode::Rtzrc => {
                "the paper's controller: return-to-zero (Eq. 15) plus real-time current tracking (Eq. 12)"
            }
            ControllerMode::Pid => {
                "PID on the current error with RTZ, anti-windup and integrator reset on RTZ"
            }
            ControllerMode::RtzOnly => "return-to-zero alone",
            ControllerMode::TrackingOnly => "real-time current tracking alone",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        let normal = name.trim().to_ascii_lowercase().replace('_', "-");
        Self::ALL.into_iter().find(|m| m.name() == normal)
    }

    fn uses_rtz(self) -> bool {
        matches!(
            self,
            ControllerMode::Rtzrc | ControllerMode::Pid | ControllerMode::RtzOnly
        )
    }

    fn uses_tracking(self) -> bool {
        matches!(self, ControllerMode::Rtzrc | ControllerMode::TrackingOnly)
    }
}

impl std::fmt::Display for ControllerMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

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
    pub fn set_params(&mut self, params: ControllerParams) {
        if params.bpcc != self.params.bpcc {
            self.bpcc = Bpcc::new(params.bpcc);
        }
        self.params = params;
    }

    pub fn bpcc(&self) -> &Bpcc {
        &self.bpcc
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
    /// displacement (already through the encoder) and the measured current.
    pub fn update(&mut self, displacement: f64, measured_current: f64) -> ControlOutput {
        let p = &self.params;
        let period = p.pwm_period;
        let velocity_estimate = match self.previous_displacement {
            Some(previous) => (displacement - previous) / period,
            None => 0.0,
        };
        self.previous_displacement = Some(displacement);

        let reference_force = self.bpcc.force(displacement);
        let rtz_active = !p.mode.uses_rtz() || velocity_estimate >= -p.rtz_deadband;
        let xi = if rtz_active { 1.0 } else { 0.0 };
        let target_current = (xi * eq14_current(reference_force)).max(0.0);
        let coil = &p.nominal_coil;
        let max_current = coil.supply_voltage / coil.resistance;

        let current_command = match p.mode {
            ControllerMode::Pid => {
                let error = target_current - measured_current;
                if !rtz_active {
                    self.integral = 0.0;
                    self.previous_error = error;
                    0.0
                } else {
                    let derivative = (error - self.previous_error) / period;
                    self.previous_error = error;
                    let candidate = self.integral + error * period;
                    let command = p.pid.kp * error + p.pid.ki * candidate + p.pid.kd * derivative;
                    // Anti-windup: integrate only while the output is not pushing into a limit.
                    let saturated =
                        (command > max_current && error > 0.0) || (command < 0.0 && error < 0.0);
                    if !saturated {
                        self.integral = candidate;
                    }
                    p.pid.kp * error + p.pid.ki * self.integral + p.pid.kd * derivative
                }
            }
            mode if mode.uses_tracking() => {
                // Eq. 12: reach I1 in τ1 from the measured current I0.
                let gain = 1.0 / (1.0 - (-p.tracking_time / coil.time_constant()).exp());
                (target_current - measured_current) * gain + measured_current
            }
            _ => target_current,
        };
        // Step 6: the fitted d–I relation d = I·R/U.
        let duty = (current_command * coil.resistance / coil.supply_voltage).clamp(0.0, 1.0);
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
        c.update(0.05, 0.0);
        let out = c.update(0.05, 0.0);
        let factor = out.current_command / out.target_current;
        assert!((factor - 4.99).abs() < 0.05, "{factor}");
    }

    #[test]
    fn rtz_resets_the_target_on_release() {
        let mut c = Controller::new(ControllerParams::default());
        c.update(0.08, 0.5);
        let out = c.update(0.07, 0.5);
        assert!(!out.rtz_active);
        assert_eq!(out.target_current, 0.0);
        assert_eq!(out.duty, 0.0);
        let mut open = Controller::new(ControllerParams {
            mode: ControllerMode::OpenLoop,
            ..Default::default()
        });
        open.update(0.08, 0.5);
        assert!(open.update(0.07, 0.5).target_current > 0.0);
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
