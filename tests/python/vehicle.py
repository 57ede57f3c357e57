"""Wheel-side models for the co-simulation tests, written here independently
of the Rust code (mrpedal::vehicle): the pedal simulator FMU's brake demand
drives an MR brake with its own coil lag, on

- the flywheel test bench of the paper's Table 1 (AMRBTB): J = 12.77 kg m^2,
  tire rolling radius 0.24 m, vehicle speed = flywheel speed x 0.24;
- a quarter-car: one front wheel with longitudinal load transfer and a
  Pacejka "magic formula" tire friction curve (dry asphalt).

Brake torque command = brake_demand x 240.3 N m (MR brake maximum, Table 1),
followed with a first-order lag of 50 ms (exact discretisation).
"""

import math

MAX_TORQUE = 240.3      # N m
BRAKE_LAG = 0.050       # s
GRAVITY = 9.81


class MrBrake:
    def __init__(self, max_torque=MAX_TORQUE, lag=BRAKE_LAG):
        self.max_torque = max_torque
        self.lag = lag
        self.torque = 0.0

    def advance(self, demand, dt):
        command = self.max_torque * min(max(demand, 0.0), 1.0)
        self.torque = command + (self.torque - command) * math.exp(-dt / self.lag)
        return self.torque


class FlywheelBench:
    """J dw/dt = -T_brake while the flywheel turns."""

    def __init__(self, speed, inertia=12.77, radius=0.24):
        self.inertia = inertia
        self.radius = radius
        self.omega = speed / radius
        self.brake = MrBrake()

    @property
    def speed(self):
        return self.omega * self.radius

    def stopped(self):
        return self.omega <= 0.0

    def advance(self, demand, dt):
        # The brake torque changes within the step: integrate the lag exactly
        # (mean torque of the first-order response over dt).
        t0 = self.brake.torque
        self.brake.advance(demand, dt)
        command = self.brake.max_torque * min(max(demand, 0.0), 1.0)
        lag = self.brake.lag
        mean = command + (t0 - command) * lag / dt * (1.0 - math.exp(-dt / lag))
        self.omega = max(0.0, self.omega - mean / self.inertia * dt)


def magic_formula(slip, b=10.0, c=1.9, d=1.0, e=0.97):
    """Pacejka longitudinal friction coefficient for dry asphalt."""
    x = b * slip
    return d * math.sin(c * math.atan(x - e * (x - math.atan(x))))


class QuarterCar:
    """One front corner of a 1150 kg car (wheelbase 2.34 m, CG 1.15 m behind
    the front axle, 0.55 m high): the corner's share of the mass decelerated
    by the tire force, the wheel spun down by the brake torque."""

    def __init__(self, speed, mass=1150.0, wheelbase=2.34, cg_front=1.15, cg_height=0.55,
                 radius=0.24, wheel_inertia=1.2, substep=1e-4):
        self.mass = mass
        self.wheelbase = wheelbase
        self.cg_height = cg_height
        self.corner_mass = 0.5 * mass * (wheelbase - cg_front) / wheelbase
        self.static_load = self.corner_mass * GRAVITY
        self.radius = radius
        self.wheel_inertia = wheel_inertia
        self.substep = substep
        self.speed = speed
        self.omega = speed / radius
        self.deceleration = 0.0
        self.brake = MrBrake()
        self.max_slip = 0.0

    def stopped(self):
        return self.speed <= 0.05

    def normal_load(self):
        # Longitudinal load transfer onto the front axle, half per wheel.
        return self.static_load + 0.5 * self.mass * self.deceleration * self.cg_height / self.wheelbase

    def advance(self, demand, dt):
        n = max(1, int(math.ceil(dt / self.substep - 1e-9)))
        h = dt / n
        for _ in range(n):
            torque = self.brake.advance(demand, h)
            if self.stopped():
                self.speed, self.omega = 0.0, 0.0
                return
            slip = (self.speed - self.omega * self.radius) / max(self.speed, 1.0)
            self.max_slip = max(self.max_slip, slip)
            force = magic_formula(slip) * self.normal_load()
            self.deceleration = force / self.corner_mass
            # Semi-implicit: the wheel sees the tire force of this substep.
            self.speed = max(0.0, self.speed - self.deceleration * h)
            brake = torque if self.omega > 0.0 else 0.0
            self.omega = max(0.0, self.omega + (force * self.radius - brake) / self.wheel_inertia * h)
