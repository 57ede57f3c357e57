//! The bench (`MRBrakeBench`) and the driver (`MRBrakeDriver`) through the
//! exported C functions, against the plain Rust modules they wrap, and the
//! GUID dispatch that lets one binary serve three FMUs.

use crate::common::{Log, callbacks, instantiate_model};
use mrpedal::fmi::MODELS;
use mrpedal::fmi::api::*;
use mrpedal::fmi::models::{bench, driver};
use mrpedal::fmi::types::*;
use mrpedal::scenario;
use mrpedal::vehicle::{MrBrake, Vehicle, VehicleKind};

/// One instance of a model of this library, by its modelIdentifier.
struct Model {
    c: fmi2Component,
    log: Box<Log>,
    names: Vec<&'static str>,
    time: f64,
}

impl Model {
    fn new(identifier: &str) -> Self {
        let (c, log) = instantiate_model(identifier);
        let names = match identifier {
            "MRBrakeBench" => bench::VARIABLES.iter().map(|v| v.name).collect(),
            _ => driver::VARIABLES.iter().map(|v| v.name).collect(),
        };
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2OK
            );
            assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        }
        Self {
            c,
            log,
            names,
            time: 0.0,
        }
    }

    fn vr(&self, name: &str) -> u32 {
        self.names
            .iter()
            .position(|n| *n == name)
            .unwrap_or_else(|| panic!("{name}")) as u32
    }

    fn set_integer(&mut self, name: &str, value: i32) -> i32 {
        unsafe { fmi2SetInteger(self.c, &self.vr(name), 1, &value) }
    }

    fn set_real(&mut self, name: &str, value: f64) -> i32 {
        unsafe { fmi2SetReal(self.c, &self.vr(name), 1, &value) }
    }

    fn set_bool(&mut self, name: &str, value: bool) -> i32 {
        unsafe { fmi2SetBoolean(self.c, &self.vr(name), 1, &(value as i32)) }
    }

    fn boolean(&mut self, name: &str) -> bool {
        let mut v = -1;
        let status = unsafe { fmi2GetBoolean(self.c, &self.vr(name), 1, &mut v) };
        assert_eq!(status, fmi2OK, "{}", self.log.last());
        v == fmi2True
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    fn terminated(&self) -> bool {
        let mut v = -1;
        let status = unsafe { fmi2GetBooleanStatus(self.c, fmi2Terminated, &mut v) };
        assert_eq!(status, fmi2OK, "{}", self.log.last());
        v == fmi2True
    }

    fn real(&mut self, name: &str) -> f64 {
        let mut v = f64::NAN;
        assert_eq!(
            unsafe { fmi2GetReal(self.c, &self.vr(name), 1, &mut v) },
            fmi2OK,
            "{}",
            self.log.last()
        );
        v
    }

    fn ready(self) -> Self {
        assert_eq!(
            unsafe { fmi2ExitInitializationMode(self.c) },
            fmi2OK,
            "{}",
            self.log.last()
        );
        self
    }

    fn step(&mut self, h: f64) -> i32 {
        let status = unsafe { fmi2DoStep(self.c, self.time, h, fmi2True) };
        if status == fmi2OK {
            self.time += h;
        }
        status
    }
}

impl Drop for Model {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

fn demand(k: usize) -> f64 {
    (k as f64 * 0.001 / 0.4).min(1.0)
}

#[test]
fn the_bench_decelerates_as_the_vehicle_does_natively() {
    for (code, kind) in [
        (1, VehicleKind::from_code(1)),
        (2, VehicleKind::from_code(2)),
    ] {
        let mut fmu = Model::new("MRBrakeBench");
        assert_eq!(fmu.set_integer("vehicle", code), fmi2OK);
        assert_eq!(fmu.set_real("initial_speed", 20.0), fmi2OK);
        let mut fmu = fmu.ready();
        let mut native = Vehicle::new(kind.unwrap(), MrBrake::default(), 20.0);
        for k in 0..3000 {
            assert_eq!(fmu.set_real("brake_demand", demand(k)), fmi2OK);
            assert_eq!(fmu.step(0.001), fmi2OK);
            native.advance(demand(k), 0.001);
            for (name, value) in [
                ("vehicle_speed", native.speed),
                ("brake_torque", native.brake_torque),
                ("wheel_speed", native.wheel_speed),
                ("distance", native.distance),
            ] {
                assert_eq!(
                    fmu.real(name).to_bits(),
                    value.to_bits(),
                    "vehicle {code}, {name} at step {k}"
                );
            }
        }
        // Independent of both: the bench's deceleration at full torque (Table 1).
        if code == 1 {
            let v0 = fmu.real("vehicle_speed");
            for _ in 0..1000 {
                fmu.step(0.001);
            }
            let rate = v0 - fmu.real("vehicle_speed");
            assert!((rate - (240.3 + 0.5) / 12.77 * 0.24).abs() < 1e-3, "{rate}");
        }
    }
}

#[test]
fn the_driver_outputs_the_scenario_function_at_every_sample() {
    for (code, seed) in [(driver::EMERGENCY, 1), (driver::NORMAL, 0), (4, 3)] {
        let sc = scenario::by_code(code, seed as u64).unwrap();
        let mut fmu = Model::new("MRBrakeDriver");
        assert_eq!(fmu.set_integer("scenario", code), fmi2OK);
        assert_eq!(fmu.set_integer("seed", seed), fmi2OK);
        let mut fmu = fmu.ready();
        assert_eq!(fmu.real("pedal_displacement"), sc.displacement(0.0));
        let mut t = 0.0;
        let mut peak: f64 = 0.0;
        for k in 0..3000 {
            let h = if k % 7 == 0 { 0.0037 } else { 0.001 };
            assert_eq!(fmu.step(h), fmi2OK);
            t += h;
            let s = fmu.real("pedal_displacement");
            assert_eq!(
                s.to_bits(),
                sc.displacement(t).to_bits(),
                "scenario {code} at {t}"
            );
            peak = peak.max(s);
        }
        assert!(peak > 0.05, "scenario {code} never pressed");
    }
}

#[test]
fn an_unknown_guid_gets_a_null_instance_and_a_message() {
    let log = Box::<Log>::default();
    let cb = callbacks(&log);
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            fmi2CoSimulation,
            c"{not-a-guid}".as_ptr(),
            std::ptr::null(),
            &cb,
            fmi2False,
            fmi2False,
        )
    };
    assert!(c.is_null());
    let message = log.last();
    assert!(message.contains("wrong GUID"), "{message}");
    for model in &MODELS {
        assert!(
            message.contains((model.guid)()),
            "{message} lacks {}",
            model.identifier
        );
    }
    // Each model's GUID is its own.
    let guids: std::collections::BTreeSet<&str> = MODELS.iter().map(|m| (m.guid)()).collect();
    assert_eq!(guids.len(), MODELS.len());
}

#[test]
fn bad_inputs_are_refused_with_a_message() {
    let mut fmu = Model::new("MRBrakeBench");
    assert_eq!(fmu.set_integer("vehicle", 3), fmi2Error);
    assert!(
        fmu.log
            .last()
            .contains("the codes are 1 bench, 2 quarter-car"),
        "{}",
        fmu.log.last()
    );
    unsafe { assert_eq!(fmi2Reset(fmu.c), fmi2OK) };
    let mut fmu2 = Model::new("MRBrakeBench").ready();
    assert_eq!(fmu2.set_real("brake_demand", f64::NAN), fmi2Error);
    assert!(
        fmu2.log.last().contains("not a finite number"),
        "{}",
        fmu2.log.last()
    );
    let mut fmu3 = Model::new("MRBrakeBench").ready();
    assert_eq!(fmu3.step(-0.001), fmi2Error);
    assert!(
        fmu3.log.last().contains("must be finite and > 0"),
        "{}",
        fmu3.log.last()
    );
    let mut fmu4 = Model::new("MRBrakeDriver").ready();
    assert_eq!(fmu4.set_integer("scenario", 6), fmi2Error);
    assert!(
        fmu4.log.last().contains("is fixed after initialization"),
        "{}",
        fmu4.log.last()
    );
    let mut fmu5 = Model::new("MRBrakeDriver").ready();
    assert_eq!(fmu5.set_real("pedal_displacement", 0.01), fmi2Error);
    assert!(
        fmu5.log.last().contains("is an output"),
        "{}",
        fmu5.log.last()
    );
    drop(fmu);
}

#[test]
fn states_restore_and_serialize_for_the_bench_and_the_driver() {
    for identifier in ["MRBrakeBench", "MRBrakeDriver"] {
        let mut fmu = Model::new(identifier).ready();
        let output = fmu.names[if identifier == "MRBrakeBench" { 1 } else { 0 }];
        let run = |fmu: &mut Model, steps: usize| -> f64 {
            for k in 0..steps {
                if identifier == "MRBrakeBench" {
                    fmu.set_real("brake_demand", demand(k));
                }
                assert_eq!(fmu.step(0.001), fmi2OK);
            }
            fmu.real(output)
        };
        run(&mut fmu, 500);
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(fmu.c, &mut state) }, fmi2OK);
        let (t, first) = (fmu.time, run(&mut fmu, 700));
        assert_eq!(unsafe { fmi2SetFMUstate(fmu.c, state) }, fmi2OK);
        fmu.time = t;
        assert_eq!(
            run(&mut fmu, 700).to_bits(),
            first.to_bits(),
            "{identifier}"
        );
        let mut size = 0usize;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(fmu.c, state, &mut size) },
            fmi2OK
        );
        let mut bytes = vec![0u8; size];
        assert_eq!(
            unsafe {
                fmi2SerializeFMUstate(fmu.c, state, bytes.as_mut_ptr() as *mut fmi2Byte, size)
            },
            fmi2OK
        );
        let mut other = Model::new(identifier).ready();
        let mut restored: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            unsafe {
                fmi2DeSerializeFMUstate(
                    other.c,
                    bytes.as_ptr() as *const fmi2Byte,
                    size,
                    &mut restored,
                )
            },
            fmi2OK,
            "{}",
            other.log.last()
        );
        assert_eq!(unsafe { fmi2SetFMUstate(other.c, restored) }, fmi2OK);
        other.time = t;
        assert_eq!(
            run(&mut other, 700).to_bits(),
            first.to_bits(),
            "{identifier} deserialized"
        );
        // A state of one model is refused by another (its GUID hash differs).
        let foreign = if identifier == "MRBrakeBench" {
            "MRBrakeDriver"
        } else {
            "MRBrakeBench"
        };
        let wrong = Model::new(foreign).ready();
        let mut none: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            unsafe {
                fmi2DeSerializeFMUstate(wrong.c, bytes.as_ptr() as *const fmi2Byte, size, &mut none)
            },
            fmi2Error
        );
        assert!(
            wrong.log.last().contains("another GUID"),
            "{}",
            wrong.log.last()
        );
        unsafe { assert_eq!(fmi2FreeFMUstate(fmu.c, &mut state), fmi2OK) };
    }
}

#[test]
fn the_packed_archives_hold_the_generated_texts() {
    let dir = std::path::Path::new(env!("MRPEDAL_FMU_DIR"));
    for model in &MODELS {
        let file = std::fs::File::open(dir.join(format!("{}.fmu", model.identifier))).unwrap();
        let mut zip = zip::ZipArchive::new(file).unwrap();
        let mut xml = String::new();
        std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut xml)
            .unwrap();
        assert_eq!(xml, (model.model_description)(), "{}", model.identifier);
        assert!(
            zip.by_name(&format!("binaries/linux64/{}.so", model.identifier))
                .is_ok()
        );
        assert!(zip.by_name("documentation/index.html").is_ok());
    }
    let file = std::fs::File::open(dir.join("PedalOnBench.ssp")).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    let mut ssd = String::new();
    std::io::Read::read_to_string(&mut zip.by_name("SystemStructure.ssd").unwrap(), &mut ssd)
        .unwrap();
    assert_eq!(ssd, mrpedal::fmi::ssp::system_structure());
    for name in ["MRBrakeDriver", "MRBrakePedal", "MRBrakeBench"] {
        assert!(
            ssd.contains(&format!("source=\"resources/{name}.fmu\"")),
            "{name}"
        );
        assert!(
            zip.by_name(&format!("resources/{name}.fmu")).is_ok(),
            "{name}"
        );
    }
}

/// Full demand from 24 m/s on the flywheel bench in 1 ms steps until
/// standstill; the time then.
fn brake_to_standstill(fmu: &mut Model) -> f64 {
    loop {
        assert_eq!(fmu.set_real("brake_demand", 1.0), fmi2OK);
        assert_eq!(fmu.step(0.001), fmi2OK, "{}", fmu.log.last());
        if fmu.boolean("stopped") {
            return fmu.time;
        }
        assert!(
            !fmu.terminated(),
            "fmi2Terminated before standstill, t = {}",
            fmu.time
        );
        assert!(fmu.time < 20.0, "the bench never stopped");
    }
}

#[test]
fn the_bench_ends_the_run_at_standstill_with_fmi2_terminated() {
    let mut fmu = Model::new("MRBrakeBench").ready();
    let stop = brake_to_standstill(&mut fmu);
    // Independent of the model: Table 1's deceleration (240.3 + 0.5) N m /
    // 12.77 kg m2 x 0.24 m from 24 m/s, after about the 50 ms coil lag.
    let rate = (240.3 + 0.5) / 12.77 * 0.24;
    eprintln!(
        "standstill at {stop} s (24 m/s at {rate:.4} m/s2: {:.3} s + lag)",
        24.0 / rate
    );
    assert!((stop - 24.0 / rate - 0.05).abs() < 0.01, "{stop}");
    // The step that reached standstill answered fmi2OK; from then on the
    // bench wants the run to end, and says so at the next step.
    assert!(fmu.terminated());
    let before = fmu.log.count();
    assert_eq!(fmu.step(0.001), fmi2Discard);
    assert_eq!(fmu.log.count(), before + 1, "the fmi2Discard is logged");
    let (status, category, text) = fmu.log.messages.lock().unwrap().last().cloned().unwrap();
    assert_eq!(
        (status, category.as_str()),
        (fmi2Discard, "logStatusDiscard")
    );
    assert!(
        text.contains("the vehicle has stopped") && text.contains("fmi2Terminated is true"),
        "{text}"
    );
    let mut t = f64::NAN;
    unsafe {
        assert_eq!(
            fmi2GetRealStatus(fmu.c, fmi2LastSuccessfulTime, &mut t),
            fmi2OK
        );
    }
    assert_eq!(
        t, stop,
        "fmi2LastSuccessfulTime is the end of the last step done"
    );
    assert!(fmu.terminated());
    assert_eq!(fmu.real("vehicle_speed"), 0.0);
    unsafe { assert_eq!(fmi2Terminate(fmu.c), fmi2OK, "{}", fmu.log.last()) };
}

#[test]
fn without_end_at_standstill_the_bench_steps_on_at_rest() {
    let mut fmu = Model::new("MRBrakeBench");
    assert_eq!(fmu.set_bool("end_at_standstill", false), fmi2OK);
    let mut fmu = fmu.ready();
    brake_to_standstill(&mut fmu);
    for _ in 0..500 {
        assert_eq!(fmu.step(0.001), fmi2OK, "{}", fmu.log.last());
        assert!(!fmu.terminated());
    }
    assert_eq!(fmu.real("vehicle_speed"), 0.0);
}

#[test]
fn the_driver_never_ends_the_run() {
    // `static` is the shortest scenario (about 2.1 s); after it the
    // displacement holds, and the run goes on to the master's stop time.
    let mut fmu = Model::new("MRBrakeDriver");
    assert_eq!(fmu.set_integer("scenario", 8), fmi2OK);
    let mut fmu = fmu.ready();
    let end = scenario::by_code(8, 0).unwrap().duration();
    while fmu.time < end + 1.0 {
        assert_eq!(fmu.step(0.001), fmi2OK, "{}", fmu.log.last());
        assert!(!fmu.terminated(), "t = {}", fmu.time);
    }
}
