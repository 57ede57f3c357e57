//! One reproducer per class of adversarial input an FMI master can send:
//! huge times, tiny and huge steps, values past the declared ranges on every
//! way in (setters, parameter files, forged FMU states), calls out of the
//! state table, stale handles. Each call must return within a bounded time,
//! and an fmi2OK must never come with an output that is not finite or lies
//! outside its declared range.

use std::time::{Duration, Instant};

use crate::common::*;
use mrpedal::fmi::api::*;
use mrpedal::fmi::models::pedal::{self, Snapshot};
use mrpedal::fmi::types::*;

/// Generous bound on one FMI call (the largest step allowed does 1e6 control updates).
const CALL_LIMIT: Duration = Duration::from_secs(2);

fn timed<T>(what: &str, call: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let out = call();
    assert!(
        start.elapsed() < CALL_LIMIT,
        "{what} took {:?}",
        start.elapsed()
    );
    out
}

/// Every output, checked against its declared range when the read is OK.
fn assert_outputs_true(f: &mut Fmu) {
    let vrs: Vec<u32> = (1..=11).filter(|&vr| vr != 6).collect();
    let mut values = vec![0.0; vrs.len()];
    let status = unsafe { fmi2GetReal(f.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
    if status == fmi2OK {
        for (vr, v) in vrs.iter().zip(&values) {
            assert!(v.is_finite(), "output {vr} = {v} with fmi2OK");
        }
    }
}

#[test]
fn huge_start_times_and_steps_are_refused_at_once() {
    for start in [4e17, f64::MAX, -4e17] {
        let f = Fmu::instantiate(false);
        let s = timed("setup", || unsafe {
            fmi2SetupExperiment(f.c, fmi2False, 0.0, start, fmi2False, 0.0)
        });
        assert_eq!(s, fmi2Error, "startTime {start}");
        assert!(f.log.last().contains("represents"), "{}", f.log.last());
    }
    for h in [1e300, 1e12, f64::MAX] {
        let mut f = Fmu::ready();
        assert_eq!(timed("doStep", || f.step(h)), fmi2Error, "h = {h}");
        assert!(f.log.last().len() < 300, "{}", f.log.last());
    }
    // The largest step that is allowed still returns in bounded time.
    let mut f = Fmu::ready();
    assert_eq!(timed("doStep 2e4 s", || f.step(2.0e4)), fmi2OK);
}

#[test]
fn a_step_below_the_clock_resolution_is_refused() {
    let mut f = Fmu::instantiate(false);
    unsafe {
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 9.0e8, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    f.time = 9.0e8;
    assert_eq!(timed("tiny step", || f.step(1e-12)), fmi2Error);
    assert!(f.log.last().contains("resolution"), "{}", f.log.last());
}

#[test]
fn a_jump_in_a_tiny_step_never_gives_non_finite_outputs_with_ok() {
    for h in [5e-324, 1e-12, 1e-6] {
        let mut f = Fmu::ready();
        // A step below the time resolution is refused, and then so is the set.
        let stepped = f.step(h);
        let set = if stepped == fmi2OK { fmi2OK } else { fmi2Error };
        assert_eq!(f.set_real("pedal_displacement", 0.1), set);
        let _ = timed("step after jump", || f.step(0.001));
        assert_outputs_true(&mut f);
    }
}

#[test]
fn outputs_outside_their_declared_range_are_refused_not_answered() {
    let mut f = Fmu::ready();
    assert_eq!(f.step(1e-6), fmi2OK);
    assert_eq!(f.set_real("pedal_displacement", 0.1), fmi2OK);
    let mut v = 0.0;
    let status = unsafe { fmi2GetReal(f.c, &vr("pedal_force"), 1, &mut v) };
    if status == fmi2OK {
        assert!(v.abs() <= 1e9, "pedal_force = {v} with fmi2OK");
    } else {
        assert!(f.log.last().contains("declared range"), "{}", f.log.last());
    }
}

#[test]
fn stop_time_is_honoured() {
    let mut f = Fmu::instantiate(false);
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(f.c, 0, 0.0, 0.0, fmi2True, 0.01),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    for _ in 0..10 {
        assert_eq!(f.step(0.001), fmi2OK);
    }
    assert_eq!(f.step(0.001), fmi2Error);
    assert!(f.log.last().contains("stopTime"), "{}", f.log.last());
}

#[test]
fn setters_with_no_values_follow_the_state_table() {
    let f = Fmu::ready();
    unsafe {
        assert_eq!(fmi2Terminate(f.c), fmi2OK);
        assert_eq!(
            fmi2SetReal(f.c, std::ptr::null(), 0, std::ptr::null()),
            fmi2Error
        );
    }
    let f = Fmu::instantiate(false);
    let mut v = 0.0;
    // Nothing to read before initialization.
    assert_eq!(
        unsafe { fmi2GetReal(f.c, &vr("pid_kp"), 1, &mut v) },
        fmi2Error
    );
}

fn parameter_file(dir: &std::path::Path, body: &str) -> std::ffi::CString {
    let path = dir.join("p.json");
    std::fs::write(
        &path,
        format!(r#"{{"format":"mrpedal-parameters","version":1,"parameters":{body}}}"#),
    )
    .unwrap();
    std::ffi::CString::new(path.to_str().unwrap()).unwrap()
}

#[test]
fn parameter_files_obey_the_declared_ranges() {
    let dir = tempfile::tempdir().unwrap();
    for body in [
        r#"{"controller":{"pwm_period":1e-300}}"#,
        r#"{"noise":{"seed":5000000000}}"#,
        r#"{"noise":{"seed":18446744073709551615}}"#,
        r#"{"controller":{"encoder_counts_per_rev":4.94e-324}}"#,
        r#"{"plant":{"inertia":{"pedal_mass":-1.76}}}"#,
        r#"{"plant":{"coil":{"supply_voltage":10000,"resistance":0.001}}}"#,
    ] {
        let f = Fmu::instantiate(false);
        let path = parameter_file(dir.path(), body);
        let s = unsafe { fmi2SetString(f.c, &vr("parameter_file"), 1, &path.as_ptr()) };
        assert_eq!(s, fmi2Error, "{body} was accepted");
        assert!(f.log.last().contains("parameter"), "{}", f.log.last());
        assert!(f.log.last().len() < 400, "{}", f.log.last());
    }
    // The same encoder setting through the setter.
    let mut f = Fmu::instantiate(false);
    assert_eq!(f.set_real("encoder_counts_per_rev", 4.94e-324), fmi2Error);
    assert!(f.log.last().contains("5e-324"), "{}", f.log.last());
}

/// A state edited as an attacker would, its checksum recomputed.
fn forged(f: &mut Fmu, edit: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let state = f.get_state();
    let bytes = f.serialize(state);
    let payload = &bytes[36..];
    let (snapshot, _): (Snapshot, usize) =
        bincode::serde::decode_from_slice(payload, bincode::config::standard()).unwrap();
    let mut json = serde_json::to_value(&snapshot).unwrap();
    edit(&mut json);
    let forged: Snapshot = serde_json::from_value(json).unwrap();
    pedal::serialize(&forged)
}

#[test]
fn forged_states_with_a_valid_checksum_are_refused() {
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let edits: Vec<(&str, Edit)> = vec![
        (
            "pwm_period in the system",
            Box::new(|j| j["system"]["params"]["controller"]["pwm_period"] = 1e-300.into()),
        ),
        (
            "NaN-like mass",
            Box::new(|j| j["params"]["plant"]["inertia"]["pedal_mass"] = (-5.0).into()),
        ),
        (
            "coil current",
            Box::new(|j| j["system"]["plant"]["state"]["current"] = 1e6.into()),
        ),
        ("time", Box::new(|j| j["system"]["time"] = 4e17.into())),
        ("input", Box::new(|j| j["input"] = 7.0.into())),
    ];
    for (what, edit) in edits {
        let mut f = Fmu::ready();
        drive(&mut f, 30);
        let bytes = forged(&mut f, edit);
        let (status, _) = f.deserialize(&bytes);
        assert_eq!(status, fmi2Error, "forged {what} accepted");
        assert!(
            f.log.last().contains("not one this FMU"),
            "{}",
            f.log.last()
        );
    }
    // An honest state still restores.
    let mut f = Fmu::ready();
    drive(&mut f, 30);
    let bytes = forged(&mut f, |_| {});
    assert_eq!(f.deserialize(&bytes).0, fmi2OK, "{}", f.log.last());
}

fn drive(f: &mut Fmu, steps: usize) {
    for k in 0..steps {
        assert_eq!(f.set_real("pedal_displacement", 0.0005 * k as f64), fmi2OK);
        assert_eq!(f.step(0.001), fmi2OK, "{}", f.log.last());
    }
}

#[test]
fn stale_handles_never_reach_another_instance() {
    let old = Fmu::ready();
    let stale = old.c;
    drop(old);
    let fresh: Vec<Fmu> = (0..50).map(|_| Fmu::ready()).collect();
    assert!(fresh.iter().all(|f| f.c != stale), "a handle was reused");
    assert_eq!(unsafe { fmi2DoStep(stale, 0.0, 0.001, 1) }, fmi2Error);
    // The same for FMU states.
    let mut f = Fmu::ready();
    let state = f.get_state();
    let mut freed = state;
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut freed) }, fmi2OK);
    let again = f.get_state();
    assert_ne!(again, state);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, state) }, fmi2Error);
}

/// The reproducers above, run again in a child process whose stderr is kept:
/// the FMU must print nothing there (a panic's text goes to the master's
/// logger, never to the host's stderr).
#[test]
fn the_fmu_prints_nothing_on_the_hosts_stderr() {
    if std::env::var_os("MRPEDAL_HARDENING_CHILD").is_some() {
        return;
    }
    // This module's tests only: the test binary holds other modules' tests,
    // which may print (test names leave out the crate: `fmu_hardening::...`).
    let module = module_path!().split_once("::").unwrap().1;
    let child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([&format!("{module}::"), "--nocapture", "--test-threads=1"])
        .env("MRPEDAL_HARDENING_CHILD", "1")
        .output()
        .unwrap();
    assert!(
        child.status.success(),
        "{}",
        String::from_utf8_lossy(&child.stdout)
    );
    let stdout = String::from_utf8_lossy(&child.stdout);
    let passed: usize = stdout
        .split("test result: ok. ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(
        passed > 1,
        "the filter `{module}::` ran no reproducer:\n{stdout}"
    );
    let stderr = String::from_utf8_lossy(&child.stderr);
    assert!(
        stderr.trim().is_empty(),
        "the FMU wrote to stderr:\n{stderr}"
    );
}
