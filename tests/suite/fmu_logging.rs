//! What the FMU's logger receives besides refusals: the call trace of
//! `logCalls`, each call with its arguments, and the events of
//! `rtzrc-learned-map` (its force-sensor fallbacks) under `logEvents`.

use crate::common::{Fmu, vr};
use mrpedal::fmi::api::*;
use mrpedal::fmi::types::*;

/// Turns logging on for exactly these categories.
fn only(f: &Fmu, categories: &[&std::ffi::CStr]) {
    let names: Vec<_> = categories.iter().map(|c| c.as_ptr()).collect();
    let status = unsafe { fmi2SetDebugLogging(f.c, fmi2True, names.len(), names.as_ptr()) };
    assert_eq!(status, fmi2OK, "{}", f.log.last());
}

/// The messages of `category` so far: (status, text).
fn logged(f: &Fmu, category: &str) -> Vec<(i32, String)> {
    let messages = f.log.messages.lock().unwrap();
    messages
        .iter()
        .filter(|m| m.1 == category)
        .map(|m| (m.0, m.2.clone()))
        .collect()
}

#[test]
fn log_calls_traces_each_call_with_its_arguments() {
    let mut f = Fmu::instantiate(true);
    only(&f, &[c"logCalls"]);
    f.init();
    assert_eq!(f.set_real("pedal_displacement", 0.05), fmi2OK);
    assert_eq!(f.step(0.001), fmi2OK);
    let outputs = [vr("pedal_force"), vr("coil_current")];
    f.get_reals(&outputs);
    assert_eq!(f.set_bool("enable_spring", false), fmi2Error);
    let many: Vec<u32> = (1..=20).collect();
    let mut values = [0.0; 20];
    let mut terminated = 0;
    unsafe {
        fmi2GetReal(f.c, many.as_ptr(), 20, values.as_mut_ptr());
        fmi2GetReal(f.c, std::ptr::null(), 2, values.as_mut_ptr());
        fmi2SetString(f.c, &vr("parameter_file"), 1, &c"p.json".as_ptr());
        fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut terminated);
        fmi2FreeInstance(f.c);
    }
    let (p, force, current) = (vr("pedal_displacement"), outputs[0], outputs[1]);
    let spring = vr("enable_spring");
    let file = vr("parameter_file");
    let expected = [
        "fmi2SetupExperiment(toleranceDefined=false, tolerance=0.0, startTime=0.0, stopTimeDefined=false, stopTime=0.0)".to_string(),
        "fmi2EnterInitializationMode()".into(),
        "fmi2ExitInitializationMode()".into(),
        format!("fmi2SetReal(vr=[{p}], value=[0.05])"),
        "fmi2DoStep(currentCommunicationPoint=0.0, communicationStepSize=0.001)".into(),
        format!("fmi2GetReal(vr=[{force}, {current}])"),
        format!("fmi2SetBoolean(vr=[{spring}], value=[false])"),
        "fmi2GetReal(vr=[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, … 20 in all])".into(),
        "fmi2GetReal(vr=NULL)".into(),
        format!("fmi2SetString(vr=[{file}], value=[\"p.json\"])"),
        "fmi2GetBooleanStatus(s=fmi2Terminated)".into(),
        "fmi2FreeInstance()".into(),
    ];
    let trace = logged(&f, "logCalls");
    let texts: Vec<&str> = trace.iter().map(|(_, t)| t.as_str()).collect();
    assert_eq!(texts, expected);
    assert!(trace.iter().all(|(status, _)| *status == fmi2OK));
}

#[test]
fn without_log_calls_nothing_is_traced() {
    let mut f = Fmu::instantiate(true);
    f.init();
    assert_eq!(f.step(0.001), fmi2OK);
    assert!(logged(&f, "logCalls").is_empty());
}

/// A slow press (30 mm/s) in `rtzrc-learned-map` whose force sensor reads
/// 300 N low from 1.0 s to 1.5 s; the events logged under `logEvents`.
fn press_with_a_sensor_fault(categories: &[&std::ffi::CStr]) -> Vec<(i32, String)> {
    let mut f = Fmu::instantiate(true);
    only(&f, categories);
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
    }
    assert_eq!(f.set_integer("controller_mode", 6), fmi2OK);
    unsafe { assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK) };
    for k in 0..3500 {
        let offset = if (1000..1500).contains(&k) {
            -300.0
        } else {
            0.0
        };
        assert_eq!(f.set_real("sensor_force_offset", offset), fmi2OK);
        assert_eq!(f.set_real("pedal_displacement", k as f64 * 30e-6), fmi2OK);
        assert_eq!(f.step(0.001), fmi2OK, "{}", f.log.last());
    }
    logged(&f, "logEvents")
}

#[test]
fn the_learned_map_s_fallbacks_reach_the_logger() {
    let events = press_with_a_sensor_fault(&[c"logEvents"]);
    eprintln!("{events:#?}");
    assert_eq!(events.len(), 2, "{events:?}");
    let (status, text) = &events[0];
    assert_eq!(*status, fmi2Warning);
    assert!(
        text.starts_with("rtzrc-learned-map, step to t = 1.0")
            && text.contains("implausible; falling back to RTZRC (learned map frozen)"),
        "{text}"
    );
    // 50 plausible settled readings (1 s of 20 ms updates) after the fault.
    let (status, text) = &events[1];
    assert_eq!(*status, fmi2OK);
    assert!(
        text.starts_with("rtzrc-learned-map, step to t = 2.")
            && text.contains("force readings plausible again; learned map back on"),
        "{text}"
    );
}

#[test]
fn events_are_not_formatted_while_log_events_is_off() {
    assert!(press_with_a_sensor_fault(&[c"logStatusError"]).is_empty());
}
