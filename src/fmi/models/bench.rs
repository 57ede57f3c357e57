//! `MRBrakeBench`: the braking side of brake-by-wire as an FMU, the MR
//! brake on the flywheel bench of Table 1 or on the quarter-car
//! (`crate::vehicle`, which knows nothing of FMI), driven by the pedal's
//! brake demand. Here only its variables and how they map onto
//! [`Vehicle`].

use serde::{Deserialize, Serialize};

use crate::fmi::table_model::{
    Kind, Scalar, TableModel, TableVar, documentation, real, table_variables, texts_of,
};
use crate::fmi::variables::{Causality, Variability};
use crate::fmi::xml::Header;
use crate::scenario::BRAKING_INITIAL_SPEED;
use crate::system::MAX_TIME;
use crate::vehicle::{MrBrake, Vehicle, VehicleKind};

pub const HEADER: Header = Header {
    name: "MRBrakeBench",
    title: "MR brake on the flywheel bench or a quarter-car",
    description: "Braking side of brake-by-wire (Wang et al.): MR brake (240.3 N m, 50 ms coil lag) on the flywheel test bench of Table 1 or on a quarter-car with load transfer, driven by the pedal simulator's brake demand. A step is at most 50 s long",
    source: "src/fmi/models/bench.rs",
    default_experiment: (0.0, 8.0, 0.001),
};

/// Work per step is bounded: the quarter-car substeps at 50 µs, so 50 s is 10^6 substeps.
const MAX_STEP: f64 = 50.0;
const MAX_SPEED: f64 = 100.0;

table_variables! {
    Demand => real!(
        "brake_demand",
        Input,
        Continuous,
        "1",
        0.0,
        1.0,
        0.0,
        "brake-by-wire demand from 0 to 1 (the pedal's brake_demand); the MR brake's torque command is demand x 240.3 N m, held from the time it is set, which the brake's coil follows with a 50 ms first-order lag; values outside [0, 1] are clamped to it (fmi2OK, logged once per excursion under logEvents)"
    ),
    VehicleSpeed => real!(
        "vehicle_speed",
        Output,
        Continuous,
        "m/s",
        0.0,
        MAX_SPEED,
        0.0,
        "vehicle speed: flywheel speed x rolling radius on the bench, the car's speed on the quarter-car"
    ),
    BrakeTorque => real!(
        "brake_torque",
        Output,
        Continuous,
        "N.m",
        0.0,
        1.0e4,
        0.0,
        "MR brake torque on the flywheel or wheel"
    ),
    WheelSpeed => real!(
        "wheel_speed",
        Output,
        Continuous,
        "rad/s",
        0.0,
        1.0e4,
        0.0,
        "angular speed of the flywheel set (bench) or of the braked wheel (quarter-car)"
    ),
    Distance => real!(
        "distance",
        Output,
        Continuous,
        "m",
        0.0,
        1.0e12,
        0.0,
        "distance travelled since the start (trapezoidal in each step)"
    ),
    Stopped => TableVar {
        name: "stopped",
        description: "true once the vehicle speed is 0 (the quarter-car counts as stopped below 0.05 m/s)",
        causality: Causality::Output,
        variability: Variability::Discrete,
        kind: Kind::Boolean { start: false },
    },
    Vehicle => TableVar {
        name: "vehicle",
        description: "which vehicle the brake acts on: 1 = flywheel test bench of Table 1 (12.77 kg m2, 0.24 m rolling radius, 0.5 N m bearing drag), 2 = quarter-car (one front wheel of the 1150 kg car, load transfer, Burckhardt tire on dry asphalt); an Integer, since libcosim and Ecos skip Enumerations",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Integer {
            min: 1,
            max: 2,
            start: 1,
            names: Some(vehicle_name),
        },
    },
    InitialSpeed => real!(
        "initial_speed",
        Parameter,
        Fixed,
        "m/s",
        0.0,
        MAX_SPEED,
        BRAKING_INITIAL_SPEED,
        "vehicle speed at the start (24 m/s = 86 km/h: the paper's braking experiments)"
    ),
    EndAtStandstill => TableVar {
        name: "end_at_standstill",
        description: "true: the run ends when the vehicle stops (the next fmi2DoStep answers fmi2Discard with fmi2Terminated true, so masters stop there); false: the bench goes on stepping at rest, for masters that do not handle fmi2Discard (fmpy.ssp)",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Boolean { start: true },
    },
}

fn vehicle_name(code: i32) -> Option<&'static str> {
    VehicleKind::CODES
        .iter()
        .find(|(c, _, _)| *c == code)
        .map(|(_, name, _)| *name)
}

texts_of!(HEADER, VARIABLES);

pub fn documentation_html() -> String {
    let vehicles: String = VehicleKind::CODES
        .iter()
        .map(|(code, name, description)| {
            format!("<tr><td>{code}</td><td>{name}</td><td>{description}</td></tr>\n")
        })
        .collect();
    let about = format!(
        "<h2>How it steps</h2>\n<p>Each step advances <code>crate::vehicle::Vehicle</code> by h with the \
         demand held, exactly as the native <code>mrpedal paper</code> run does after each pedal sample. \
         The outputs depend on the state only, not on the demand at the same instant (no direct \
         feedthrough). Steps up to {MAX_STEP} s.</p>\n<p>At standstill the braking run is over: with \
         <code>end_at_standstill</code> (the default) the step after the one that brought the vehicle \
         to rest answers <code>fmi2Discard</code>, <code>fmi2GetBooleanStatus(fmi2Terminated)</code> is \
         true and <code>fmi2LastSuccessfulTime</code> is the end of the standstill step. Set it false for a \
         master that does not handle <code>fmi2Discard</code> (fmpy.ssp).</p>\n<h2>Vehicles (<code>vehicle</code>)</h2>\n<table>\n\
         <tr><th>value</th><th>name</th><th>what</th></tr>\n{vehicles}</table>\n"
    );
    documentation(&HEADER, &VARIABLES[..], guid(), &about)
}

/// The bench's state: its parameters, the demand and the vehicle in motion.
#[derive(Clone, Serialize, Deserialize)]
pub struct Bench {
    demand: f64,
    vehicle_code: i32,
    initial_speed: f64,
    /// Standstill ends the run (`end_at_standstill`).
    end_at_standstill: bool,
    /// `fmi2SetupExperiment`'s startTime: the distance is travelled since then.
    start_time: f64,
    time: f64,
    vehicle: Vehicle,
}

impl Default for Bench {
    fn default() -> Self {
        let mut bench = Self {
            demand: 0.0,
            vehicle_code: 1,
            initial_speed: BRAKING_INITIAL_SPEED,
            end_at_standstill: true,
            start_time: 0.0,
            time: 0.0,
            vehicle: Vehicle::new(
                VehicleKind::from_code(1).expect("code 1"),
                MrBrake::default(),
                0.0,
            ),
        };
        bench.rebuild();
        bench
    }
}

impl Bench {
    fn kind(&self) -> Option<VehicleKind> {
        VehicleKind::from_code(self.vehicle_code)
    }

    fn stopped(&self) -> bool {
        self.vehicle.speed <= 0.0
    }

    /// The vehicle at rest state for the present parameters (they are fixed: before the run only).
    fn rebuild(&mut self) {
        let kind = self.kind().expect("vehicle code checked against its range");
        self.vehicle = Vehicle::new(kind, MrBrake::default(), self.initial_speed);
    }
}

impl TableModel for Bench {
    fn variables() -> &'static [TableVar] {
        &VARIABLES[..]
    }

    fn guid() -> &'static str {
        guid()
    }

    fn read(&self, vr: usize) -> Scalar {
        let v = &self.vehicle;
        match Vr::of(vr) {
            Vr::Demand => Scalar::Real(self.demand),
            Vr::VehicleSpeed => Scalar::Real(v.speed),
            Vr::BrakeTorque => Scalar::Real(v.brake_torque),
            Vr::WheelSpeed => Scalar::Real(v.wheel_speed),
            Vr::Distance => Scalar::Real(v.distance),
            Vr::Stopped => Scalar::Boolean(self.stopped()),
            Vr::Vehicle => Scalar::Integer(self.vehicle_code),
            Vr::InitialSpeed => Scalar::Real(self.initial_speed),
            Vr::EndAtStandstill => Scalar::Boolean(self.end_at_standstill),
        }
    }

    fn write(&mut self, vr: usize, value: Scalar) {
        match (Vr::of(vr), value) {
            (Vr::Demand, Scalar::Real(x)) => self.demand = x,
            (Vr::Vehicle, Scalar::Integer(code)) => {
                self.vehicle_code = code;
                self.rebuild();
            }
            (Vr::EndAtStandstill, Scalar::Boolean(on)) => self.end_at_standstill = on,
            (Vr::InitialSpeed, Scalar::Real(x)) => {
                self.initial_speed = x;
                self.rebuild();
            }
            _ => unreachable!("the table checks causality and type"),
        }
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn set_time(&mut self, t: f64) {
        self.start_time = t;
        self.time = t;
    }

    fn max_step(&self) -> f64 {
        MAX_STEP
    }

    fn step(&mut self, h: f64) {
        self.vehicle.advance(self.demand, h);
        self.time += h;
    }

    /// A braking run is over at standstill: masters stop stepping then.
    fn ended(&self) -> Option<&'static str> {
        (self.end_at_standstill && self.stopped()).then_some("the vehicle has stopped")
    }

    /// A state a braking run reaches: the vehicle of its parameters, never
    /// faster than it started, its wheel turning with it (the flywheel
    /// exactly, the braked wheel at most as fast as it rolls), and no
    /// farther than the initial speed covers since the start.
    fn check(&self) -> Result<(), String> {
        let v = &self.vehicle;
        if self.kind() != Some(v.kind) || v.brake != MrBrake::default() {
            return Err("the vehicle is not the one its parameters name".into());
        }
        let rolling = match v.kind {
            VehicleKind::Bench(b) => {
                (v.wheel_speed * b.rolling_radius - v.speed).abs() <= 1e-9 * self.initial_speed
            }
            VehicleKind::QuarterCar(q) => {
                v.wheel_speed * q.rolling_radius <= self.initial_speed * (1.0 + 1e-6)
            }
        };
        let elapsed = self.time - self.start_time;
        let times = self.time.abs() <= MAX_TIME && self.start_time.abs() <= MAX_TIME;
        let physical = v.speed >= 0.0
            && v.speed <= self.initial_speed
            && v.wheel_speed >= 0.0
            && (0.0..=v.brake.max_torque).contains(&v.brake_torque)
            && elapsed >= 0.0
            && v.distance >= 0.0
            && v.distance <= self.initial_speed * elapsed * (1.0 + 1e-9) + 1e-9;
        if !times {
            Err("its times are not representable".into())
        } else if !(rolling && physical) {
            Err("the vehicle's speeds, torque or distance are not a braking run's from its initial speed".into())
        } else {
            Ok(())
        }
    }
}
