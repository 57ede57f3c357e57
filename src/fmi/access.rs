//! Getters and setters of the FMU variables into [`SystemParams`] and
//! [`Outputs`]: one exhaustive `match` per FMI type over [`Var`], so every
//! variable of the table in `variables.rs` has exactly one home.

use super::description::{EffectSwitch, Var};
use crate::controller::ControllerMode;
use crate::effects::Effect;
use crate::params::SystemParams;
use crate::system::Outputs;

/// Why a value cannot be read or written through the requested FMI type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mismatch {
    /// The variable is of another FMI type.
    WrongType,
}

pub fn effect(e: EffectSwitch) -> Effect {
    match e {
        EffectSwitch::Spring => Effect::Spring,
        EffectSwitch::Friction => Effect::Friction,
        EffectSwitch::Viscous => Effect::Viscous,
        EffectSwitch::CoilLag => Effect::CoilLag,
        EffectSwitch::Hysteresis => Effect::Hysteresis,
        EffectSwitch::Thermal => Effect::Thermal,
        EffectSwitch::Inertia => Effect::Inertia,
    }
}

/// Enumeration value (1-based, order of `CONTROLLER_MODES`) of a mode.
pub fn mode_value(mode: ControllerMode) -> i32 {
    match mode {
        ControllerMode::OpenLoop => 1,
        ControllerMode::Rtzrc => 2,
        ControllerMode::Pid => 3,
        ControllerMode::RtzOnly => 4,
        ControllerMode::TrackingOnly => 5,
    }
}

pub fn mode_from_value(value: i32) -> Option<ControllerMode> {
    ControllerMode::ALL
        .into_iter()
        .find(|&m| mode_value(m) == value)
}

/// A mutable `f64` parameter slot, `None` if `var` is not a Real parameter.
fn real_param(var: Var, p: &mut SystemParams) -> Option<&mut f64> {
    let c = &mut p.controller;
    let pl = &mut p.plant;
    let n = &mut p.noise;
    Some(match var {
        Var::PwmPeriod => &mut c.pwm_period,
        Var::TrackingTime => &mut c.tracking_time,
        Var::RtzDeadband => &mut c.rtz_deadband,
        Var::PidKp => &mut c.pid.kp,
        Var::PidKi => &mut c.pid.ki,
        Var::PidKd => &mut c.pid.kd,
        Var::BpccDisplacement(k) => c.bpcc.displacement.get_mut(k)?,
        Var::BpccForce(k) => c.bpcc.force.get_mut(k)?,
        Var::NominalSupplyVoltage => &mut c.nominal_coil.supply_voltage,
        Var::NominalResistance => &mut c.nominal_coil.resistance,
        Var::NominalInductance => &mut c.nominal_coil.inductance,
        Var::EncoderCounts => &mut c.encoder_counts_per_rev,
        Var::BrakeDemandStart => &mut c.brake_demand.start,
        Var::BrakeDemandFull => &mut c.brake_demand.full,
        Var::PedalArm => &mut pl.kinematics.pedal_arm,
        Var::GearRatio => &mut pl.kinematics.gear_ratio,
        Var::MaxDisplacement => &mut pl.kinematics.max_displacement,
        Var::DamperInnerRadius => &mut pl.damper.inner_radius,
        Var::DamperOuterRadius => &mut pl.damper.outer_radius,
        Var::DamperGap => &mut pl.damper.gap,
        Var::FluxSaturation => &mut pl.damper.flux_saturation,
        Var::FluxLinear => &mut pl.damper.flux_linear,
        Var::FluxQuadratic => &mut pl.damper.flux_quadratic,
        Var::FluxEq4Limit => &mut pl.damper.flux_eq4_limit,
        Var::PreyieldDisplacement => &mut pl.damper.preyield_displacement,
        Var::SupplyVoltage => &mut pl.coil.supply_voltage,
        Var::CoilResistance => &mut pl.coil.resistance,
        Var::CoilInductance => &mut pl.coil.inductance,
        Var::SpringStiffness => &mut pl.spring.stiffness,
        Var::FrictionForce => &mut pl.friction.force,
        Var::FrictionPresliding => &mut pl.friction.presliding_displacement,
        Var::Viscosity => &mut pl.viscous.viscosity,
        Var::HysteresisWeight => &mut pl.hysteresis.weight,
        Var::HysteresisRate => &mut pl.hysteresis.rate,
        Var::TemperatureCoefficient => &mut pl.thermal.temperature_coefficient,
        Var::ThermalResistance => &mut pl.thermal.thermal_resistance,
        Var::HeatCapacity => &mut pl.thermal.heat_capacity,
        Var::InitialTemperatureRise => &mut pl.thermal.initial_temperature_rise,
        Var::PedalMass => &mut pl.inertia.pedal_mass,
        Var::RotorMass => &mut pl.inertia.rotor_mass,
        Var::ForceNoise => &mut n.force_noise,
        Var::CurrentNoise => &mut n.current_noise,
        Var::FrictionFluctuation => &mut n.friction_fluctuation,
        Var::FrictionCorrelationTime => &mut n.friction_correlation_time,
        Var::PedalDisplacement
        | Var::PedalForce
        | Var::CoilCurrent
        | Var::PwmDuty
        | Var::ReferenceForce
        | Var::PedalVelocityEstimate
        | Var::RtzActive
        | Var::BrakeDemand
        | Var::TargetCurrent
        | Var::PedalVelocity
        | Var::TrueCoilCurrent
        | Var::CoilTemperatureRise
        | Var::ControllerMode
        | Var::Enable(_)
        | Var::NoiseSeed
        | Var::ParameterFile => return None,
    })
}

/// Value of a Real variable: an output from `o`, the input from `input`, a parameter from `p`.
pub fn get_real(var: Var, p: &SystemParams, o: &Outputs, input: f64) -> Result<f64, Mismatch> {
    Ok(match var {
        Var::PedalDisplacement => input,
        Var::PedalForce => o.pedal_force,
        Var::CoilCurrent => o.coil_current,
        Var::PwmDuty => o.pwm_duty,
        Var::ReferenceForce => o.reference_force,
        Var::PedalVelocityEstimate => o.pedal_velocity_estimate,
        Var::BrakeDemand => o.brake_demand,
        Var::TargetCurrent => o.target_current,
        Var::PedalVelocity => o.pedal_velocity,
        Var::TrueCoilCurrent => o.true_coil_current,
        Var::CoilTemperatureRise => o.coil_temperature_rise,
        other => {
            let mut copy = *p;
            *real_param(other, &mut copy).ok_or(Mismatch::WrongType)?
        }
    })
}

/// Writes a Real parameter into `p` (the input is handled by the instance).
pub fn set_real_param(var: Var, p: &mut SystemParams, value: f64) -> Result<(), Mismatch> {
    *real_param(var, p).ok_or(Mismatch::WrongType)? = value;
    Ok(())
}

/// Integer and Enumeration variables.
pub fn get_integer(var: Var, p: &SystemParams) -> Result<i32, Mismatch> {
    match var {
        Var::ControllerMode => Ok(mode_value(p.controller.mode)),
        // The seed is an u64 in the core; the FMU exposes 0..=i32::MAX.
        Var::NoiseSeed => Ok(p.noise.seed.min(i32::MAX as u64) as i32),
        _ => Err(Mismatch::WrongType),
    }
}

pub fn set_integer(var: Var, p: &mut SystemParams, value: i32) -> Result<bool, Mismatch> {
    match var {
        Var::ControllerMode => match mode_from_value(value) {
            Some(mode) => {
                p.controller.mode = mode;
                Ok(true)
            }
            None => Ok(false),
        },
        Var::NoiseSeed => {
            if value < 0 {
                return Ok(false);
            }
            p.noise.seed = value as u64;
            Ok(true)
        }
        _ => Err(Mismatch::WrongType),
    }
}

pub fn get_boolean(var: Var, p: &SystemParams, o: &Outputs) -> Result<bool, Mismatch> {
    match var {
        Var::RtzActive => Ok(o.rtz_active),
        Var::Enable(e) => Ok(p.plant.effects.get(effect(e))),
        _ => Err(Mismatch::WrongType),
    }
}

pub fn set_boolean(var: Var, p: &mut SystemParams, value: bool) -> Result<(), Mismatch> {
    match var {
        Var::Enable(e) => {
            p.plant.effects.set(effect(e), value);
            Ok(())
        }
        _ => Err(Mismatch::WrongType),
    }
}
