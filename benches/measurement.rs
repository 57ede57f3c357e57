//! Diagnose 60 s of 1 kHz data against every candidate (goal < 1.5 s), a
//! two-round calibrate (goal < 5 s) and the calibrate on Dyke's damper record
//! (goal < 10 s, skipped where the data is absent), on the virtual rig's noise.
//!
//! `cargo bench --features bench --bench measurement`; each benchmark first prints one run's
//! wall and CPU time (user + system over both cores: on a machine shared with
//! other builds the wall time stretches, the CPU time hardly). `benches/python_fit.py`
//! does the same fit the way a Python user would, for the ratio.

use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use mrpedal::effects::Effect;
use mrpedal::measurement::calibrate::calibrate;
use mrpedal::measurement::data::{ReadOptions, read_csv};
use mrpedal::measurement::diagnose;
use mrpedal::measurement::fit::Options;
use mrpedal::measurement::rigs::damper::{CommandUnit, DamperRigModel};
use mrpedal::measurement::rigs::pedal::PedalModel;
use mrpedal::measurement::screen::{self, Timing};
use mrpedal::measurement::synth::{self, SynthSpec};
use mrpedal::measurement::{Drive, Measurement, ModelUnderTest};
use mrpedal::params::{EffectSwitches, SystemParams};

fn record(effects: &[Effect], hidden: &[Effect], truth: &[(&str, f64)]) -> Measurement {
    let mut spec = SynthSpec::new("long-intermittent", effects.to_vec(), hidden.to_vec());
    spec.effect_params = truth.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    synth::synthesize_scenario(&spec, &synth::long_scenario(60.0)).unwrap()
}

/// What every command does first (`screen::prepare`): the record's time
/// base, samples set apart, noise, the controller's timing; the options it gives.
fn prepared(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    drive: Drive,
) -> (Box<dyn ModelUnderTest>, Measurement, Options) {
    let (mut model, mut data) = (model.clone_box(), data.clone());
    let p = screen::prepare(model.as_mut(), &mut data, drive, None, Timing::default()).unwrap();
    let options = Options {
        drive,
        weights: Some(p.weights),
        ..Options::default()
    };
    (model, data, options)
}

fn model(effects: &[Effect]) -> PedalModel {
    let mut p = SystemParams::default();
    p.plant.effects = EffectSwitches::only(effects);
    PedalModel::new(p)
}

/// User + system CPU seconds of this process so far.
fn cpu_seconds() -> f64 {
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage writes the struct it is given.
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) };
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(usage.ru_utime) + tv(usage.ru_stime)
}

/// One run's wall and CPU time, printed before Criterion's repeated runs.
fn once<T>(name: &str, f: impl FnOnce() -> T) -> T {
    let (wall, cpu) = (std::time::Instant::now(), cpu_seconds());
    let out = f();
    eprintln!(
        "{name}: one run {:.2} s wall, {:.2} s CPU (load average {})",
        wall.elapsed().as_secs_f64(),
        cpu_seconds() - cpu,
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .split_whitespace()
            .next()
            .unwrap_or("?")
    );
    out
}

/// Dyke's record as `tests/suite/damper_dyke.rs` reads it, if it is there.
fn dyke() -> Option<(DamperRigModel, Measurement)> {
    let path = std::env::var_os("MRPEDAL_DYKE_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../shared/data/dyke-mr-damper/train.csv")
        });
    if !path.exists() {
        eprintln!("SKIPPED the Dyke benchmark: {} not found", path.display());
        return None;
    }
    let model = DamperRigModel::bingham(CommandUnit::Volt);
    let mut read = ReadOptions::new(model.columns());
    for (k, v) in [
        ("time", "t"),
        ("displacement", "D"),
        ("velocity", "V"),
        ("command", "Y"),
        ("force", "F"),
    ] {
        read.rename.insert(k.into(), v.into());
    }
    for (k, v) in [("displacement", "cm"), ("velocity", "cm/s")] {
        read.units.insert(k.into(), v.into());
    }
    let record = read_csv(&path, &read).ok()?;
    Some((model, record))
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("measurement");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(20));

    // Every effect of the catalogue is a candidate: the model has none switched on.
    let as_built = EffectSwitches::default().enabled();
    let data = record(&[], &as_built, &[("friction_force", 18.0)]);
    let bare = model(&[]);
    eprintln!("60 s record: {} samples", data.len());
    let run = || {
        let (model, data, options) = prepared(&bare, &data, Drive::ClosedLoop);
        diagnose::diagnose(model.as_ref(), &data, &options, None).unwrap()
    };
    once("diagnose_60s_all_effects", run);
    g.bench_function("diagnose_60s_all_effects", |b| b.iter(run));

    // Two hidden effects: calibrate adds both (two rounds plus the final check).
    let hidden = [Effect::Spring, Effect::Hysteresis];
    let rest: Vec<Effect> = as_built
        .iter()
        .copied()
        .filter(|e| !hidden.contains(e))
        .collect();
    let data2 = record(
        &rest,
        &hidden,
        &[("spring_stiffness", 150.0), ("hysteresis_weight", 0.08)],
    );
    let start = model(&rest);
    let run = || {
        let (model, data, options) = prepared(&start, &data2, Drive::ClosedLoop);
        let cal = calibrate(model.as_ref(), &data, None, &options, 4, None, |_| {}).unwrap();
        assert_eq!(cal.added.len(), 2, "{:?}", cal.added);
        cal
    };
    once("calibrate_60s_two_rounds", run);
    g.bench_function("calibrate_60s_two_rounds", |b| b.iter(run));

    if let Some((damper, record)) = dyke() {
        let split = record.len() * 4 / 5;
        let fitted = record.slice(0..split);
        let run = || {
            let (model, data, options) = prepared(&damper, &fitted, Drive::OpenLoop);
            calibrate(model.as_ref(), &data, None, &options, 7, None, |_| {}).unwrap()
        };
        once("calibrate_dyke", run);
        g.bench_function("calibrate_dyke", |b| b.iter(run));
    }
    g.finish();
}

criterion_group!(measurement, benches);
criterion_main!(measurement);
