//! One-shot timings of the benchmark's two workloads (the criterion bench repeats them).
use mrpedal::effects::Effect;
use mrpedal::measurement::calibrate::calibrate;
use mrpedal::measurement::diagnose::{self, Options};
use mrpedal::measurement::rigs::pedal::PedalModel;
use mrpedal::measurement::synth::{self, SynthSpec};
use mrpedal::params::{EffectSwitches, SystemParams};

fn main() {
    let as_built = EffectSwitches::default().enabled();
    let mut spec = SynthSpec::new("long-intermittent", vec![], as_built.clone());
    spec.effect_params = vec![("friction.force".into(), 18.0)];
    let data = synth::synthesize_scenario(&spec, &synth::long_scenario(60.0)).unwrap();
    let bare = PedalModel::new(SystemParams {
        plant: mrpedal::measurement::rigs::pedal::plant_with(&[]),
        ..Default::default()
    });
    let t = std::time::Instant::now();
    let d = diagnose::diagnose(&bare, &data, &Options::default(), None).unwrap();
    println!(
        "diagnose {} samples against all effects: {:?}",
        data.len(),
        t.elapsed()
    );
    for c in &d.ranking {
        println!("  {}", c.explanation);
    }
    let hidden = [Effect::Spring, Effect::Hysteresis];
    let rest: Vec<Effect> = as_built
        .iter()
        .copied()
        .filter(|e| !hidden.contains(e))
        .collect();
    let mut spec = SynthSpec::new("long-intermittent", rest.clone(), hidden.to_vec());
    spec.effect_params = vec![
        ("spring.stiffness".into(), 150.0),
        ("hysteresis.weight".into(), 0.08),
    ];
    let data2 = synth::synthesize_scenario(&spec, &synth::long_scenario(60.0)).unwrap();
    let mut p = SystemParams::default();
    p.plant.effects = EffectSwitches::only(&rest);
    let start = PedalModel::new(p);
    let t = std::time::Instant::now();
    use mrpedal::measurement::ModelUnderTest;
    let _ = start
        .simulate(&data2, mrpedal::measurement::Drive::ClosedLoop)
        .unwrap();
    println!("one simulation: {:?}", t.elapsed());
    let count = std::sync::atomic::AtomicUsize::new(0);
    let tick = || {
        count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    };
    let t = std::time::Instant::now();
    let cal = calibrate(
        &start,
        &data2,
        None,
        &Options::default(),
        4,
        Some(&tick),
        |r| println!("  round {} {:?} MAE {:.3}", r.round, r.added, r.mae_force),
    )
    .unwrap();
    println!(
        "calibrate 60 s two hidden: {:?}, added {:?}, {} jacobian simulations",
        t.elapsed(),
        cal.added,
        count.load(std::sync::atomic::Ordering::Relaxed)
    );
}
