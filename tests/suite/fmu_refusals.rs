//! Refused sets as a master meets them: an Integer code that is not one of
//! the variable's codes is refused with the codes in the message, a fixed
//! parameter set mid-run is refused with what to do instead, and in either
//! case the call changed nothing and the instance goes on as before (Ecos,
//! for one, steps on after any fmi2Error).

use crate::common::{Fmu, OUTPUTS, output_vrs, vr};
use mrpedal::controller::ControllerMode;
use mrpedal::fmi::api::*;
use mrpedal::fmi::types::*;

/// `1 open-loop, 2 rtzrc, ...`, from the controller's own catalogue.
fn mode_codes() -> String {
    ControllerMode::ALL
        .map(|m| format!("{} {}", m.code(), m.name()))
        .join(", ")
}

fn get_integer(f: &Fmu, name: &str) -> i32 {
    let mut v = i32::MIN;
    assert_eq!(unsafe { fmi2GetInteger(f.c, &vr(name), 1, &mut v) }, fmi2OK);
    v
}

/// A press at 50 mm/s, as the displacement at step `k` of 1 ms.
fn press(k: usize) -> f64 {
    (k as f64 * 0.05e-3).min(0.1)
}

/// Steps `n` times from the present step, returns the outputs after each.
fn run(f: &mut Fmu, from: usize, n: usize) -> Vec<Vec<f64>> {
    (from..from + n)
        .map(|k| {
            assert_eq!(f.set_real("pedal_displacement", press(k)), fmi2OK);
            assert_eq!(f.step(0.001), fmi2OK, "step {k}: {}", f.log.last());
            f.get_reals(&output_vrs())
        })
        .collect()
}

#[test]
fn a_controller_mode_that_is_no_mode_is_refused_with_the_codes() {
    for value in [7, -1, 0, i32::MAX] {
        let mut f = Fmu::instantiate(false);
        assert_eq!(f.set_integer("controller_mode", value), fmi2Error);
        let expected = format!(
            "fmi2SetInteger: `controller_mode` = {value} is not a controller mode; the codes are {}; nothing was set",
            mode_codes()
        );
        assert_eq!(f.log.last(), expected);
        // Not accepted, not replaced: the instance initializes with the mode
        // it had, and a valid code afterwards still takes.
        f.init();
        assert_eq!(get_integer(&f, "controller_mode"), 2, "{value}");
        let mut g = Fmu::instantiate(false);
        assert_eq!(g.set_integer("controller_mode", value), fmi2Error);
        assert_eq!(
            g.set_integer("controller_mode", 3),
            fmi2OK,
            "{}",
            g.log.last()
        );
        g.init();
        assert_eq!(get_integer(&g, "controller_mode"), 3);
    }
    // The seed is a plain Integer: its range is what it accepts.
    let mut f = Fmu::instantiate(false);
    assert_eq!(f.set_integer("noise_seed", -1), fmi2Error);
    assert!(
        f.log
            .last()
            .contains("`noise_seed` = -1 is outside its range [0, "),
        "{}",
        f.log.last()
    );
}

#[test]
fn the_bench_s_and_the_driver_s_codes_are_named_when_refused() {
    use mrpedal::fmi::model_named;
    use mrpedal::fmi::models::{bench, driver};
    for (identifier, name, value, codes) in [
        (
            "MRBrakeBench",
            "vehicle",
            3,
            "1 bench, 2 quarter-car".to_string(),
        ),
        (
            "MRBrakeDriver",
            "scenario",
            0,
            mrpedal::scenario::CATALOGUE
                .iter()
                .enumerate()
                .map(|(k, named)| format!("{} {}", k + 1, named.name))
                .collect::<Vec<_>>()
                .join(", "),
        ),
    ] {
        let model = model_named(identifier).unwrap();
        let names: Vec<&str> = if identifier == "MRBrakeBench" {
            bench::VARIABLES.iter().map(|v| v.name).collect()
        } else {
            driver::VARIABLES.iter().map(|v| v.name).collect()
        };
        let vr = names.iter().position(|n| *n == name).unwrap() as u32;
        let log = Box::<crate::common::Log>::default();
        let cb = crate::common::callbacks(&log);
        let guid = std::ffi::CString::new((model.guid)()).unwrap();
        unsafe {
            let c = fmi2Instantiate(
                c"m".as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                fmi2False,
                fmi2False,
            );
            assert_eq!(fmi2SetInteger(c, &vr, 1, &value), fmi2Error);
            let expected = format!(
                "fmi2SetInteger: `{name}` = {value} is not one of its codes; the codes are {codes}; nothing was set"
            );
            assert_eq!(log.last(), expected);
            // Still usable: it initializes and steps.
            assert_eq!(
                fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2OK
            );
            assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
            assert_eq!(
                fmi2DoStep(c, 0.0, 0.001, fmi2True),
                fmi2OK,
                "{}",
                log.last()
            );
            fmi2FreeInstance(c);
        }
    }
}

#[test]
fn a_fixed_parameter_set_mid_run_is_refused_and_the_run_goes_on_unchanged() {
    let mut reference = Fmu::ready();
    let expected = run(&mut reference, 0, 1500);
    type Set = fn(&mut Fmu) -> i32;
    let cases: [(&str, Set, &str); 4] = [
        (
            "pwm_period",
            |f| f.set_real("pwm_period", 0.01),
            "fmi2SetReal: `pwm_period` is fixed after initialization; set it before fmi2ExitInitializationMode; nothing was set",
        ),
        (
            "controller_mode",
            |f| f.set_integer("controller_mode", 3),
            "fmi2SetInteger: `controller_mode` is fixed after initialization; set it before fmi2ExitInitializationMode; nothing was set",
        ),
        (
            "enable_spring",
            |f| f.set_bool("enable_spring", false),
            "fmi2SetBoolean: `enable_spring` is fixed after initialization; set it before fmi2ExitInitializationMode; nothing was set",
        ),
        // A tunable one outside its range: refused the same way.
        (
            "pid_kp",
            |f| f.set_real("pid_kp", 1e9),
            "fmi2SetReal: `pid_kp` = 1000000000 is outside its range [-1000000, 1000000]; nothing was set",
        ),
    ];
    for (name, set, message) in cases {
        let mut f = Fmu::ready();
        let mut trace = run(&mut f, 0, 700);
        assert_eq!(set(&mut f), fmi2Error, "{name}");
        assert_eq!(f.log.last(), message);
        // A master that goes on (as Ecos does) gets the run it would have had.
        trace.extend(run(&mut f, 700, 800));
        for (k, (a, b)) in trace.iter().zip(&expected).enumerate() {
            for (j, (x, y)) in a.iter().zip(b).enumerate() {
                assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "{name}: {} at step {k}",
                    OUTPUTS[j]
                );
            }
        }
    }
}

#[test]
fn a_refused_set_in_a_batch_sets_none_of_it() {
    let mut f = Fmu::ready();
    run(&mut f, 0, 100);
    let vrs = [vr("friction_force"), vr("pwm_period")];
    let values = [30.0, 0.01];
    assert_eq!(
        unsafe { fmi2SetReal(f.c, vrs.as_ptr(), 2, values.as_ptr()) },
        fmi2Error
    );
    assert_eq!(
        f.get_real("friction_force"),
        6.5,
        "the tunable one of the batch was not set"
    );
    assert_eq!(f.step(0.001), fmi2OK, "{}", f.log.last());
}

#[test]
fn a_boolean_that_is_neither_true_nor_false_is_refused() {
    let switch = vr("enable_thermal");
    let get = |f: &Fmu| {
        let mut on = fmi2False;
        assert_eq!(unsafe { fmi2GetBoolean(f.c, &switch, 1, &mut on) }, fmi2OK);
        on
    };
    let mut f = Fmu::instantiate(false);
    for bad in [2, -1, 255] {
        assert_eq!(
            unsafe { fmi2SetBoolean(f.c, &switch, 1, &bad) },
            fmi2Error,
            "{bad}"
        );
        assert!(
            f.log.last().contains("neither fmi2True"),
            "{}",
            f.log.last()
        );
    }
    f.init();
    assert_eq!(get(&f), fmi2False, "a refused value set nothing");
    let mut g = Fmu::instantiate(false);
    assert_eq!(
        unsafe { fmi2SetBoolean(g.c, &switch, 1, &fmi2True) },
        fmi2OK,
        "{}",
        g.log.last()
    );
    g.init();
    assert_eq!(get(&g), fmi2True);
}
