//! The braking side of brake-by-wire (docs/model.md §8): an MR brake driven by
//! the pedal simulator's brake demand, on the paper's flywheel test bench
//! (AMRBTB, Table 1) or on a quarter-car with load transfer.
//!
//! Mapping: brake demand `D` (0–1, from pedal displacement, see
//! [`crate::params::BrakeDemandMap`]) → MR brake torque command `D·T_max`,
//! which the brake's own coil follows with a first-order lag.

use serde::{Deserialize, Serialize};

/// MR brake on the wheel side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MrBrake {
    /// Maximum braking torque, N·m (Table 1).
    pub max_torque: f64,
    /// Time constant of the brake's coil, s.
    pub lag: f64,
}

impl Default for MrBrake {
    fn default() -> Self {
        Self {
            max_torque: 240.3,
            lag: 0.050,
        }
    }
}

/// Flywheel test bench (Table 1): the flywheel set stands for the vehicle's inertia.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlywheelBench {
    /// Moment of inertia of the flywheel set, kg·m².
    pub inertia: f64,
    /// Tire rolling radius: vehicle speed = flywheel speed × radius, m.
    pub rolling_radius: f64,
    /// Bearing drag torque, N·m.
    pub drag_torque: f64,
}

impl Default for FlywheelBench {
    fn default() -> Self {
        Self {
            inertia: 12.77,
            rolling_radius: 0.24,
            drag_torque: 0.5,
        }
    }
}

/// Quarter-car (one front wheel) with longitudinal load transfer and a
/// Burckhardt tire friction curve (dry asphalt).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QuarterCar {
    /// Full-load vehicle mass, kg (Table 1).
    pub vehicle_mass: f64,
    /// Wheelbase, m.
    pub wheelbase: f64,
    /// Distance of the centre of gravity behind the front axle, m.
    pub cg_to_front_axle: f64,
    /// Height of the centre of gravity, m.
    pub cg_height: f64,
    /// Tire rolling radius, m.
    pub rolling_radius: f64,
    /// Wheel, hub and brake rotor inertia, kg·m².
    pub wheel_inertia: f64,
    /// Burckhardt coefficients `μ(λ) = c1·(1 − e^(−c2·λ)) − c3·λ`.
    pub burckhardt: [f64; 3],
}

impl Default for QuarterCar {
    fn default() -> Self {
        Self {
            vehicle_mass: 1150.0,
            wheelbase: 2.34,
            cg_to_front_axle: 1.15,
            cg_height: 0.55,
            rolling_radius: 0.24,
            wheel_inertia: 1.2,
            burckhardt: [1.2801, 23.99, 0.52],
        }
    }
}

pub const GRAVITY: f64 = 9.81;

impl QuarterCar {
    /// Mass carried by one front wheel at rest, kg.
    pub fn corner_mass(&self) -> f64 {
        let rear_share = (self.wheelbase - self.cg_to_front_axle) / self.wheelbase;
        0.5 * self.vehicle_mass * rear_share
    }

    /// Normal load on one front wheel while decelerating at `deceleration` (m/s²), N.
    pub fn normal_load(&self, deceleration: f64) -> f64 {
        let transfer = self.vehicle_mass * deceleration * self.cg_height / self.wheelbase;
        self.corner_mass() * GRAVITY + 0.5 * transfer
    }

    pub fn friction_coefficient(&self, slip: f64) -> f64 {
        let [c1, c2, c3] = self.burckhardt;
        c1 * (1.0 - (-c2 * slip).exp()) - c3 * slip
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum VehicleKind {
    Bench(FlywheelBench),
    QuarterCar(QuarterCar),
}

impl VehicleKind {
    /// The vehicles by number with their defaults, for callers that pass
    /// only integers (FMI masters): `(code, name, description)`.
    pub const CODES: [(i32, &'static str, &'static str); 2] = [
        (
            1,
            "bench",
            "flywheel test bench of Table 1 (12.77 kg m2 on a 0.24 m rolling radius)",
        ),
        (
            2,
            "quarter-car",
            "quarter-car: one front wheel of the 1150 kg car with load transfer and a Burckhardt tire",
        ),
    ];

    /// The vehicle called `name` (`bench`, `quarter-car`) with its defaults.
    pub fn parse(name: &str) -> Result<Self, String> {
        (Self::CODES.iter())
            .find(|(_, n, _)| *n == name.trim())
            .and_then(|&(code, _, _)| Self::from_code(code))
            .ok_or_else(|| format!("unknown vehicle `{name}`; use bench or quarter-car"))
    }

    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            1 => Some(VehicleKind::Bench(FlywheelBench::default())),
            2 => Some(VehicleKind::QuarterCar(QuarterCar::default())),
            _ => None,
        }
    }
}

/// The braking side in motion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    pub kind: VehicleKind,
    pub brake: MrBrake,
    /// Brake torque, N·m.
    pub brake_torque: f64,
    /// Vehicle speed, m/s.
    pub speed: f64,
    /// Wheel angular speed, rad/s.
    pub wheel_speed: f64,
    /// Distance travelled since the start, m.
    pub distance: f64,
    deceleration: f64,
}

/// Substep of the quarter-car's wheel slip dynamics, s (stiff at low speed).
const WHEEL_SUBSTEP: f64 = 5e-5;

/// Speed below which the braked quarter-car counts as stopped, m/s.
const STANDSTILL_SPEED: f64 = 0.05;

impl Vehicle {
    pub fn new(kind: VehicleKind, brake: MrBrake, initial_speed: f64) -> Self {
        let radius = match kind {
            VehicleKind::Bench(b) => b.rolling_radius,
            VehicleKind::QuarterCar(q) => q.rolling_radius,
        };
        Self {
            kind,
            brake,
            brake_torque: 0.0,
            speed: initial_speed,
            wheel_speed: initial_speed / radius,
            distance: 0.0,
            deceleration: 0.0,
        }
    }

    /// Advances by `dt` with the brake demand held at `demand` (0–1).
    pub fn advance(&mut self, demand: f64, dt: f64) {
        let speed_before = self.speed;
        let command = self.brake.max_torque * demand.clamp(0.0, 1.0);
        self.brake_torque = command + (self.brake_torque - command) * (-dt / self.brake.lag).exp();
        match self.kind {
            VehicleKind::Bench(bench) => {
                let torque = if self.wheel_speed > 0.0 {
                    self.brake_torque + bench.drag_torque
                } else {
                    0.0
                };
                self.wheel_speed = (self.wheel_speed - torque / bench.inertia * dt).max(0.0);
                self.speed = self.wheel_speed * bench.rolling_radius;
            }
            VehicleKind::QuarterCar(car) => {
                // A step a master rounded (libcosim's integer nanoseconds) keeps its substep count.
                let n = (dt / WHEEL_SUBSTEP - 1e-9).ceil().max(1.0);
                let h = dt / n;
                for _ in 0..n as usize {
                    self.quarter_car_substep(&car, h);
                }
            }
        }
        // Trapezoidal: the speed falls nearly linearly within a step.
        self.distance += 0.5 * (speed_before + self.speed) * dt;
    }

    fn quarter_car_substep(&mut self, car: &QuarterCar, h: f64) {
        if self.speed <= STANDSTILL_SPEED {
            // Below walking pace the braked wheel holds the car: standstill.
            self.speed = 0.0;
            self.wheel_speed = 0.0;
            return;
        }
        let r = car.rolling_radius;
        // Slip regularised at walking speed so the wheel equation stays well posed near standstill.
        let slip = ((self.speed - self.wheel_speed * r) / self.speed.max(0.5)).clamp(-1.0, 1.0);
        let load = car.normal_load(self.deceleration);
        let tire_force = car.friction_coefficient(slip) * load;
        self.deceleration = tire_force / car.corner_mass();
        self.speed = (self.speed - self.deceleration * h).max(0.0);
        let brake = if self.wheel_speed > 0.0 {
            self.brake_torque
        } else {
            0.0
        };
        let wheel_accel = (tire_force * r - brake) / car.wheel_inertia;
        self.wheel_speed = (self.wheel_speed + wheel_accel * h).max(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_decelerates_at_max_torque_over_inertia() {
        let mut v = Vehicle::new(
            VehicleKind::Bench(FlywheelBench::default()),
            MrBrake::default(),
            20.0,
        );
        for _ in 0..1000 {
            v.advance(1.0, 0.001);
        }
        let v1 = v.speed;
        for _ in 0..1000 {
            v.advance(1.0, 0.001);
        }
        let decel = v1 - v.speed;
        let expected = (240.3 + 0.5) / 12.77 * 0.24;
        assert!((decel - expected).abs() < 1e-3, "{decel} vs {expected}");
    }

    #[test]
    fn quarter_car_stops_without_locking() {
        let car = QuarterCar::default();
        let mut v = Vehicle::new(VehicleKind::QuarterCar(car), MrBrake::default(), 20.0);
        let mut t = 0.0;
        while v.speed > 0.0 && t < 20.0 {
            v.advance(1.0, 0.001);
            t += 0.001;
            if v.speed > 1.0 {
                assert!(v.wheel_speed > 0.0, "wheel locked at {t}");
            }
        }
        // About T_max / (r · (m_corner + J_w / r²)) = 3.2 m/s², plus the brake lag.
        let r = car.rolling_radius;
        let decel = 240.3 / r / (car.corner_mass() + car.wheel_inertia / (r * r));
        let expected = 20.0 / decel + 0.05;
        assert!((t - expected).abs() < 0.1, "{t} vs {expected}");
    }
}
