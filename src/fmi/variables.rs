// The FMU's variables: the one table `modelDescription.xml` is generated from.
//
// Data only, no crate types: `build.rs` `include!`s this file (and `xml.rs`)
// to write the model description it packs, and the library uses the same
// table at run time (value references, types, ranges, tunability). The
// getters and setters into `SystemParams`/`Outputs` are in `access.rs`, an
// exhaustive `match` on `Var`, so a variable cannot be declared here and
// forgotten there. Value references are positions in `variables()`:
// append new variables at the end so existing references stay stable.
//
// Plain `//` comments on purpose: an inner doc comment would not survive `include!`.

/// What a variable is in the model (FMI 2.0 `causality`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Input,
    Output,
    Parameter,
}

/// FMI 2.0 `variability`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Parameter set before the run (instantiated or initialization mode).
    Fixed,
    /// Parameter that may also change between communication steps.
    Tunable,
    Discrete,
    Continuous,
}

/// The switchable effects of MODEL.md §9 (mirrors `crate::effects::Effect`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EffectSwitch {
    Spring,
    Friction,
    Viscous,
    CoilLag,
    Hysteresis,
    Thermal,
    Inertia,
}

pub const EFFECT_SWITCHES: [(EffectSwitch, &str, bool); 7] = [
    (EffectSwitch::Spring, "spring", true),
    (EffectSwitch::Friction, "friction", true),
    (EffectSwitch::Viscous, "viscous", true),
    (EffectSwitch::CoilLag, "coil_lag", true),
    (EffectSwitch::Hysteresis, "hysteresis", true),
    (EffectSwitch::Thermal, "thermal", false),
    (EffectSwitch::Inertia, "inertia", true),
];

/// Every variable of the FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Var {
    // Input.
    PedalDisplacement,
    // Outputs.
    PedalForce,
    CoilCurrent,
    PwmDuty,
    ReferenceForce,
    PedalVelocityEstimate,
    RtzActive,
    BrakeDemand,
    TargetCurrent,
    PedalVelocity,
    TrueCoilCurrent,
    CoilTemperatureRise,
    // Controller parameters.
    ControllerMode,
    PwmPeriod,
    TrackingTime,
    RtzDeadband,
    PidKp,
    PidKi,
    PidKd,
    BpccDisplacement(usize),
    BpccForce(usize),
    NominalSupplyVoltage,
    NominalResistance,
    NominalInductance,
    EncoderCounts,
    BrakeDemandStart,
    BrakeDemandFull,
    // Plant: kinematics, damper, coil.
    PedalArm,
    GearRatio,
    MaxDisplacement,
    DamperInnerRadius,
    DamperOuterRadius,
    DamperGap,
    FluxSaturation,
    FluxLinear,
    FluxQuadratic,
    FluxEq4Limit,
    PreyieldDisplacement,
    SupplyVoltage,
    CoilResistance,
    CoilInductance,
    // Effects and their parameters.
    Enable(EffectSwitch),
    SpringStiffness,
    FrictionForce,
    FrictionPresliding,
    Viscosity,
    HysteresisWeight,
    HysteresisRate,
    TemperatureCoefficient,
    ThermalResistance,
    HeatCapacity,
    InitialTemperatureRise,
    PedalMass,
    RotorMass,
    // Virtual-rig noise (off by default).
    ForceNoise,
    CurrentNoise,
    FrictionFluctuation,
    FrictionCorrelationTime,
    NoiseSeed,
    // A parameter file to load (JSON, `mrpedal-parameters`).
    ParameterFile,
}

/// Type, start value and range of a variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Real {
        unit: &'static str,
        display_unit: Option<&'static str>,
        /// `None` for outputs (initial = calculated: FMI 2.0 forbids a start value).
        start: Option<f64>,
        min: f64,
        max: f64,
    },
    Integer {
        start: i32,
        min: i32,
        max: i32,
    },
    Boolean {
        start: Option<bool>,
    },
    /// The `ControllerMode` enumeration type.
    Enumeration {
        start: i32,
    },
    String {
        start: &'static str,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VarInfo {
    pub var: Var,
    pub name: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub kind: Kind,
    pub description: &'static str,
    /// For outputs: the value at an instant depends on the input set at that instant.
    pub feedthrough: bool,
}

/// Name, items (1-based values) and descriptions of the controller-mode enumeration.
pub const CONTROLLER_MODE_TYPE: &str = "ControllerMode";
pub const CONTROLLER_MODES: [(&str, &str); 5] = [
    (
        "open-loop",
        "without control algorithm: duty from Eq. 14 directly, no RTZ, no current tracking",
    ),
    (
        "rtzrc",
        "the paper's controller: return-to-zero (Eq. 15) plus real-time current tracking (Eq. 12)",
    ),
    (
        "pid",
        "PID on the current error with RTZ, anti-windup and integrator reset on RTZ",
    ),
    ("rtz-only", "return-to-zero alone"),
    ("tracking-only", "real-time current tracking alone"),
];

/// Units: name, SI base-unit exponents (kg, m, s, A, K), display units (name, factor).
pub struct UnitDef {
    pub name: &'static str,
    pub exponents: [(&'static str, i32); 5],
    pub display: &'static [(&'static str, f64)],
}

const fn unit(
    name: &'static str,
    kg: i32,
    m: i32,
    s: i32,
    a: i32,
    k: i32,
    display: &'static [(&'static str, f64)],
) -> UnitDef {
    UnitDef {
        name,
        exponents: [("kg", kg), ("m", m), ("s", s), ("A", a), ("K", k)],
        display,
    }
}

pub const UNITS: [UnitDef; 21] = [
    unit("m", 0, 1, 0, 0, 0, &[("mm", 1000.0)]),
    unit("m/s", 0, 1, -1, 0, 0, &[("mm/s", 1000.0)]),
    unit("s", 0, 0, 1, 0, 0, &[("ms", 1000.0)]),
    unit("N", 1, 1, -2, 0, 0, &[]),
    unit("A", 0, 0, 0, 1, 0, &[]),
    unit("1", 0, 0, 0, 0, 0, &[("%", 100.0)]),
    unit("V", 1, 2, -3, -1, 0, &[]),
    unit("Ohm", 1, 2, -3, -2, 0, &[]),
    unit("H", 1, 2, -2, -2, 0, &[]),
    unit("T", 1, 0, -2, -1, 0, &[]),
    unit("T/A", 1, 0, -2, -2, 0, &[]),
    unit("T/A2", 1, 0, -2, -3, 0, &[]),
    unit("Pa.s", 1, -1, -1, 0, 0, &[]),
    unit("N/m", 1, 0, -2, 0, 0, &[]),
    unit("kg", 1, 0, 0, 0, 0, &[]),
    unit("1/A", 0, 0, 0, -1, 0, &[]),
    unit("1/K", 0, 0, 0, 0, -1, &[]),
    unit("K/W", -1, -2, 3, 0, 1, &[]),
    unit("K", 0, 0, 0, 0, 1, &[]),
    unit("J/K", 1, 2, -2, 0, -1, &[]),
    unit("1/s", 0, 0, -1, 0, 0, &[]),
];

/// Log categories the FMU declares (and `fmi2SetDebugLogging` accepts).
pub const LOG_CATEGORIES: [(&str, &str); 5] = [
    ("logStatusWarning", "calls answered fmi2Warning (e.g. an input clamped to its range)"),
    ("logStatusDiscard", "calls answered fmi2Discard"),
    ("logStatusError", "calls answered fmi2Error: bad arguments, wrong call sequence"),
    ("logStatusFatal", "calls answered fmi2Fatal"),
    ("logCalls", "every FMI function call with its arguments (verbose)"),
];

pub const MODEL_NAME: &str = "MRBrakePedal";
pub const MODEL_DESCRIPTION: &str = "Magnetorheological-damper brake pedal simulator for brake-by-wire cars (Wang et al.): pedal, gears, overrunning clutch, disk MR damper, PWM-driven coil, sensors and the RTZRC controller with its comparison modes";
pub const DEFAULT_START_TIME: f64 = 0.0;
pub const DEFAULT_STOP_TIME: f64 = 10.0;
pub const DEFAULT_STEP_SIZE: f64 = 0.001;

const BPCC_DISPLACEMENT_MM: [f64; 11] = [
    0.0, 10.0, 20.0, 40.0, 60.0, 70.0, 80.0, 90.0, 100.0, 110.0, 120.0,
];
const BPCC_FORCE_N: [f64; 11] = [
    10.0, 20.0, 30.0, 55.0, 90.0, 120.0, 170.0, 235.0, 310.0, 400.0, 500.0,
];
const BPCC_DISPLACEMENT_NAMES: [&str; 11] = [
    "bpcc_displacement_0",
    "bpcc_displacement_1",
    "bpcc_displacement_2",
    "bpcc_displacement_3",
    "bpcc_displacement_4",
    "bpcc_displacement_5",
    "bpcc_displacement_6",
    "bpcc_displacement_7",
    "bpcc_displacement_8",
    "bpcc_displacement_9",
    "bpcc_displacement_10",
];
const BPCC_FORCE_NAMES: [&str; 11] = [
    "bpcc_force_0",
    "bpcc_force_1",
    "bpcc_force_2",
    "bpcc_force_3",
    "bpcc_force_4",
    "bpcc_force_5",
    "bpcc_force_6",
    "bpcc_force_7",
    "bpcc_force_8",
    "bpcc_force_9",
    "bpcc_force_10",
];
const ENABLE_NAMES: [&str; 7] = [
    "enable_spring",
    "enable_friction",
    "enable_viscous",
    "enable_coil_lag",
    "enable_hysteresis",
    "enable_thermal",
    "enable_inertia",
];
const ENABLE_DESCRIPTIONS: [&str; 7] = [
    "switch the torsion return spring on (F = k*s, both directions, Eq. 5-8)",
    "switch the Coulomb friction of bearings and rotary rings on (about 16 N, Fig. 5(a))",
    "switch the viscous torque of the MR fluid on (Eq. 3, second term)",
    "switch the L/R lag of the coil current on (Eq. 9-10); off: I = U*d/R at once",
    "switch the magnetic hysteresis on (falling-current force above rising, no remanence)",
    "switch the coil resistance rise with Joule heating on (copper, first-order thermal mass)",
    "switch the inertia of pedal, gears and rotor on",
];

fn real(
    var: Var,
    name: &'static str,
    causality: Causality,
    variability: Variability,
    unit: &'static str,
    start: Option<f64>,
    range: (f64, f64),
    description: &'static str,
) -> VarInfo {
    let display_unit = match unit {
        "m" => Some("mm"),
        "m/s" => Some("mm/s"),
        "s" => Some("ms"),
        _ => None,
    };
    VarInfo {
        var,
        name,
        causality,
        variability,
        kind: Kind::Real {
            unit,
            display_unit,
            start,
            min: range.0,
            max: range.1,
        },
        description,
        feedthrough: false,
    }
}

fn param(
    var: Var,
    name: &'static str,
    tunable: bool,
    unit: &'static str,
    start: f64,
    range: (f64, f64),
    description: &'static str,
) -> VarInfo {
    let variability = if tunable {
        Variability::Tunable
    } else {
        Variability::Fixed
    };
    real(
        var,
        name,
        Causality::Parameter,
        variability,
        unit,
        Some(start),
        range,
        description,
    )
}

fn output(
    var: Var,
    name: &'static str,
    variability: Variability,
    unit: &'static str,
    range: (f64, f64),
    feedthrough: bool,
    description: &'static str,
) -> VarInfo {
    let mut v = real(
        var,
        name,
        Causality::Output,
        variability,
        unit,
        None,
        range,
        description,
    );
    v.feedthrough = feedthrough;
    v
}

const TUNABLE: bool = true;
const FIXED: bool = false;
const BIG: f64 = 1.0e9;

/// The variables in value-reference order (value reference = position).
pub fn variables() -> Vec<VarInfo> {
    use Variability::{Continuous, Discrete};
    let mut v = vec![
        real(
            Var::PedalDisplacement,
            "pedal_displacement",
            Causality::Input,
            Continuous,
            "m",
            Some(0.0),
            (0.0, 0.120),
            "pedal displacement at the force point (arc length), held from the time it is set; values outside [0, max_displacement] are clamped with a warning",
        ),
        output(
            Var::PedalForce,
            "pedal_force",
            Continuous,
            "N",
            (-BIG, BIG),
            true,
            "pedal force as the force sensor reads it",
        ),
        output(
            Var::CoilCurrent,
            "coil_current",
            Continuous,
            "A",
            (-100.0, 100.0),
            false,
            "MR damper coil current as the current sensor reads it",
        ),
        output(
            Var::PwmDuty,
            "pwm_duty",
            Discrete,
            "1",
            (0.0, 1.0),
            true,
            "PWM duty of the coil driver in force (changes at the control updates)",
        ),
        output(
            Var::ReferenceForce,
            "reference_force",
            Discrete,
            "N",
            (-BIG, BIG),
            true,
            "reference force BPCC(s) of the last control update",
        ),
        output(
            Var::PedalVelocityEstimate,
            "pedal_velocity_estimate",
            Discrete,
            "m/s",
            (-BIG, BIG),
            true,
            "controller's velocity estimate from encoder samples at the last control update",
        ),
        VarInfo {
            var: Var::RtzActive,
            name: "rtz_active",
            causality: Causality::Output,
            variability: Discrete,
            kind: Kind::Boolean { start: None },
            description: "RTZ coefficient xi of Eq. 15 at the last control update (true = 1: pressing or holding)",
            feedthrough: true,
        },
        output(
            Var::BrakeDemand,
            "brake_demand",
            Discrete,
            "1",
            (0.0, 1.0),
            true,
            "brake-by-wire demand from 0 to 1 (pedal displacement mapped by brake_demand_start/full at the control updates)",
        ),
        output(
            Var::TargetCurrent,
            "target_current",
            Discrete,
            "A",
            (0.0, 100.0),
            true,
            "theoretical current I1 = xi*Eq14(F_ref) of the last control update",
        ),
        output(
            Var::PedalVelocity,
            "pedal_velocity",
            Continuous,
            "m/s",
            (-BIG, BIG),
            true,
            "true pedal velocity (backward difference of the input samples)",
        ),
        output(
            Var::TrueCoilCurrent,
            "true_coil_current",
            Continuous,
            "A",
            (-100.0, 100.0),
            false,
            "true coil current (without sensor noise)",
        ),
        output(
            Var::CoilTemperatureRise,
            "coil_temperature_rise",
            Continuous,
            "K",
            (-200.0, 1000.0),
            false,
            "coil temperature above the reference temperature (thermal effect)",
        ),
        VarInfo {
            var: Var::ControllerMode,
            name: "controller_mode",
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            kind: Kind::Enumeration { start: 2 },
            description: "which controller runs: open-loop, rtzrc (the paper's), pid, rtz-only, tracking-only",
            feedthrough: false,
        },
        param(
            Var::PwmPeriod,
            "pwm_period",
            FIXED,
            "s",
            0.020,
            (1.0e-4, 1.0),
            "PWM period = control period (control updates at n*pwm_period exactly)",
        ),
        param(
            Var::TrackingTime,
            "tracking_time",
            TUNABLE,
            "s",
            0.020,
            (1.0e-4, 10.0),
            "current-tracking time tau1 of Eq. 11-12",
        ),
        param(
            Var::RtzDeadband,
            "rtz_deadband",
            TUNABLE,
            "m/s",
            0.0,
            (0.0, 1.0),
            "RTZ dead band on the velocity estimate: xi = 1 while v >= -deadband",
        ),
        param(
            Var::PidKp,
            "pid_kp",
            TUNABLE,
            "1",
            1.0,
            (-1.0e6, 1.0e6),
            "proportional gain of the pid mode (current command per current error)",
        ),
        param(
            Var::PidKi,
            "pid_ki",
            TUNABLE,
            "1/s",
            10.0,
            (-1.0e6, 1.0e6),
            "integral gain of the pid mode",
        ),
        param(
            Var::PidKd,
            "pid_kd",
            TUNABLE,
            "s",
            0.0,
            (-1.0e6, 1.0e6),
            "derivative gain of the pid mode",
        ),
    ];
    for k in 0..11 {
        v.push(param(
            Var::BpccDisplacement(k),
            BPCC_DISPLACEMENT_NAMES[k],
            TUNABLE,
            "m",
            BPCC_DISPLACEMENT_MM[k] * 1.0e-3,
            (-1.0, 1.0),
            "BPCC breakpoint: pedal displacement (strictly increasing over the table)",
        ));
    }
    for k in 0..11 {
        v.push(param(
            Var::BpccForce(k),
            BPCC_FORCE_NAMES[k],
            TUNABLE,
            "N",
            BPCC_FORCE_N[k],
            (-1.0e5, 1.0e5),
            "BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)",
        ));
    }
    v.extend([
        param(
            Var::NominalSupplyVoltage,
            "controller_supply_voltage",
            FIXED,
            "V",
            24.0,
            (1.0e-3, 1.0e4),
            "supply voltage U of the controller's nominal coil model (Eq. 12-13, d = I*R/U)",
        ),
        param(
            Var::NominalResistance,
            "controller_coil_resistance",
            FIXED,
            "Ohm",
            10.0,
            (1.0e-3, 1.0e4),
            "coil resistance R of the controller's nominal coil model",
        ),
        param(
            Var::NominalInductance,
            "controller_coil_inductance",
            FIXED,
            "H",
            0.9,
            (1.0e-6, 1.0e3),
            "coil inductance L of the controller's nominal coil model (tau = L/R)",
        ),
        param(
            Var::EncoderCounts,
            "encoder_counts_per_rev",
            FIXED,
            "1",
            10_000.0,
            (0.0, 1.0e9),
            "encoder counts per pedal-shaft revolution after quadrature; 0 = ideal encoder",
        ),
        param(
            Var::BrakeDemandStart,
            "brake_demand_start",
            FIXED,
            "m",
            0.020,
            (0.0, 1.0),
            "pedal displacement where the brake demand starts (end of the pedal clearance)",
        ),
        param(
            Var::BrakeDemandFull,
            "brake_demand_full",
            FIXED,
            "m",
            0.120,
            (1.0e-6, 1.0),
            "pedal displacement of full brake demand",
        ),
        param(
            Var::PedalArm,
            "pedal_arm",
            FIXED,
            "m",
            0.150,
            (1.0e-3, 10.0),
            "pedal arm r from the shaft to the force point (Eq. 1-2)",
        ),
        param(
            Var::GearRatio,
            "gear_ratio",
            FIXED,
            "1",
            4.0,
            (1.0e-3, 1.0e3),
            "gear ratio i between pedal shaft and damper shaft (Eq. 1-2)",
        ),
        param(
            Var::MaxDisplacement,
            "max_displacement",
            FIXED,
            "m",
            0.120,
            (1.0e-3, 10.0),
            "full stroke of the pedal at the force point",
        ),
        param(
            Var::DamperInnerRadius,
            "damper_inner_radius",
            FIXED,
            "m",
            0.0200,
            (0.0, 10.0),
            "effective inner radius R1 of the MR damper working gap (Eq. 3)",
        ),
        param(
            Var::DamperOuterRadius,
            "damper_outer_radius",
            FIXED,
            "m",
            0.0553,
            (1.0e-6, 10.0),
            "effective outer radius R2 of the MR damper working gap (Eq. 3)",
        ),
        param(
            Var::DamperGap,
            "damper_gap",
            FIXED,
            "m",
            0.0010,
            (1.0e-7, 1.0),
            "working gap thickness h (Eq. 3)",
        ),
        param(
            Var::FluxSaturation,
            "flux_saturation",
            FIXED,
            "T",
            1.6,
            (1.0e-6, 100.0),
            "saturation flux density B_sat of B(I) = B_sat*tanh((a*I + b*I^2)/B_sat)",
        ),
        param(
            Var::FluxLinear,
            "flux_linear",
            FIXED,
            "T/A",
            0.334_717,
            (0.0, 100.0),
            "linear coefficient a of B(I)",
        ),
        param(
            Var::FluxQuadratic,
            "flux_quadratic",
            FIXED,
            "T/A2",
            0.045_129,
            (0.0, 100.0),
            "quadratic coefficient b of B(I)",
        ),
        param(
            Var::FluxEq4Limit,
            "flux_eq4_limit",
            FIXED,
            "T",
            1.0,
            (1.0e-6, 100.0),
            "upper end of Eq. 4's validity: the flux density used in Eq. 4 is clamped here",
        ),
        param(
            Var::PreyieldDisplacement,
            "preyield_displacement",
            FIXED,
            "m",
            0.5e-3,
            (1.0e-9, 1.0),
            "pre-yield displacement s_pre of the Dahl-type pre-yield law of the damper",
        ),
        param(
            Var::SupplyVoltage,
            "supply_voltage",
            FIXED,
            "V",
            24.0,
            (1.0e-3, 1.0e4),
            "supply voltage U of the coil driver (Eq. 9)",
        ),
        param(
            Var::CoilResistance,
            "coil_resistance",
            FIXED,
            "Ohm",
            10.0,
            (1.0e-3, 1.0e4),
            "coil resistance R at the reference temperature (Eq. 9)",
        ),
        param(
            Var::CoilInductance,
            "coil_inductance",
            FIXED,
            "H",
            0.9,
            (1.0e-6, 1.0e3),
            "coil inductance L (tau = L/R = 90 ms by default), parameter of the coil_lag effect",
        ),
    ]);
    for (k, (effect, _, on)) in EFFECT_SWITCHES.iter().enumerate() {
        v.push(VarInfo {
            var: Var::Enable(*effect),
            name: ENABLE_NAMES[k],
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            kind: Kind::Boolean { start: Some(*on) },
            description: ENABLE_DESCRIPTIONS[k],
            feedthrough: false,
        });
    }
    v.extend([
        param(
            Var::SpringStiffness,
            "spring_stiffness",
            TUNABLE,
            "N/m",
            100.0,
            (-1.0e6, 1.0e6),
            "return spring stiffness at the force point (spring effect)",
        ),
        param(
            Var::FrictionForce,
            "friction_force",
            TUNABLE,
            "N",
            15.0,
            (-1.0e4, 1.0e4),
            "sliding friction force at the pedal (friction effect)",
        ),
        param(
            Var::FrictionPresliding,
            "friction_presliding_displacement",
            TUNABLE,
            "m",
            0.2e-3,
            (1.0e-9, 1.0),
            "displacement over which friction builds up after a reversal (friction effect)",
        ),
        param(
            Var::Viscosity,
            "viscosity",
            TUNABLE,
            "Pa.s",
            0.24,
            (-1.0e3, 1.0e3),
            "apparent viscosity eta of the MR fluid (viscous effect)",
        ),
        param(
            Var::HysteresisWeight,
            "hysteresis_weight",
            TUNABLE,
            "1",
            0.06,
            (0.0, 0.999),
            "weight w of the effective current I*(1 - w*z) (hysteresis effect)",
        ),
        param(
            Var::HysteresisRate,
            "hysteresis_rate",
            TUNABLE,
            "1/A",
            8.0,
            (0.0, 1.0e4),
            "rate kappa of the branch change with the current (hysteresis effect)",
        ),
        param(
            Var::TemperatureCoefficient,
            "temperature_coefficient",
            TUNABLE,
            "1/K",
            0.003_93,
            (-1.0, 1.0),
            "relative change of the coil resistance per kelvin (thermal effect)",
        ),
        param(
            Var::ThermalResistance,
            "thermal_resistance",
            TUNABLE,
            "K/W",
            5.0,
            (1.0e-6, 1.0e6),
            "thermal resistance coil to ambient (thermal effect)",
        ),
        param(
            Var::HeatCapacity,
            "heat_capacity",
            TUNABLE,
            "J/K",
            60.0,
            (1.0e-6, 1.0e9),
            "heat capacity of the coil (thermal effect)",
        ),
        param(
            Var::InitialTemperatureRise,
            "initial_temperature_rise",
            FIXED,
            "K",
            0.0,
            (-199.0, 1000.0),
            "coil temperature above the reference at the start (thermal effect)",
        ),
        param(
            Var::PedalMass,
            "pedal_mass",
            TUNABLE,
            "kg",
            0.22,
            (-1.0e3, 1.0e3),
            "pedal arm and shaft as an equivalent mass at the force point (inertia effect)",
        ),
        param(
            Var::RotorMass,
            "rotor_mass",
            TUNABLE,
            "kg",
            0.33,
            (-1.0e3, 1.0e3),
            "rotor and gears as an equivalent mass at the force point while the clutch is engaged (inertia effect)",
        ),
        param(
            Var::ForceNoise,
            "noise_force",
            FIXED,
            "N",
            0.0,
            (0.0, 1.0e4),
            "standard deviation of the force sensor noise of the virtual rig (0 = off)",
        ),
        param(
            Var::CurrentNoise,
            "noise_current",
            FIXED,
            "A",
            0.0,
            (0.0, 100.0),
            "standard deviation of the current sensor noise of the virtual rig (0 = off)",
        ),
        param(
            Var::FrictionFluctuation,
            "noise_friction_fluctuation",
            FIXED,
            "1",
            0.0,
            (0.0, 10.0),
            "relative standard deviation of the friction force around its mean (0 = off)",
        ),
        param(
            Var::FrictionCorrelationTime,
            "noise_friction_correlation_time",
            FIXED,
            "s",
            0.05,
            (1.0e-6, 1.0e3),
            "correlation time of the friction fluctuation",
        ),
        VarInfo {
            var: Var::NoiseSeed,
            name: "noise_seed",
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            kind: Kind::Integer {
                start: 1,
                min: 0,
                max: i32::MAX,
            },
            description: "seed of the virtual rig's random generator",
            feedthrough: false,
        },
        VarInfo {
            var: Var::ParameterFile,
            name: "parameter_file",
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            kind: Kind::String { start: "" },
            description: "path of a parameter file (JSON, format mrpedal-parameters) whose values replace all parameters when set; relative paths are looked up in the FMU's resources folder, then the working directory; empty = none",
            feedthrough: false,
        },
    ]);
    v
}
