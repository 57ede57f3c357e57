//! Diagnose 60 s of 1 kHz data against every effect (goal < 2 s) and a
//! two-round calibrate (goal < 10 s), on the virtual rig's noise.
//!
//! `cargo bench --bench measurement`; `benches/python_fit.py` does the same
//! fit the way a Python user would, for the ratio.

use criterion::{Criterion, criterion_group, criterion_main};
use mrpedal::effects::Effect;
use mrpedal::measurement::calibrate::calibrate;
use mrpedal::measurement::diagnose::{self, Options};
use mrpedal::measurement::rigs::pedal::PedalModel;
use mrpedal::measurement::synth::{self, SynthSpec};
use mrpedal::measurement::{Measurement, ModelUnderTest};
use mrpedal::params::{EffectSwitches, SystemParams};

fn record(effects: &[Effect], hidden: &[Effect], truth: &[(&str, f64)]) -> Measurement {
    let mut spec = SynthSpec::new("long-intermittent", effects.to_vec(), hidden.to_vec());
    spec.effect_params = truth.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    synth::synthesize_scenario(&spec, &synth::long_scenario(60.0)).unwrap()
}

fn model(effects: &[Effect]) -> PedalModel {
    let mut p = SystemParams::default();
    p.plant.effects = EffectSwitches::only(effects);
    PedalModel::new(p)
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("measurement");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(20));

    // Every effect of the catalogue is a candidate: the model has none switched on.
    let as_built = EffectSwitches::default().enabled();
    let data = record(&[], &as_built, &[("friction.force", 18.0)]);
    let bare = model(&[]);
    eprintln!("60 s record: {} samples", data.len());
    g.bench_function("diagnose_60s_all_effects", |b| {
        b.iter(|| diagnose::diagnose(&bare, &data, &Options::default(), None).unwrap())
    });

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
        &[("spring.stiffness", 150.0), ("hysteresis.weight", 0.08)],
    );
    let start = model(&rest);
    g.bench_function("calibrate_60s_two_rounds", |b| {
        b.iter(|| {
            let cal =
                calibrate(&start, &data2, None, &Options::default(), 4, None, |_| {}).unwrap();
            assert_eq!(cal.added.len(), 2, "{:?}", cal.added);
            cal
        })
    });
    let _ = start.enabled();
    g.finish();
}

criterion_group!(measurement, benches);
criterion_main!(measurement);
