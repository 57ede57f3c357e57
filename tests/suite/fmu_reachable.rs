//! Declared ranges are the accepted ones, and every state an FMU loads is
//! one it could reach: forged states with a recomputed checksum, parameters
//! at the edges of their declared ranges, steps at the edges of the time
//! limits, one clamping policy for every model's input, bounded parameter
//! files, and states saved after any accepted start time (issue 21's
//! findings 1-5 and 7-10).

use std::ffi::CString;
use std::time::{Duration, Instant};

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::common::*;
use mrpedal::fmi::api::*;
use mrpedal::fmi::component::{FmuModel, serialize};
use mrpedal::fmi::host::Machine;
use mrpedal::fmi::models::bench;
use mrpedal::fmi::models::bench::Bench;
use mrpedal::fmi::models::pedal::{Pedal, Snapshot};
use mrpedal::fmi::table_model::Tabled;
use mrpedal::fmi::types::*;

// ------------------------------------------------------------ forged states

/// JSON paths of every float in `value` (keys and array indices).
fn float_paths(value: &Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match value {
        Value::Number(n) if n.is_f64() => out.push(path.clone()),
        Value::Array(items) => {
            for (k, item) in items.iter().enumerate() {
                path.push(k.to_string());
                float_paths(item, path, out);
                path.pop();
            }
        }
        Value::Object(map) => {
            for (key, item) in map {
                path.push(key.clone());
                float_paths(item, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(value: &'a mut Value, path: &[String]) -> &'a mut Value {
    path.iter().fold(value, |v, key| match v {
        Value::Array(items) => &mut items[key.parse::<usize>().unwrap()],
        other => &mut other[key.as_str()],
    })
}

fn encode<S: Serialize>(s: &S) -> Vec<u8> {
    bincode::serde::encode_to_vec(s, bincode::config::standard()).unwrap()
}

/// Each float of `snapshot` in turn set to `bad` (NaN, ±inf), framed as a
/// serialized state of model `M` with a valid checksum.
fn with_each_float_set_to<M: FmuModel>(snapshot: &M::Snapshot, bad: f64) -> Vec<(String, Vec<u8>)>
where
    M::Snapshot: Serialize + DeserializeOwned,
{
    const SENTINEL: f64 = 1.234_567_890_123_456_7e-300;
    let json = serde_json::to_value(snapshot).unwrap();
    let mut paths = Vec::new();
    float_paths(&json, &mut Vec::new(), &mut paths);
    paths
        .into_iter()
        .map(|path| {
            // A sentinel shows where bincode put the field; NaN goes there.
            let mut marked = json.clone();
            *at(&mut marked, &path) = SENTINEL.into();
            let marked: M::Snapshot = serde_json::from_value(marked).unwrap();
            let mut payload = encode(&marked);
            let bytes = SENTINEL.to_le_bytes();
            let k = (payload.windows(8).position(|w| w == bytes)).expect("the sentinel is encoded");
            payload[k..k + 8].copy_from_slice(&bad.to_le_bytes());
            let (forged, _): (M::Snapshot, usize) =
                bincode::serde::decode_from_slice(&payload, bincode::config::standard()).unwrap();
            (path.join("."), serialize::<M>(&forged))
        })
        .collect()
}

fn pedal_snapshot(f: &mut Fmu) -> Snapshot {
    let state = f.get_state();
    let bytes = f.serialize(state);
    bincode::serde::decode_from_slice(&bytes[36..], bincode::config::standard())
        .unwrap()
        .0
}

fn press(f: &mut Fmu, steps: usize) {
    for k in 0..steps {
        assert_eq!(f.set_real("pedal_displacement", 0.001 * k as f64), fmi2OK);
        assert_eq!(f.step(0.001), fmi2OK, "{}", f.log.last());
    }
}

#[test]
fn forged_pedal_states_with_a_non_finite_number_are_refused() {
    let mut f = Fmu::ready();
    press(&mut f, 45);
    let snapshot = pedal_snapshot(&mut f);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let forged = with_each_float_set_to::<Pedal>(&snapshot, bad);
        assert!(forged.len() > 100, "{} floats", forged.len());
        for (field, bytes) in forged {
            let (status, _) = f.deserialize(&bytes);
            assert_eq!(status, fmi2Error, "{field} = {bad} accepted");
            assert!(
                f.log.last().contains("not one this FMU"),
                "{}",
                f.log.last()
            );
        }
    }
    // The honest state still loads.
    let honest = serialize::<Pedal>(&snapshot);
    assert_eq!(f.deserialize(&honest).0, fmi2OK, "{}", f.log.last());
}

#[test]
fn forged_pedal_outputs_outside_their_declared_ranges_are_refused() {
    let mut f = Fmu::ready();
    press(&mut f, 45);
    let snapshot = pedal_snapshot(&mut f);
    let mut json = serde_json::to_value(&snapshot).unwrap();
    json["system"]["measured_force"] = 2.0e9.into();
    let forged: Snapshot = serde_json::from_value(json).unwrap();
    let (status, _) = f.deserialize(&serialize::<Pedal>(&forged));
    assert_eq!(status, fmi2Error, "a force of 2e9 N loaded");
    assert!(f.log.last().contains("pedal_force"), "{}", f.log.last());
}

/// A bench instance through the C API.
struct Model {
    c: fmi2Component,
    log: Box<Log>,
    time: f64,
}

impl Model {
    fn new(identifier: &str, start: f64, stop: Option<f64>) -> Self {
        let (c, log) = instantiate_model(identifier);
        let (defined, stop) = (stop.is_some() as i32, stop.unwrap_or(0.0));
        unsafe {
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, start, defined, stop), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        }
        Self {
            c,
            log,
            time: start,
        }
    }

    fn vr(name: &str) -> u32 {
        bench::VARIABLES
            .iter()
            .position(|v| v.name == name)
            .unwrap() as u32
    }

    fn set_real(&mut self, name: &str, value: f64) -> i32 {
        unsafe { fmi2SetReal(self.c, &Self::vr(name), 1, &value) }
    }

    fn real(&mut self, name: &str) -> f64 {
        let mut v = f64::NAN;
        let status = unsafe { fmi2GetReal(self.c, &Self::vr(name), 1, &mut v) };
        assert_eq!(status, fmi2OK, "{}", self.log.last());
        v
    }

    fn step(&mut self, h: f64) -> i32 {
        let status = unsafe { fmi2DoStep(self.c, self.time, h, fmi2True) };
        if status == fmi2OK {
            self.time += h;
        }
        status
    }

    fn last_successful_time(&mut self) -> f64 {
        let mut t = f64::NAN;
        let status = unsafe { fmi2GetRealStatus(self.c, fmi2LastSuccessfulTime, &mut t) };
        assert_eq!(status, fmi2OK);
        t
    }

    fn state_bytes(&mut self) -> Vec<u8> {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        let mut size = 0usize;
        unsafe {
            assert_eq!(fmi2GetFMUstate(self.c, &mut state), fmi2OK);
            assert_eq!(fmi2SerializedFMUstateSize(self.c, state, &mut size), fmi2OK);
            let mut bytes = vec![0u8; size];
            let out = bytes.as_mut_ptr() as *mut fmi2Byte;
            assert_eq!(fmi2SerializeFMUstate(self.c, state, out, size), fmi2OK);
            bytes
        }
    }

    fn load(&mut self, bytes: &[u8]) -> i32 {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        let data = bytes.as_ptr() as *const fmi2Byte;
        unsafe { fmi2DeSerializeFMUstate(self.c, data, bytes.len(), &mut state) }
    }
}

impl Drop for Model {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

type BenchSnapshot = (Machine, Tabled<Bench>);

fn braking_bench() -> (Model, BenchSnapshot) {
    let mut m = Model::new("MRBrakeBench", 0.0, None);
    for _ in 0..500 {
        assert_eq!(m.set_real("brake_demand", 0.5), fmi2OK);
        assert_eq!(m.step(0.001), fmi2OK, "{}", m.log.last());
    }
    let bytes = m.state_bytes();
    let snapshot = bincode::serde::decode_from_slice(&bytes[36..], bincode::config::standard());
    (m, snapshot.unwrap().0)
}

#[test]
fn forged_bench_states_are_refused_unless_a_braking_run_reaches_them() {
    let (mut m, snapshot) = braking_bench();
    for (field, bytes) in with_each_float_set_to::<Tabled<Bench>>(&snapshot, f64::NAN) {
        assert_eq!(m.load(&bytes), fmi2Error, "{field} = NaN accepted");
    }
    let json = serde_json::to_value(&snapshot).unwrap();
    type Edit = fn(&mut Value);
    let edits: [(&str, Edit); 5] = [
        ("wheel_speed 1e9", |j| {
            j[1]["model"]["vehicle"]["wheel_speed"] = 1e9.into()
        }),
        ("distance 1e308", |j| {
            j[1]["model"]["vehicle"]["distance"] = 1e308.into()
        }),
        ("distance beyond what 24 m/s covers", |j| {
            j[1]["model"]["vehicle"]["distance"] = 1e6.into()
        }),
        ("wheel not turning with the flywheel", |j| {
            j[1]["model"]["vehicle"]["wheel_speed"] = 500.0.into()
        }),
        ("faster than it started", |j| {
            j[1]["model"]["vehicle"]["speed"] = 30.0.into();
            j[1]["model"]["vehicle"]["wheel_speed"] = 125.0.into()
        }),
    ];
    for (what, edit) in edits {
        let mut forged = json.clone();
        edit(&mut forged);
        let forged: BenchSnapshot = serde_json::from_value(forged).unwrap();
        let bytes = serialize::<Tabled<Bench>>(&forged);
        assert_eq!(m.load(&bytes), fmi2Error, "{what} accepted");
        assert!(
            m.log.last().contains("not one this FMU"),
            "{}",
            m.log.last()
        );
    }
    let honest = serialize::<Tabled<Bench>>(&snapshot);
    assert_eq!(m.load(&honest), fmi2OK, "{}", m.log.last());
}

// ------------------------------------------------- parameters at their edges

/// Every output of the pedal, read after each step: finite and in range.
fn press_and_release_answer_true(f: &mut Fmu, what: &str) {
    let outputs: Vec<u32> = (1..=11).filter(|&vr| vr != 6).collect();
    for k in 0..400 {
        let s = 0.1 * (1.0 - (k as f64 / 200.0 - 1.0).abs());
        assert_eq!(f.set_real("pedal_displacement", s), fmi2OK);
        assert_eq!(f.step(0.001), fmi2OK, "{what}, step {k}: {}", f.log.last());
        let mut values = vec![f64::NAN; outputs.len()];
        let status =
            unsafe { fmi2GetReal(f.c, outputs.as_ptr(), outputs.len(), values.as_mut_ptr()) };
        assert_eq!(status, fmi2OK, "{what}, step {k}: {}", f.log.last());
        assert!(values.iter().all(|v| v.is_finite()), "{what}: {values:?}");
    }
}

#[test]
fn the_tiniest_pedal_mass_keeps_the_force_finite() {
    for mass in [5e-324, 1e-300, 1e-160, 1e-12] {
        let mut f = Fmu::instantiate(false);
        assert_eq!(f.set_real("pedal_mass", mass), fmi2OK);
        f.init();
        press_and_release_answer_true(&mut f, &format!("pedal_mass {mass:e}"));
    }
}

#[test]
fn current_noise_anywhere_in_its_range_reads_within_the_current_range() {
    for noise in [30.0, 100.0] {
        let mut f = Fmu::instantiate(false);
        assert_eq!(f.set_real("noise_current", noise), fmi2OK);
        f.init();
        press_and_release_answer_true(&mut f, &format!("noise_current {noise}"));
        assert!(f.get_real("coil_current").abs() <= 100.0);
    }
}

// ------------------------------------------------------------ time limits

fn pedal_from(start: f64, stop: Option<f64>) -> Fmu {
    let mut f = Fmu::instantiate(false);
    let (defined, stop) = (stop.is_some() as i32, stop.unwrap_or(0.0));
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(f.c, 0, 0.0, start, defined, stop),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    f.time = start;
    f
}

fn last_successful_time(c: fmi2Component) -> f64 {
    let mut t = f64::NAN;
    assert_eq!(
        unsafe { fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut t) },
        fmi2OK
    );
    t
}

#[test]
fn time_never_passes_stop_time() {
    // 1 µs past a stopTime of 1000 s is one instant with it: the step ends there.
    let mut f = pedal_from(999.9, Some(1000.0));
    assert_eq!(f.step(0.1 + 1e-6), fmi2OK, "{}", f.log.last());
    assert_eq!(last_successful_time(f.c), 1000.0);
    let mut f = pedal_from(999.9, Some(1000.0));
    assert_eq!(f.step(0.1 + 2e-6), fmi2Error);
    assert!(f.log.last().contains("stopTime"), "{}", f.log.last());
    let mut m = Model::new("MRBrakeBench", 999.9, Some(1000.0));
    assert_eq!(m.step(0.1 + 1e-6), fmi2OK, "{}", m.log.last());
    assert_eq!(m.last_successful_time(), 1000.0);
}

#[test]
fn steps_below_the_time_resolution_are_refused_at_once() {
    for h in [5e-324, 1e-300, 1e-12, 0.9e-9] {
        let mut f = Fmu::ready();
        assert_eq!(f.step(h), fmi2Error, "a first step of {h:e} s accepted");
        assert!(f.log.last().contains("resolution"), "{}", f.log.last());
        let mut m = Model::new("MRBrakeBench", 0.0, None);
        assert_eq!(m.step(h), fmi2Error, "bench: a step of {h:e} s accepted");
    }
    // At 1000 s the resolution is 1 µs.
    assert_eq!(pedal_from(1000.0, None).step(0.9e-6), fmi2Error);
    let mut f = pedal_from(1000.0, None);
    assert_eq!(f.step(1.1e-6), fmi2OK, "{}", f.log.last());
}

#[test]
fn an_input_faster_than_a_pedal_moves_is_refused_with_the_reason() {
    // 0.1 m in 1 µs is 1e5 m/s: refused, not answered with a force of 8.6e6 N.
    let mut f = Fmu::ready();
    assert_eq!(f.step(1e-6), fmi2OK);
    assert_eq!(f.set_real("pedal_displacement", 0.1), fmi2OK);
    assert_eq!(f.step(0.001), fmi2Error);
    let message = f.log.last();
    assert!(
        message.contains("m/s") && message.contains("longer step"),
        "{message}"
    );
    // 0.1 m in 1 ms (100 m/s) is still a press.
    let mut f = Fmu::ready();
    assert_eq!(f.step(0.001), fmi2OK);
    assert_eq!(f.set_real("pedal_displacement", 0.1), fmi2OK);
    assert_eq!(f.step(0.001), fmi2OK, "{}", f.log.last());
}

// ------------------------------------------------------ one clamping policy

/// The messages logged with their status.
fn logged(log: &Log) -> Vec<(i32, String, String)> {
    log.messages.lock().unwrap().clone()
}

#[test]
fn every_models_input_is_clamped_alike_and_logged_with_the_status_answered() {
    let mut f = Fmu::instantiate(true);
    f.init();
    assert_eq!(f.set_real("pedal_displacement", 0.2), fmi2OK);
    assert_eq!(f.get_real("pedal_displacement"), 0.12);
    let mut m = Model::new("MRBrakeBench", 0.0, None);
    assert_eq!(m.set_real("brake_demand", 1.5), fmi2OK, "{}", m.log.last());
    assert_eq!(m.real("brake_demand"), 1.0);
    assert_eq!(m.set_real("brake_demand", -0.5), fmi2OK);
    assert_eq!(m.real("brake_demand"), 0.0);
    for log in [&*f.log, &*m.log] {
        let clamps: Vec<_> = logged(log)
            .into_iter()
            .filter(|(_, _, text)| text.contains("clamped"))
            .collect();
        assert!(!clamps.is_empty());
        for (status, category, text) in clamps {
            assert_eq!(
                status, fmi2OK,
                "{text}: logged with another status than answered"
            );
            assert_eq!(category, "logEvents", "{text}");
        }
    }
    // NaN is no value to clamp.
    assert_eq!(m.set_real("brake_demand", f64::NAN), fmi2Error);
}

// ------------------------------------------- limits in the model description

#[test]
fn the_limits_the_fmus_enforce_are_declared() {
    for model in mrpedal::fmi::MODELS.iter() {
        let xml = (model.model_description)();
        let root = xml.split("<CoSimulation").next().unwrap();
        for limit in ["+-1e9 s", "1e-9 x max(1 s, |t|)", "ends at stopTime"] {
            assert!(root.contains(limit), "{}: no `{limit}`", model.identifier);
        }
    }
    let pedal = mrpedal::fmi::model_description_xml();
    let encoder = pedal
        .split("name=\"encoder_counts_per_rev\"")
        .nth(1)
        .unwrap();
    let description = encoder.split("description=\"").nth(1).unwrap();
    assert!(description.starts_with("encoder") && description.contains("at least 1"));
    assert!(pedal.contains("10^6 control updates"));
    // What is declared is what is enforced.
    let mut f = Fmu::instantiate(false);
    assert_eq!(f.set_real("encoder_counts_per_rev", 0.5), fmi2Error);
    assert_eq!(f.set_real("encoder_counts_per_rev", 1.0), fmi2OK);
    let f = Fmu::instantiate(false);
    let beyond = unsafe { fmi2SetupExperiment(f.c, 0, 0.0, 1.0e9 + 1.0, 0, 0.0) };
    assert_eq!(beyond, fmi2Error);
}

// ---------------------------------------------------------- parameter files

#[test]
fn a_parameter_file_past_the_size_bound_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.json");
    // Valid but for its size: a comment of 2 MB.
    let comment = "x".repeat(2 << 20);
    std::fs::write(
        &path,
        format!(
            r#"{{"format":"mrpedal-parameters","version":2,"comment":"{comment}","parameters":{{}}}}"#
        ),
    )
    .unwrap();
    let name = CString::new(path.to_str().unwrap()).unwrap();
    let f = Fmu::instantiate(false);
    let start = Instant::now();
    let status = unsafe { fmi2SetString(f.c, &vr("parameter_file"), 1, &name.as_ptr()) };
    assert!(
        start.elapsed() < Duration::from_millis(200),
        "{:?}",
        start.elapsed()
    );
    assert_eq!(status, fmi2Error, "a 2 MB parameter file was read");
    let message = f.log.last();
    assert!(
        message.contains("larger than") && message.contains("bytes"),
        "{message}"
    );
}

// ---------------------------------------------------- states after any start

#[test]
fn an_fmu_loads_its_own_states_after_any_start_time_it_accepted() {
    for start in [-1.0, -1.0e9, -0.013, 0.5, 0.0123, 1.0e8] {
        let mut f = pedal_from(start, None);
        let h = if start.abs() >= 1e8 { 2.0 } else { 0.001 };
        for k in 0..60 {
            assert_eq!(f.set_real("pedal_displacement", 0.001 * k as f64), fmi2OK);
            assert_eq!(f.step(h), fmi2OK, "start {start}: {}", f.log.last());
            if k % 7 == 0 {
                let state = f.get_state();
                let bytes = f.serialize(state);
                let (status, _) = f.deserialize(&bytes);
                assert_eq!(status, fmi2OK, "start {start}, step {k}: {}", f.log.last());
            }
        }
        let mut m = Model::new("MRBrakeBench", start, None);
        assert_eq!(m.step(h), fmi2OK);
        let bytes = m.state_bytes();
        assert_eq!(
            m.load(&bytes),
            fmi2OK,
            "bench, start {start}: {}",
            m.log.last()
        );
    }
}
