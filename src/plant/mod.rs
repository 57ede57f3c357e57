//! The physical pedal simulator: pedal, end stop, gears, overrunning clutch,
//! disk MR damper, coil, friction, preloaded return spring, inertia
//! (docs/model.md §1–§5, §9).
//!
//! The plant is displacement driven: the driver (or a measurement, or an FMI
//! master) imposes the pedal displacement, the plant answers with the pedal
//! force. Displacement arrives as samples; between samples it is held, and the
//! rate-independent laws (pre-yield, pre-sliding friction, clutch) see each
//! increment exactly, so there is no step-size-dependent chatter at v = 0.
//! The pedal's mass follows the input through the foot–pedal contact, solved
//! exactly with the input's velocity change spread over each interval
//! ([`contact`]), so the inertial force is bounded and does not depend on the
//! sample step.
//! The coil is driven by a PWM average voltage (or, on a test bench, by an
//! imposed current) and integrated exactly between updates.

pub mod contact;
pub mod damper;

use serde::{Deserialize, Serialize};

use crate::effects::Effect;
use crate::params::PlantParams;

/// Displacement changes below this are no motion, m (1 pm: far below any encoder).
pub const MOTION_THRESHOLD: f64 = 1e-12;

/// Below this force the foot–pedal contact is at rest, N.
const CONTACT_REST_FORCE: f64 = 1e-9;

/// A moving mass below this (a milligram) is none, kg: its inertial force
/// `m·a` is nothing a force sensor sees, and its contact's poles (`k/m`,
/// `c/m`) would overflow to NaN for the tiniest masses the range admits.
pub const MASSLESS: f64 = 1e-6;

/// Everything that evolves in the plant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Pedal displacement `s`, m.
    pub displacement: f64,
    /// Pedal velocity over the last displacement increment, m/s.
    pub velocity: f64,
    /// Acceleration of the pedal mass following the input through the
    /// foot–pedal contact, m/s² (docs/model.md §9).
    pub acceleration: f64,
    /// Compression `δ = s − s_m` of the foot–pedal contact (`s_m` the pedal
    /// mass's position), m (docs/model.md §9).
    pub contact_compression: f64,
    /// Its rate `dδ/dt`, m/s.
    pub contact_compression_rate: f64,
    /// Overrunning clutch engaged (pressing or holding).
    pub engaged: bool,
    /// Pre-yield state φ ∈ [0, 1] of the MR fluid (docs/model.md §2).
    pub preyield: f64,
    /// Pre-sliding friction state ψ ∈ [−1, 1].
    pub friction_state: f64,
    /// Coil current, A.
    pub current: f64,
    /// Hysteresis state z ∈ [−1, 1] (docs/model.md §3).
    pub hysteresis_state: f64,
    /// Coil temperature above the reference temperature, K.
    pub temperature_rise: f64,
}

impl PlantState {
    /// At rest at `displacement`: no current, relaxed fluid, coil at its initial temperature.
    pub fn at_rest(displacement: f64, params: &PlantParams) -> Self {
        Self {
            displacement,
            velocity: 0.0,
            acceleration: 0.0,
            contact_compression: 0.0,
            contact_compression_rate: 0.0,
            engaged: true,
            preyield: 0.0,
            friction_state: 0.0,
            current: 0.0,
            hysteresis_state: 0.0,
            temperature_rise: if params.effects.get(Effect::Thermal) {
                params.thermal.initial_temperature_rise
            } else {
                0.0
            },
        }
    }
}

/// The pedal force and where it comes from, N.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ForceBreakdown {
    /// MR damper yield force (pre-yield law times yield force of Eq. 3–4).
    pub damper: f64,
    /// MR fluid viscous force (Eq. 3, second term).
    pub viscous: f64,
    pub friction: f64,
    pub spring: f64,
    pub inertia: f64,
}

impl ForceBreakdown {
    pub fn total(&self) -> f64 {
        self.damper + self.viscous + self.friction + self.spring + self.inertia
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plant {
    pub params: PlantParams,
    pub state: PlantState,
    /// Multiplier on the friction force; the virtual rig makes it fluctuate around 1.
    pub friction_scale: f64,
    /// `(dt·R/L, e^(−dt·R/L))` of the last coil update: steps repeat, exp need not.
    coil_decay: (f64, f64),
    contact_propagator: contact::CachedPropagator,
}

/// `target − (target − x)·e^(−amount)`: the exact solution of a first-order
/// approach to `target` over `amount` time constants (or displacement / current scales).
pub fn approach(x: f64, target: f64, amount: f64) -> f64 {
    if x == target {
        // Saturated states (φ = 1, ψ = ±1, z = ±1) are the common case: skip the exp.
        return target;
    }
    target - (target - x) * (-amount).exp()
}

impl Plant {
    pub fn new(params: PlantParams) -> Self {
        Self {
            params,
            state: PlantState::at_rest(0.0, &params),
            friction_scale: 1.0,
            coil_decay: (0.0, 1.0),
            contact_propagator: contact::CachedPropagator::default(),
        }
    }

    /// The pedal moves to `displacement`, `dt` seconds after the previous sample.
    ///
    /// The increment is applied exactly to the rate-independent laws; the
    /// velocity is the backward difference over `dt` (dt > 0), and the pedal
    /// mass follows the input through the foot–pedal contact (docs/model.md §9).
    pub fn move_to(&mut self, displacement: f64, dt: f64) {
        let st = &mut self.state;
        let mut ds = displacement - st.displacement;
        let mut displacement = displacement;
        if ds.abs() < MOTION_THRESHOLD {
            // Floating-point jitter on a held pedal (an interpolating master's
            // 0.1 becoming 0.09999999999999999) is no motion, not a release.
            ds = 0.0;
            displacement = st.displacement;
        }
        let velocity = ds / dt;
        let velocity_change = velocity - st.velocity;
        st.velocity = velocity;
        st.displacement = displacement;
        if ds > 0.0 {
            // Pressing: the clutch drives the rotor, the fluid strains towards yield.
            st.engaged = true;
            st.preyield = approach(
                st.preyield,
                1.0,
                ds / self.params.damper.preyield_displacement,
            );
        } else if ds < 0.0 {
            // Releasing: the overrunning clutch freewheels, the damper carries nothing.
            st.engaged = false;
            st.preyield = 0.0;
        } else {
            // Holding: the clutch locks in the pressing direction, φ is kept.
            st.engaged = true;
        }
        if ds != 0.0 {
            let direction = ds.signum();
            st.friction_state = approach(
                st.friction_state,
                direction,
                ds.abs() / self.params.friction.presliding_displacement,
            );
        }
        self.advance_contact(velocity_change, dt);
    }

    /// The mass the foot moves: the rotor only while the clutch is engaged
    /// (it freewheels on release, docs/model.md §1).
    pub fn moving_mass(&self) -> f64 {
        let inertia = &self.params.inertia;
        if self.state.engaged {
            inertia.pedal_mass + inertia.rotor_mass
        } else {
            inertia.pedal_mass
        }
    }

    /// The contact over one interval. A foot's velocity cannot jump, so the
    /// input's velocity change seen at this sample is spread over the
    /// interval: constant acceleration `a`, under which `δ − m·a/k` obeys the
    /// free oscillator and the exact solution applies (docs/model.md §9).
    fn advance_contact(&mut self, velocity_change: f64, dt: f64) {
        let mass = self.moving_mass();
        let inertia = self.params.inertia;
        let st = &mut self.state;
        if !self.params.effects.get(Effect::Inertia) || mass < MASSLESS {
            st.acceleration = 0.0;
            st.contact_compression = 0.0;
            st.contact_compression_rate = 0.0;
            return;
        }
        let k = inertia.contact_stiffness;
        let c = k * inertia.contact_retardation_time;
        let phi = self.contact_propagator.get(mass, k, c, dt);
        let steady = mass * (velocity_change / dt) / k;
        let (x, v) = (st.contact_compression - steady, st.contact_compression_rate);
        let (x, v) = (
            phi[0][0] * x + phi[0][1] * v + steady,
            phi[1][0] * x + phi[1][1] * v,
        );
        // A contact at rest carries exactly nothing (and decays no further
        // into subnormal numbers): the force is then held while the pedal is.
        let at_rest = (k * x).abs() + (c * v).abs() < CONTACT_REST_FORCE;
        st.contact_compression = if at_rest { 0.0 } else { x };
        st.contact_compression_rate = if at_rest { 0.0 } else { v };
        // Not finite if the contact state is not, which restored states are checked for.
        self.state.acceleration = self.contact_force() / mass;
    }

    /// The force the foot–pedal contact transmits, `k·δ + c·δ̇`, N: the pedal
    /// mass's inertial force (docs/model.md §9).
    pub fn contact_force(&self) -> f64 {
        let inertia = &self.params.inertia;
        let k = inertia.contact_stiffness;
        let c = k * inertia.contact_retardation_time;
        k * self.state.contact_compression + c * self.state.contact_compression_rate
    }

    /// Coil resistance at the present temperature, Ω.
    pub fn coil_resistance(&self) -> f64 {
        let p = &self.params;
        if p.effects.get(Effect::Thermal) {
            p.coil.resistance
                * (1.0 + p.thermal.temperature_coefficient * self.state.temperature_rise)
        } else {
            p.coil.resistance
        }
    }

    /// The coil sees the PWM average voltage `U·duty` for `dt` seconds (Eq. 9, exact).
    pub fn drive_duty(&mut self, duty: f64, dt: f64) {
        let resistance = self.coil_resistance();
        let steady = self.params.coil.supply_voltage * duty.clamp(0.0, 1.0) / resistance;
        let current = if self.params.effects.get(Effect::CoilLag) {
            let amount = dt * resistance / self.params.coil.inductance;
            if amount != self.coil_decay.0 {
                self.coil_decay = (amount, (-amount).exp());
            }
            steady - (steady - self.state.current) * self.coil_decay.1
        } else {
            steady
        };
        self.set_current(current, dt);
    }

    /// The coil current is imposed (a current-source test, or a measured current).
    pub fn drive_current(&mut self, current: f64, dt: f64) {
        self.set_current(current.max(0.0), dt);
    }

    fn set_current(&mut self, current: f64, dt: f64) {
        let p = self.params;
        let resistance = self.coil_resistance();
        let st = &mut self.state;
        let change = current - st.current;
        if p.effects.get(Effect::Hysteresis) && change != 0.0 {
            // Within one update the current is monotone, so the Duhem law integrates exactly.
            st.hysteresis_state = approach(
                st.hysteresis_state,
                change.signum(),
                p.hysteresis.rate * change.abs(),
            );
        }
        if p.effects.get(Effect::Thermal) && dt > 0.0 {
            let mean_square = 0.5 * (current * current + st.current * st.current);
            let steady = mean_square * resistance * p.thermal.thermal_resistance;
            let time_constant = p.thermal.thermal_resistance * p.thermal.heat_capacity;
            st.temperature_rise = approach(st.temperature_rise, steady, dt / time_constant);
        }
        st.current = current;
    }

    /// The current the MR fluid responds to, after magnetic hysteresis, A.
    pub fn effective_current(&self) -> f64 {
        if self.params.effects.get(Effect::Hysteresis) {
            self.state.current * (1.0 - self.params.hysteresis.weight * self.state.hysteresis_state)
        } else {
            self.state.current
        }
    }

    /// Pedal force at the force sensor, split by origin.
    pub fn force_breakdown(&self) -> ForceBreakdown {
        let p = &self.params;
        let st = &self.state;
        let fx = &p.effects;
        let damper =
            damper::yield_force(&p.damper, &p.kinematics, self.effective_current()) * st.preyield;
        let viscous = if fx.get(Effect::Viscous) && st.engaged && st.velocity > 0.0 {
            damper::viscous_force(&p.damper, &p.kinematics, p.viscous.viscosity, st.velocity)
        } else {
            0.0
        };
        let friction = if fx.get(Effect::Friction) {
            p.friction.force * self.friction_scale * st.friction_state
        } else {
            0.0
        };
        let spring = if fx.get(Effect::Spring) {
            // The installed pre-twist: P ≥ friction, so the pedal returns by itself (§4).
            p.spring.preload + p.spring.stiffness * st.displacement
        } else {
            0.0
        };
        let inertia = if fx.get(Effect::Inertia) {
            self.contact_force()
        } else {
            0.0
        };
        let share = self.foot_share();
        ForceBreakdown {
            damper: share * damper,
            viscous: share * viscous,
            friction: share * friction,
            spring: share * spring,
            inertia: share * inertia,
        }
    }

    /// Fraction of the pedal's load the foot carries; the end stop at s = 0
    /// carries the rest (preload included), handing it over linearly as it
    /// unloads over `stop_travel` (docs/model.md §1, §4).
    pub fn foot_share(&self) -> f64 {
        let s = self.state.displacement;
        let travel = self.params.kinematics.stop_travel;
        if s <= 0.0 {
            0.0
        } else if s >= travel {
            1.0
        } else {
            s / travel
        }
    }

    /// Pedal force at the force sensor, N.
    pub fn pedal_force(&self) -> f64 {
        self.force_breakdown().total()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::EffectSwitches;

    fn press(plant: &mut Plant, to: f64, velocity: f64, dt: f64) {
        let from = plant.state.displacement;
        let steps = ((to - from) / (velocity * dt)).ceil() as usize;
        for k in 1..=steps {
            plant.move_to((from + k as f64 * velocity * dt).min(to), dt);
        }
    }

    #[test]
    fn exact_coil_solution_matches_fine_integration() {
        let mut exact = Plant::new(PlantParams::default());
        let mut fine = exact;
        let duty = 0.6;
        let dt = 0.020;
        exact.drive_duty(duty, dt);
        // Fine explicit Euler on L dI/dt + R I = U d.
        let c = fine.params.coil;
        let n = 200_000;
        let h = dt / n as f64;
        let mut i = 0.0;
        for _ in 0..n {
            i += h * (c.supply_voltage * duty - c.resistance * i) / c.inductance;
        }
        fine.state.current = i;
        assert!((exact.state.current - fine.state.current).abs() < 1e-6);
    }

    #[test]
    fn spring_gives_preload_plus_12_newton_at_full_stroke_and_nothing_on_the_stop() {
        let mut plant = Plant::new(PlantParams {
            effects: EffectSwitches::only(&[crate::effects::Effect::Spring]),
            ..Default::default()
        });
        assert_eq!(plant.pedal_force(), 0.0);
        press(&mut plant, 0.120, 0.05, 0.001);
        let preload = plant.params.spring.preload;
        assert!((plant.pedal_force() - preload - 12.0).abs() < 1e-9);
        // Halfway through the stop's travel the foot carries half of it.
        plant.move_to(0.5 * plant.params.kinematics.stop_travel, 0.001);
        assert!((plant.pedal_force() - 0.5 * preload).abs() < 0.01);
        plant.move_to(0.0, 0.001);
        assert_eq!(plant.pedal_force(), 0.0);
    }

    #[test]
    fn damper_never_pushes_and_is_free_while_releasing() {
        let mut plant = Plant::new(PlantParams::default());
        plant.drive_current(1.0, 0.0);
        let dt = 0.001;
        for k in 0..3000 {
            let t = k as f64 * dt;
            let s = 0.06 + 0.05 * (2.0 * std::f64::consts::PI * t).sin();
            plant.move_to(s, dt);
            let f = plant.force_breakdown();
            let damper = f.damper + f.viscous;
            assert!(damper * plant.state.velocity >= 0.0, "power < 0 at t = {t}");
            if plant.state.velocity < 0.0 {
                assert_eq!(damper, 0.0);
            }
        }
    }

    #[test]
    fn force_is_held_while_the_pedal_is_held() {
        let mut plant = Plant::new(PlantParams::default());
        plant.drive_current(0.8, 0.0);
        press(&mut plant, 0.05, 0.05, 0.001);
        plant.move_to(0.05, 0.001); // first held sample: velocity drops to 0
        // The quasi-static force is held from the first held sample on; the
        // pedal mass rings out on the contact and comes to rest.
        let held = plant.pedal_force() - plant.force_breakdown().inertia;
        for _ in 0..1000 {
            plant.move_to(0.05, 0.001);
            let f = plant.pedal_force() - plant.force_breakdown().inertia;
            assert!((f - held).abs() < 1e-9, "{f} vs {held}");
        }
        assert_eq!(plant.force_breakdown().inertia, 0.0);
        for _ in 0..1000 {
            plant.move_to(0.05, 0.001);
            let f = plant.pedal_force();
            assert!((f - held).abs() < 1e-9, "{f} vs {held}");
        }
        assert!(held > 300.0);
        // Floating-point jitter of a held pedal is not a release.
        plant.move_to(0.05 - 1e-17, 0.001);
        plant.move_to(0.05 + 1e-16, 0.001);
        assert!((plant.pedal_force() - held).abs() < 1e-9);
    }
}
