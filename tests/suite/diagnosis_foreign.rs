//! The diagnosis on records the project's `synth` did not make: the pedal's
//! stepping core (what the FMU wraps) driven by a driver profile of this
//! test's own, stepped at 0.5 ms and logged at 500 Hz, then post-processed as
//! a real rig's logger would (encoder quantisation, sensor offsets and gains,
//! noise, 2 mm of play between pedal and damper). Each case states the truth
//! and checks what `mrpedal` says about it, through the command line (`--json`).
//!
//! `cargo test --release --test suite diagnosis_foreign -- --nocapture` prints the
//! table of what the tool said against the truth.

use std::path::{Path, PathBuf};
use std::process::Command;

use mrpedal::params::{EffectSwitches, RigNoise, SystemParams};
use mrpedal::system::PedalSystem;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde_json::Value;

use crate::cli::write;

/// The truth's own time step, s, and the logger's, s (500 Hz).
const TRUTH_STEP: f64 = 0.0005;
const LOG_STEP: f64 = 0.002;

/// A foot that presses, holds, eases back and presses again, never at the
/// scenarios' ramp speeds: raised-cosine moves (target mm, duration s), then a hold (s).
const PROFILE: [(f64, f64, f64); 12] = [
    (45.0, 0.9, 0.4),
    (20.0, 0.5, 0.3),
    (100.0, 1.2, 0.6),
    (70.0, 0.4, 0.2),
    (115.0, 0.6, 0.8),
    (0.0, 1.0, 0.5),
    (85.0, 0.5, 0.3),
    (0.0, 0.7, 0.4),
    (60.0, 2.5, 1.0),
    (30.0, 0.6, 0.3),
    (95.0, 0.9, 0.5),
    (0.0, 1.6, 0.5),
];

/// The foot's displacement at `t`, m (rest for the first 0.3 s).
fn foot(t: f64) -> f64 {
    let (mut at, mut from) = (0.3, 0.0);
    if t < at {
        return 0.0;
    }
    for (target, duration, hold) in PROFILE {
        let to = target * 1e-3;
        if t < at + duration {
            let u = (t - at) / duration;
            return from + (to - from) * 0.5 * (1.0 - (std::f64::consts::PI * u).cos());
        }
        at += duration;
        if t < at + hold {
            return to;
        }
        at += hold;
        from = to;
    }
    from
}

fn duration() -> f64 {
    0.3 + PROFILE.iter().map(|(_, d, h)| d + h).sum::<f64>()
}

/// What the truth is: the pedal's parameters, play between foot and damper.
#[derive(Clone)]
struct Truth {
    params: SystemParams,
    /// Total free travel between the pedal (logged) and the damper side, m.
    play: f64,
}

/// What the logger does to the truth's signals.
#[derive(Clone)]
struct Logger {
    force_gain: f64,
    force_offset: f64,
    force_noise: f64,
    current_noise: f64,
    /// Step of the logged displacement (an encoder), m; 0: none.
    quantum: f64,
    seed: u64,
}

impl Default for Logger {
    fn default() -> Self {
        Self {
            force_gain: 1.0,
            force_offset: 0.0,
            force_noise: 1.0,
            current_noise: 0.003,
            quantum: 0.0,
            seed: 5,
        }
    }
}

/// The paper's pedal as built, with the virtual rig's friction fluctuation.
/// The sensor noise is the logger's: a controller acting on a noisy current
/// sensor stirs the rate-independent hysteresis state during holds (its force
/// creeps by 4 % in half a second), which a noise-free model cannot follow;
/// `a_controller_on_a_noisy_current_sensor_is_not_at_the_noise` keeps that case.
fn pedal() -> SystemParams {
    SystemParams {
        noise: RigNoise {
            force_noise: 0.0,
            current_noise: 0.0,
            seed: 3,
            ..RigNoise::typical()
        },
        ..SystemParams::default()
    }
}

/// The damper side of a play of total width `play` behind the pedal at `s`.
fn behind(damper: f64, s: f64, play: f64) -> f64 {
    damper.clamp(s - 0.5 * play, s + 0.5 * play).max(0.0)
}

/// Runs the truth on the profile and logs it: CSV text.
fn record(truth: &Truth, logger: &Logger) -> String {
    let mut system = PedalSystem::new(truth.params, 0.0).expect("valid truth");
    let mut rng = ChaCha8Rng::seed_from_u64(logger.seed);
    let per_log = (LOG_STEP / TRUTH_STEP).round() as usize;
    let steps = (duration() / TRUTH_STEP).round() as usize;
    let mut csv = String::from(
        "# generator: tests/suite/diagnosis_foreign.rs (the pedal's stepping core, own profile, 500 Hz)\ntime,pedal_displacement,pedal_force,coil_current\n",
    );
    let mut damper = 0.0;
    for k in 0..=steps {
        let t = k as f64 * TRUTH_STEP;
        let s = foot(t);
        damper = behind(damper, s, truth.play);
        system.set_pedal_displacement(damper);
        let out = system.outputs();
        if k % per_log == 0 {
            let (z, w): (f64, f64) = (
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
            );
            let force =
                logger.force_gain * out.pedal_force + logger.force_offset + logger.force_noise * z;
            let current = out.coil_current + logger.current_noise * w;
            let logged = if logger.quantum > 0.0 {
                (s / logger.quantum).round() * logger.quantum
            } else {
                s
            };
            csv.push_str(&format!("{t:.4},{logged:.7},{force:.4},{current:.5}\n"));
        }
        if k < steps {
            system.do_step(TRUTH_STEP);
        }
    }
    csv
}

/// `mrpedal <command> <record> <args> --json`, parsed.
fn run(command: &str, record: &Path, args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_mrpedal"))
        .arg(command)
        .arg(record)
        .args(args)
        .arg("--json")
        .output()
        .expect("run mrpedal");
    assert!(
        out.status.success(),
        "{command}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The physical effects calibrate switched on.
fn physical_added(v: &Value) -> Vec<String> {
    crate::cli::added(v)
        .into_iter()
        .filter(|a| !a.starts_with("sensor_"))
        .map(str::to_string)
        .collect()
}

fn value(v: &Value, parameter: &str) -> f64 {
    v["parameters"][parameter]["value"]
        .as_f64()
        .unwrap_or_else(|| panic!("no {parameter} in {}", v["parameters"]))
}

fn verdict(v: &Value) -> (&str, f64) {
    (
        v["adequacy"]["verdict"].as_str().unwrap(),
        v["adequacy"]["ratio"].as_f64().unwrap(),
    )
}

/// One line of the table a person reads: the case, what the tool said.
fn say(case: &str, truth: &str, v: &Value) {
    let rounds: Vec<String> = v["rounds"]
        .as_array()
        .map(|r| {
            r.iter()
                .skip(1)
                .map(|r| {
                    format!(
                        "{} {}",
                        r["action"].as_str().unwrap_or(""),
                        (r["added"].as_str().or(r["refitted"].as_str())).unwrap_or("")
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    eprintln!(
        "| {case} | {truth} | rounds [{}]; RMSE {:.2} → {:.2} N; {} (ratio {:.2}) |",
        rounds.join(", "),
        v["before"]["rmse_force"].as_f64().unwrap_or(f64::NAN),
        v["after"]["rmse_force"].as_f64().unwrap_or(f64::NAN),
        v["adequacy"]["verdict"].as_str().unwrap_or("?"),
        v["adequacy"]["ratio"].as_f64().unwrap_or(f64::NAN)
    );
}

fn truth(params: SystemParams) -> Truth {
    Truth { params, play: 0.0 }
}

#[test]
fn a_wrong_spring_is_a_refit_round() {
    let tmp = tempfile::tempdir().unwrap();
    let mut p = pedal();
    p.plant.spring.stiffness = 250.0;
    let data = write(
        tmp.path(),
        "spring.csv",
        &record(&truth(p), &Logger::default()),
    );
    let v = run("calibrate", &data, &[]);
    say("spring 250 N/m, model 100", "refit to 250 N/m", &v);
    let rounds = v["rounds"].as_array().unwrap();
    assert!(
        rounds.iter().any(|r| r["action"] == "refit"),
        "{}",
        v["rounds"]
    );
    assert!(physical_added(&v).is_empty(), "{}", v["added"]);
    let k = value(&v, "spring_stiffness");
    assert!((225.0..275.0).contains(&k), "{k}");
    let (before, after) = (
        v["before"]["rmse_force"].as_f64().unwrap(),
        v["after"]["rmse_force"].as_f64().unwrap(),
    );
    assert!(after < 0.5 * before, "{before} -> {after}");
    assert_eq!(verdict(&v).0, "at-noise", "{}", v["adequacy"]["message"]);
}

#[test]
fn a_wrong_friction_is_a_refit_round() {
    let tmp = tempfile::tempdir().unwrap();
    let mut p = pedal();
    p.plant.friction.force = 40.0;
    let data = write(
        tmp.path(),
        "friction.csv",
        &record(&truth(p), &Logger::default()),
    );
    let v = run("calibrate", &data, &[]);
    say("friction 40 N, model 15", "refit to 40 N", &v);
    assert!(
        v["rounds"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r["action"] == "refit"),
        "{}",
        v["rounds"]
    );
    let f = value(&v, "friction_force");
    assert!((36.0..44.0).contains(&f), "{f}");
    assert!(physical_added(&v).is_empty(), "{}", v["added"]);
    // The rig's friction fluctuates by 5 % (2 N on 40 N, correlated over
    // 50 ms): twice the sensor's noise, and no model predicts it. The
    // verdict says so; a floor that counted the spread over the holds called
    // it "at the noise" (issue 19).
    let (word, ratio) = verdict(&v);
    assert_eq!(word, "unexplained", "{}", v["adequacy"]["message"]);
    assert!(ratio < 2.5, "{}", v["adequacy"]["message"]);
}

#[test]
fn a_warm_coil_is_told_and_fitted() {
    let tmp = tempfile::tempdir().unwrap();
    let mut p = pedal();
    p.plant.effects.set(mrpedal::effects::Effect::Thermal, true);
    p.plant.thermal.initial_temperature_rise = 40.0;
    let data = write(
        tmp.path(),
        "warm.csv",
        &record(&truth(p), &Logger::default()),
    );
    let d = run("diagnose", &data, &[]);
    let thermal = d["ranking"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["effect"] == "thermal")
        .unwrap();
    assert!(
        !thermal["explanation"]
            .as_str()
            .unwrap()
            .contains("cannot tell"),
        "{}",
        thermal["explanation"]
    );
    let v = run("calibrate", &data, &[]);
    say("coil 40 K warm, thermal off", "thermal, 40 K", &v);
    assert_eq!(physical_added(&v), ["thermal"], "{}", v["added"]);
    let rise = value(&v, "initial_temperature_rise");
    assert!((32.0..48.0).contains(&rise), "{rise}");
    let (before, after) = (
        v["before"]["mae_current"].as_f64().unwrap(),
        v["after"]["mae_current"].as_f64().unwrap(),
    );
    assert!(after < 0.6 * before, "current MAE {before} -> {after}");
}

#[test]
fn clean_records_with_sensor_offsets_give_no_physical_effect() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            "clean, 1 N force offset",
            Logger {
                force_offset: 1.0,
                ..Logger::default()
            },
        ),
        (
            "clean, 2.5 N noise, coarse encoder (0.38 mm), 3 N offset",
            Logger {
                force_offset: 3.0,
                force_noise: 2.5,
                quantum: std::f64::consts::TAU * 0.150 / 2500.0,
                seed: 9,
                ..Logger::default()
            },
        ),
    ];
    for (k, (case, logger)) in cases.into_iter().enumerate() {
        let data = write(
            tmp.path(),
            &format!("clean{k}.csv"),
            &record(&truth(pedal()), &logger),
        );
        let v = run("calibrate", &data, &[]);
        say(case, "nothing physical", &v);
        assert!(physical_added(&v).is_empty(), "{case}: {}", v["added"]);
        let d = run("diagnose", &data, &[]);
        for c in d["ranking"].as_array().unwrap() {
            assert!(
                c["kind"] == "sensor" || c["significant"] == false,
                "{case}: {}",
                c["explanation"]
            );
        }
    }
}

#[test]
fn a_force_offset_is_found_and_fitted() {
    let tmp = tempfile::tempdir().unwrap();
    let logger = Logger {
        force_offset: 10.0,
        ..Logger::default()
    };
    let data = write(tmp.path(), "offset.csv", &record(&truth(pedal()), &logger));
    let d = run("diagnose", &data, &[]);
    assert_eq!(
        d["ranking"][0]["effect"], "sensor_force_offset",
        "{}",
        d["summary"]
    );
    assert_eq!(d["ranking"][0]["significant"], true);
    let v = run("calibrate", &data, &[]);
    say("force offset 10 N", "sensor_force_offset 10 N", &v);
    assert_eq!(v["added"][0], "sensor_force_offset", "{}", v["added"]);
    let offset = value(&v, "sensor_force_offset");
    assert!((9.0..11.0).contains(&offset), "{offset}");
    assert!(physical_added(&v).is_empty(), "{}", v["added"]);
    assert_eq!(verdict(&v).0, "at-noise", "{}", v["adequacy"]["message"]);
    // --offset starts with the offset on: nothing left to add, the error at the floor.
    let o = run("calibrate", &data, &["--offset"]);
    assert!(o["added"].as_array().unwrap().is_empty(), "{}", o["added"]);
    assert_eq!(verdict(&o).0, "at-noise", "{}", o["adequacy"]["message"]);
}

#[test]
fn a_force_gain_is_a_sensor_fault() {
    let tmp = tempfile::tempdir().unwrap();
    let logger = Logger {
        force_gain: 1.08,
        ..Logger::default()
    };
    let data = write(tmp.path(), "gain.csv", &record(&truth(pedal()), &logger));
    let v = run("calibrate", &data, &[]);
    say("force gain × 1.08", "sensor_force_gain 1.08", &v);
    assert_eq!(v["added"][0], "sensor_force_gain", "{}", v["added"]);
    let gain = value(&v, "sensor_force_gain");
    assert!((1.06..1.10).contains(&gain), "{gain}");
    assert!(physical_added(&v).is_empty(), "{}", v["added"]);
    assert_eq!(verdict(&v).0, "at-noise", "{}", v["adequacy"]["message"]);
}

#[test]
fn play_outside_the_catalogue_is_unexplained() {
    let tmp = tempfile::tempdir().unwrap();
    let t = Truth {
        params: pedal(),
        play: 2e-3,
    };
    let data = write(tmp.path(), "play.csv", &record(&t, &Logger::default()));
    let v = run("calibrate", &data, &[]);
    say("2 mm play pedal-damper", "unexplained", &v);
    let (word, ratio) = verdict(&v);
    assert_eq!(word, "unexplained", "{}", v["adequacy"]["message"]);
    assert!(ratio > 5.0, "{ratio}");
    let summary = v["summary"].as_str().unwrap();
    assert!(!summary.contains("nothing"), "{summary}");
    assert!(
        summary.contains("no effect of the catalogue explains it"),
        "{summary}"
    );
    assert!(!v["adequacy"]["lives_in"].as_array().unwrap().is_empty());
}

/// A stroke in metres read as millimetres is refused (issue 20: it was one
/// warning, then fitted), with the unit that makes it a record of the pedal.
#[test]
fn a_stroke_in_metres_read_as_millimetres_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let data = write(
        tmp.path(),
        "m.csv",
        &record(&truth(pedal()), &Logger::default()),
    );
    for command in ["compare", "calibrate"] {
        let out = Command::new(env!("CARGO_BIN_EXE_mrpedal"))
            .args([
                command,
                data.to_str().unwrap(),
                "--unit",
                "pedal_displacement=mm",
            ])
            .output()
            .expect("run mrpedal");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{command} accepted it: {e}");
        assert!(e.contains("--unit pedal_displacement=m "), "{e}");
        assert!(
            out.stdout.is_empty(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
    }
}

/// The virtual rig and the FMU read the sensor faults: a gain and offset on
/// the force, an offset on the current the controller feeds back on.
#[test]
fn the_stepping_core_reads_the_sensor_faults() {
    let mut p = SystemParams::default();
    p.plant.effects = EffectSwitches::default();
    let reading = |p: SystemParams| {
        let mut s = PedalSystem::new(p, 0.0).unwrap();
        for k in 0..400 {
            s.set_pedal_displacement(1e-4 * k as f64);
            s.do_step(0.001);
        }
        s.outputs()
    };
    let clean = reading(p);
    p.noise.force_gain = 1.1;
    p.noise.force_offset = 5.0;
    let off = reading(p);
    assert!((off.pedal_force - (1.1 * clean.pedal_force + 5.0)).abs() < 1e-9);
    p.noise.current_offset = 0.05;
    let shifted = reading(p);
    assert!((shifted.coil_current - shifted.true_coil_current - 0.05).abs() < 1e-12);
    assert!(shifted.true_coil_current < clean.true_coil_current);
}

/// Writes the records into `$MRPEDAL_FOREIGN_DIR` to try the tool on by hand.
#[test]
#[ignore]
fn write_the_records() {
    let Some(dir) = std::env::var_os("MRPEDAL_FOREIGN_DIR").map(PathBuf::from) else {
        return;
    };
    std::fs::create_dir_all(&dir).unwrap();
    let mut spring = pedal();
    spring.plant.spring.stiffness = 250.0;
    let plain = Logger::default();
    write(&dir, "spring250.csv", &record(&truth(spring), &plain));
    write(&dir, "clean.csv", &record(&truth(pedal()), &plain));
    let offset = Logger {
        force_offset: 10.0,
        ..Logger::default()
    };
    write(&dir, "offset10.csv", &record(&truth(pedal()), &offset));
    let offset1 = Logger {
        force_offset: 1.0,
        ..Logger::default()
    };
    write(&dir, "offset1.csv", &record(&truth(pedal()), &offset1));
    let gain = Logger {
        force_gain: 1.08,
        ..Logger::default()
    };
    write(&dir, "gain108.csv", &record(&truth(pedal()), &gain));
    let coarse = Logger {
        force_offset: 3.0,
        force_noise: 2.5,
        quantum: std::f64::consts::TAU * 0.150 / 2500.0,
        seed: 9,
        ..Logger::default()
    };
    write(&dir, "coarse.csv", &record(&truth(pedal()), &coarse));
    let play = Truth {
        params: pedal(),
        play: 2e-3,
    };
    write(&dir, "play.csv", &record(&play, &plain));
    let mut looped = pedal();
    looped.noise.current_noise = 0.003;
    let quiet = Logger {
        current_noise: 0.0,
        ..Logger::default()
    };
    write(&dir, "noisy_loop.csv", &record(&truth(looped), &quiet));
}

#[test]
fn a_controller_on_a_noisy_current_sensor_adds_no_physical_effect() {
    let tmp = tempfile::tempdir().unwrap();
    let mut p = pedal();
    p.noise.current_noise = 0.003;
    let logger = Logger {
        current_noise: 0.0,
        ..Logger::default()
    };
    let data = write(tmp.path(), "loop.csv", &record(&truth(p), &logger));
    let v = run("calibrate", &data, &[]);
    say(
        "controller on a 3 mA-noisy current sensor",
        "hysteresis stirred in holds",
        &v,
    );
    assert!(physical_added(&v).is_empty(), "{}", v["added"]);
}
