//! The FMU's exported C functions called directly (linked from the rlib).

use crate::common::*;
use mrpedal::controller::ControllerMode;
use mrpedal::fmi::api::*;
use mrpedal::fmi::types::*;
use mrpedal::params::{SystemParams, parameter_file_json};
use mrpedal::scenario;
use mrpedal::sim::{self, RunOptions};

fn mode_value(mode: ControllerMode) -> i32 {
    mode.code()
}

/// Runs `scenario` through the C API at step `h`, returning outputs at each sample.
fn run_fmu(name: &str, mode: ControllerMode, h: f64) -> Vec<(f64, Vec<f64>, bool)> {
    let sc = scenario::by_name(name, 0).unwrap();
    let mut f = Fmu::instantiate(false);
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
    }
    assert_eq!(f.set_integer("controller_mode", mode_value(mode)), fmi2OK);
    unsafe { assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK) };
    let vrs = output_vrs();
    let steps = (sc.duration() / h).round() as usize;
    let mut out = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        let t = k as f64 * h;
        assert_eq!(f.set_real("pedal_displacement", sc.displacement(t)), fmi2OK);
        out.push((t, f.get_reals(&vrs), f.get_bool("rtz_active")));
        if k < steps {
            assert_eq!(
                unsafe { fmi2DoStep(f.c, t, h, fmi2True) },
                fmi2OK,
                "{}",
                f.log.last()
            );
        }
    }
    out
}

#[test]
fn one_millisecond_steps_agree_bit_for_bit_with_the_native_run() {
    for (name, mode) in [
        ("ramp-medium", ControllerMode::Rtzrc),
        ("ramp-high", ControllerMode::Pid),
        ("intermittent", ControllerMode::OpenLoop),
        ("emergency", ControllerMode::Rtzrc),
        ("stepped", ControllerMode::TrackingOnly),
    ] {
        let mut params = SystemParams::default();
        params.controller.mode = mode;
        let sc = scenario::by_name(name, 0).unwrap();
        let native = sim::run(&sc, &RunOptions::new(params)).unwrap();
        let fmu = run_fmu(name, mode, 0.001);
        assert_eq!(native.samples.len(), fmu.len(), "{name}");
        for (s, (t, v, rtz)) in native.samples.iter().zip(&fmu) {
            let o = &s.outputs;
            let expected = [
                o.pedal_force,
                o.coil_current,
                o.pwm_duty,
                o.reference_force,
                o.pedal_velocity_estimate,
                o.brake_demand,
            ];
            for (k, (a, b)) in expected.iter().zip(v).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{name} {mode}: {} at t = {t}: native {a}, FMU {b}",
                    OUTPUTS[k]
                );
            }
            assert_eq!(o.rtz_active, *rtz);
        }
    }
}

/// Largest |difference| of each output between stepping at `h` and at 1 ms, at the common times.
fn max_difference(name: &str, h_ms: usize) -> Vec<f64> {
    let fine = run_fmu(name, ControllerMode::Rtzrc, 0.001);
    let coarse = run_fmu(name, ControllerMode::Rtzrc, h_ms as f64 * 1e-3);
    let mut worst = vec![0.0f64; OUTPUTS.len()];
    for (k, (t, v, _)) in coarse.iter().enumerate() {
        let (tf, vf, _) = &fine[k * h_ms];
        assert!((t - tf).abs() < 1e-9);
        for j in 0..OUTPUTS.len() {
            worst[j] = worst[j].max((v[j] - vf[j]).abs());
        }
    }
    worst
}

#[test]
fn steps_that_are_not_multiples_of_the_control_period_agree_with_1ms() {
    // Measured (ramp-medium, RTZRC, 7 ms vs 1 ms, at the common instants):
    // pedal force 3.22 N, coil current 0.0057 A, duty 0.0123, reference force 3.56 N,
    // velocity estimate 0.019 m/s, brake demand 0.0038. Limits: about 1.5 x that.
    // The difference comes from the input being sampled every 7 ms instead of every
    // 1 ms (the controller sees an older displacement at its updates); the control
    // updates themselves fall on the 20 ms grid for any step.
    let worst = max_difference("ramp-medium", 7);
    eprintln!("7 ms vs 1 ms, max |diff| of {OUTPUTS:?}: {worst:?}");
    let limits = [5.0, 0.009, 0.02, 5.5, 0.03, 0.006];
    for j in 0..OUTPUTS.len() {
        assert!(
            worst[j] <= limits[j],
            "{}: {} > {}",
            OUTPUTS[j],
            worst[j],
            limits[j]
        );
    }
    // A step of 20 ms gives the controller the same samples as 1 ms stepping on
    // the grid; only the plant sees a coarser input. Measured: force 0.40 N,
    // current 4e-14 A, controller outputs identical.
    let worst = max_difference("ramp-medium", 20);
    eprintln!("20 ms vs 1 ms: {worst:?}");
    assert!(
        worst[0] < 0.6 && worst[1] < 1e-9 && worst[3] == 0.0,
        "{worst:?}"
    );
}

#[test]
fn the_state_machine_refuses_calls_out_of_sequence_and_logs_them() {
    let mut f = Fmu::instantiate(false);
    // DoStep before initialization.
    assert_eq!(f.step(0.001), fmi2Error);
    assert!(f.log.last().contains("not allowed"), "{}", f.log.last());
    // In the error state only reading, FMU states and recovery calls work.
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2Error);
        assert_eq!(fmi2SetReal(f.c, &vr("pid_kp"), 1, &2.0), fmi2Error);
        assert_eq!(
            fmi2SetReal(f.c, std::ptr::null(), 0, std::ptr::null()),
            fmi2Error
        );
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(f.c, &mut state), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(f.c, &mut state), fmi2OK);
        assert_eq!(fmi2Reset(f.c), fmi2OK);
    }
    f.init();
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2Error);
        assert_eq!(fmi2Reset(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
        assert_eq!(fmi2Reset(f.c), fmi2OK);
    }
    f.init();
    assert_eq!(f.step(0.001), fmi2OK);
    unsafe {
        assert_eq!(fmi2Terminate(f.c), fmi2OK);
        assert_eq!(fmi2DoStep(f.c, 0.001, 0.001, fmi2True), fmi2Error);
        let mut v = 0.0;
        // Reading stays allowed in the error and terminated states.
        assert_eq!(fmi2GetReal(f.c, &vr("pedal_force"), 1, &mut v), fmi2OK);
    }
    let errors = f
        .log
        .messages
        .lock()
        .unwrap()
        .iter()
        .filter(|m| m.0 == fmi2Error)
        .count();
    // Every refused call above, each logged once.
    assert_eq!(errors, 7);
}

#[test]
fn bad_arguments_are_refused_with_a_message() {
    let mut f = Fmu::ready();
    let mut value = 0.0;
    type Call = Box<dyn Fn(&mut Fmu) -> i32>;
    let cases: Vec<(&str, Call)> = vec![
        (
            "unknown value reference",
            Box::new(|f| unsafe { fmi2GetReal(f.c, &100_000, 1, &mut 0.0) }),
        ),
        (
            "is of type",
            Box::new(|f| unsafe { fmi2GetReal(f.c, &vr("rtz_active"), 1, &mut 0.0) }),
        ),
        (
            "is of type",
            Box::new(|f| unsafe { fmi2SetInteger(f.c, &vr("pid_kp"), 1, &3) }),
        ),
        (
            "not a finite number",
            Box::new(|f| f.set_real("pedal_displacement", f64::NAN)),
        ),
        (
            "not a finite number",
            Box::new(|f| f.set_real("pid_kp", f64::INFINITY)),
        ),
        ("outside its range", Box::new(|f| f.set_real("pid_kp", 1e9))),
        (
            "is fixed after initialization; set it before fmi2ExitInitializationMode",
            Box::new(|f| f.set_integer("controller_mode", 3)),
        ),
        ("must be finite and > 0", Box::new(|f| f.step(0.0))),
        ("must be finite and > 0", Box::new(|f| f.step(-0.001))),
        ("must be finite and > 0", Box::new(|f| f.step(f64::NAN))),
        (
            "does not match",
            Box::new(|f| unsafe { fmi2DoStep(f.c, 0.5, 0.001, fmi2True) }),
        ),
        (
            "is NULL",
            Box::new(|f| unsafe { fmi2GetReal(f.c, std::ptr::null(), 2, &mut 0.0) }),
        ),
        (
            "is NULL",
            Box::new(|f| unsafe { fmi2SetReal(f.c, &vr("pid_kp"), 1, std::ptr::null()) }),
        ),
        (
            "output and cannot be set",
            Box::new(|f| f.set_real("pedal_force", 1.0)),
        ),
        (
            "is fixed after initialization; set it before fmi2ExitInitializationMode",
            Box::new(|f| f.set_real("pwm_period", 0.01)),
        ),
        (
            "is fixed after initialization; set it before fmi2ExitInitializationMode",
            Box::new(|f| f.set_bool("enable_spring", false)),
        ),
        (
            "Model Exchange",
            Box::new(|f| unsafe { fmi2SetTime(f.c, 0.0) }),
        ),
        (
            "Model Exchange",
            Box::new(|f| unsafe { fmi2GetDerivatives(f.c, std::ptr::null_mut(), 0) }),
        ),
        (
            "unknown log category",
            Box::new(|f| unsafe {
                let names = [c"logNonsense".as_ptr()];
                fmi2SetDebugLogging(f.c, fmi2True, 1, names.as_ptr())
            }),
        ),
        (
            "not created by this instance",
            Box::new(|f| unsafe { fmi2SetFMUstate(f.c, 0x1234 as fmi2FMUstate) }),
        ),
        (
            "not supported",
            Box::new(|f| unsafe { fmi2SetRealInputDerivatives(f.c, &0, 1, &1, &1.0) }),
        ),
    ];
    for (expected, call) in cases {
        let before = f.log.count();
        assert_eq!(call(&mut f), fmi2Error, "{expected}");
        assert_eq!(f.log.count(), before + 1, "{expected}: not logged");
        assert!(
            f.log.last().contains(expected),
            "{expected}: {}",
            f.log.last()
        );
        // Recover and continue.
        unsafe { assert_eq!(fmi2Reset(f.c), fmi2OK) };
        f.init();
    }
    // Zero-length calls with null arrays are fine.
    unsafe {
        assert_eq!(
            fmi2GetReal(f.c, std::ptr::null(), 0, std::ptr::null_mut()),
            fmi2OK
        );
        assert_eq!(fmi2GetReal(f.c, &vr("pid_kp"), 1, &mut value), fmi2OK);
    }
    assert_eq!(value, 1.0);
    // Before initialization a fixed parameter is checked against its range.
    let mut g = Fmu::instantiate(false);
    assert_eq!(g.set_integer("controller_mode", 9), fmi2Error);
    assert!(g.log.last().contains("not a controller mode"));
    // A displacement outside the stroke is clamped, with fmi2OK and a logged warning.
    assert_eq!(f.set_real("pedal_displacement", 0.2), fmi2OK);
    assert_eq!(f.get_real("pedal_displacement"), 0.120);
}

#[test]
fn an_excursion_past_the_stroke_logs_one_message_and_stops_no_master() {
    let mut f = Fmu::instantiate(true);
    f.init();
    // Logged with the status the call answers (fmi2OK), under logEvents.
    let warnings = |f: &Fmu| {
        f.log
            .messages
            .lock()
            .unwrap()
            .iter()
            .filter(|m| m.0 == fmi2OK && m.1 == "logEvents" && m.2.contains("clamped"))
            .count()
    };
    for k in 0..20 {
        assert_eq!(
            f.set_real("pedal_displacement", 0.121 + 1e-4 * k as f64),
            fmi2OK
        );
        assert_eq!(f.step(0.001), fmi2OK);
    }
    assert_eq!(warnings(&f), 1, "{}", f.log.last());
    assert!(f.log.last().contains("clamped"), "{}", f.log.last());
    // Back on the stroke, then out again: a second excursion, a second warning.
    assert_eq!(f.set_real("pedal_displacement", 0.1), fmi2OK);
    assert_eq!(f.step(0.001), fmi2OK);
    assert_eq!(f.set_real("pedal_displacement", -0.01), fmi2OK);
    assert_eq!(warnings(&f), 2);
}

#[test]
fn instantiation_checks_guid_type_and_pointers() {
    let log = Log::default();
    let cb = callbacks(&log);
    unsafe {
        let c = fmi2Instantiate(
            c"x".as_ptr(),
            fmi2CoSimulation,
            c"{not-the-guid}".as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(log.last().contains("wrong GUID"), "{}", log.last());
        let c = fmi2Instantiate(
            c"x".as_ptr(),
            fmi2ModelExchange,
            guid().as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(log.last().contains("Co-Simulation"), "{}", log.last());
        let c = fmi2Instantiate(
            std::ptr::null(),
            fmi2CoSimulation,
            guid().as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(log.last().contains("instanceName"));
        let c = fmi2Instantiate(
            c"x".as_ptr(),
            fmi2CoSimulation,
            guid().as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null());
        assert_eq!(log.count(), 3);
        // Null or freed components are refused, not dereferenced.
        assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 0.001, 1), fmi2Error);
        let f = Fmu::ready();
        let dangling = f.c;
        drop(f);
        assert_eq!(fmi2DoStep(dangling, 0.0, 0.001, 1), fmi2Error);
        fmi2FreeInstance(dangling);
        fmi2FreeInstance(std::ptr::null_mut());
    }
}

/// Steps `n` times at 1 ms along a ramp from the FMU's time, returning the outputs.
fn drive(f: &mut Fmu, n: usize) -> Vec<Vec<f64>> {
    let vrs = output_vrs();
    let mut out = Vec::new();
    for _ in 0..n {
        let t = f.time;
        assert_eq!(
            f.set_real("pedal_displacement", (0.05 * t).min(0.12)),
            fmi2OK
        );
        out.push(f.get_reals(&vrs));
        assert_eq!(f.step(0.001), fmi2OK);
    }
    out
}

fn bits(v: &[Vec<f64>]) -> Vec<Vec<u64>> {
    v.iter()
        .map(|r| r.iter().map(|x| x.to_bits()).collect())
        .collect()
}

#[test]
fn saved_states_restore_bit_identically_and_serialize() {
    let mut f = Fmu::ready();
    drive(&mut f, 437);
    let t = f.time;
    let state = f.get_state();
    let first = drive(&mut f, 900);
    f.set_state(state, t);
    let again = drive(&mut f, 900);
    assert_eq!(bits(&first), bits(&again));

    // Serialized into bytes, deserialized into another instance.
    let bytes = f.serialize(state);
    let mut g = Fmu::ready();
    let (status, restored) = g.deserialize(&bytes);
    assert_eq!(status, fmi2OK, "{}", g.log.last());
    g.set_state(restored, t);
    assert_eq!(bits(&first), bits(&drive(&mut g, 900)));

    // Reusing a state handle updates it in place.
    let mut same = state;
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut same) }, fmi2OK);
    assert_eq!(same, state);
    let mut s = state;
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, fmi2OK);
    assert!(s.is_null());
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, state) }, fmi2Error);
}

#[test]
fn serialized_states_reject_foreign_bytes() {
    let mut f = Fmu::ready();
    drive(&mut f, 50);
    let state = f.get_state();
    let bytes = f.serialize(state);
    let mut corrupted = bytes.clone();
    let last = corrupted.len() - 1;
    corrupted[last] ^= 0x40;
    let mut wrong_version = bytes.clone();
    wrong_version[8] = 99;
    let mut wrong_guid = bytes.clone();
    wrong_guid[14] ^= 1;
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("truncated", bytes[..bytes.len() - 3].to_vec()),
        ("longer", [bytes.clone(), vec![0]].concat()),
        ("corrupted", corrupted),
        ("version", wrong_version),
        ("guid", wrong_guid),
        ("empty", vec![]),
        ("text", b"{\"format\": \"mrpedal-parameters\"}".to_vec()),
        (
            "random",
            (0..300u32).map(|k| (k * 7919 % 251) as u8).collect(),
        ),
    ];
    for (what, data) in cases {
        let mut g = Fmu::ready();
        let (status, _) = g.deserialize(&data);
        assert_eq!(status, fmi2Error, "{what}");
        assert!(
            g.log.last().contains("serialized state"),
            "{what}: {}",
            g.log.last()
        );
    }
    // A buffer that is too small is refused.
    let mut small = vec![0u8; 10];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(f.c, state, small.as_mut_ptr() as *mut i8, 10) },
        fmi2Error
    );
}

#[test]
fn reset_gives_a_fresh_run() {
    let mut f = Fmu::ready();
    let fresh = drive(&mut f, 600);
    assert_eq!(f.set_real("pid_kp", 3.0), fmi2OK);
    drive(&mut f, 100);
    unsafe { assert_eq!(fmi2Reset(f.c), fmi2OK) };
    // Nothing is readable before initialization (FMI 2.0 state table).
    let mut kp = 0.0;
    assert_eq!(
        unsafe { fmi2GetReal(f.c, &vr("pid_kp"), 1, &mut kp) },
        fmi2Error
    );
    unsafe { assert_eq!(fmi2Reset(f.c), fmi2OK) };
    f.init();
    assert_eq!(f.get_real("pid_kp"), 1.0);
    assert_eq!(bits(&fresh), bits(&drive(&mut f, 600)));
}

#[test]
fn instances_are_independent_side_by_side_and_in_threads() {
    let mut reference = Fmu::ready();
    let expected = bits(&drive(&mut reference, 800));
    let mut a = Fmu::ready();
    let mut b = Fmu::ready();
    assert_eq!(b.set_real("friction_force", 30.0), fmi2OK);
    let mut ra = Vec::new();
    for _ in 0..8 {
        ra.extend(drive(&mut a, 100));
        drive(&mut b, 100);
    }
    assert_eq!(bits(&ra), expected);

    let threads: Vec<_> = (0..4)
        .map(|k| {
            std::thread::spawn(move || {
                let mut f = Fmu::ready();
                if k % 2 == 1 {
                    assert_eq!(f.set_real("spring_stiffness", 300.0), fmi2OK);
                }
                bits(&drive(&mut f, 800))
            })
        })
        .collect();
    let results: Vec<_> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    assert_eq!(results[0], expected);
    assert_eq!(results[2], expected);
    assert_eq!(results[1], results[3]);
    assert_ne!(results[1], expected);
}

#[test]
fn tunable_parameters_change_mid_run_fixed_ones_do_not() {
    let mut f = Fmu::ready();
    drive(&mut f, 1000);
    assert_eq!(f.set_real("friction_force", 40.0), fmi2OK);
    assert_eq!(f.set_real("bpcc_force_10", 600.0), fmi2OK);
    let out = drive(&mut f, 400);
    assert_eq!(f.get_real("friction_force"), 40.0);
    let mut g = Fmu::ready();
    let base = drive(&mut g, 1400);
    assert!((out[399][0] - base[1399][0]).abs() > 10.0);
    // A breakpoint that breaks monotonicity is refused and nothing changes.
    assert_eq!(f.set_real("bpcc_displacement_3", 0.005), fmi2Error);
    assert!(f.log.last().contains("bpcc"), "{}", f.log.last());
}

#[test]
fn a_parameter_file_loads_into_the_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = SystemParams::default();
    p.plant.friction.force = 12.5;
    p.controller.pid.kp = 2.0;
    let path = dir.path().join("calibrated.json");
    std::fs::write(&path, parameter_file_json(p, Some("test".into()))).unwrap();
    let mut f = Fmu::instantiate(false);
    let name = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    let value = name.as_ptr();
    unsafe {
        assert_eq!(
            fmi2SetString(f.c, &vr("parameter_file"), 1, &value),
            fmi2OK,
            "{}",
            f.log.last()
        );
    }
    f.init();
    assert_eq!(f.get_real("friction_force"), 12.5);
    assert_eq!(f.get_real("pid_kp"), 2.0);
    let mut out: fmi2String = std::ptr::null();
    unsafe {
        assert_eq!(
            fmi2GetString(f.c, &vr("parameter_file"), 1, &mut out),
            fmi2OK
        );
        assert_eq!(std::ffi::CStr::from_ptr(out), name.as_c_str());
    }
    let g = Fmu::instantiate(false);
    let missing = c"no/such/file.json".as_ptr();
    assert_eq!(
        unsafe { fmi2SetString(g.c, &vr("parameter_file"), 1, &missing) },
        fmi2Error
    );
    assert!(g.log.last().contains("not found"));
}

/// Sets `parameter_file` to `path` and answers the status.
fn set_parameter_file(f: &Fmu, path: &std::path::Path) -> fmi2Status {
    let name = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    let value = name.as_ptr();
    unsafe { fmi2SetString(f.c, &vr("parameter_file"), 1, &value) }
}

#[test]
fn explicit_start_values_win_over_the_parameter_file_in_either_order() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = SystemParams::default();
    p.plant.friction.force = 6.639;
    p.controller.pid.kp = 2.0;
    let path = dir.path().join("cal.json");
    std::fs::write(&path, parameter_file_json(p, None)).unwrap();
    for file_first in [true, false] {
        let mut f = Fmu::instantiate(false);
        if file_first {
            assert_eq!(set_parameter_file(&f, &path), fmi2OK, "{}", f.log.last());
        }
        assert_eq!(f.set_real("friction_force", 20.0), fmi2OK);
        if !file_first {
            assert_eq!(set_parameter_file(&f, &path), fmi2OK, "{}", f.log.last());
        }
        f.init();
        assert_eq!(
            f.get_real("friction_force"),
            20.0,
            "file first: {file_first}"
        );
        // What was not set explicitly comes from the file.
        assert_eq!(f.get_real("pid_kp"), 2.0, "file first: {file_first}");
    }
}

#[test]
fn logging_honours_logging_on_and_categories() {
    let mut quiet = Fmu::ready();
    assert_eq!(quiet.set_real("pedal_displacement", -1.0), fmi2OK);
    assert_eq!(quiet.log.count(), 0);
    let mut f = Fmu::instantiate(true);
    f.init();
    let before = f.log.count();
    assert_eq!(f.set_real("pedal_displacement", -1.0), fmi2OK);
    assert_eq!(f.log.count(), before + 1);
    // Back on the stroke: the next excursion is a new one.
    assert_eq!(f.set_real("pedal_displacement", 0.0), fmi2OK);
    unsafe {
        let names = [c"logStatusError".as_ptr()];
        assert_eq!(
            fmi2SetDebugLogging(f.c, fmi2True, 1, names.as_ptr()),
            fmi2OK
        );
    }
    let before = f.log.count();
    assert_eq!(f.set_real("pedal_displacement", -1.0), fmi2OK);
    assert_eq!(f.log.count(), before);
    unsafe {
        assert_eq!(
            fmi2SetDebugLogging(f.c, fmi2True, 0, std::ptr::null()),
            fmi2OK
        );
    }
    let before = f.log.count();
    f.step(0.001);
    // logCalls on: the call itself is traced.
    assert!(f.log.count() > before);
}

#[test]
fn status_queries() {
    let mut f = Fmu::ready();
    f.step(0.001);
    let mut t = 0.0;
    let mut b = 1;
    unsafe {
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut t),
            fmi2OK
        );
        assert_eq!(fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut b), fmi2OK);
        let mut i = 0;
        assert_eq!(
            fmi2GetIntegerStatus(f.c, fmi2DoStepStatus, &mut i),
            fmi2Discard
        );
    }
    assert_eq!(t, 0.001);
    assert_eq!(b, 0);
    assert_eq!(f.step(0.001), fmi2OK, "Discard does not stop the run");
    let version = unsafe { std::ffi::CStr::from_ptr(fmi2GetVersion()) };
    assert_eq!(version.to_str().unwrap(), "2.0");
    let platform = unsafe { std::ffi::CStr::from_ptr(fmi2GetTypesPlatform()) };
    assert_eq!(platform.to_str().unwrap(), "default");
}
