use mrpedal::effects::Effect;
use mrpedal::measurement::diagnose::{self, Options};
use mrpedal::measurement::pedal::PedalModel;
use mrpedal::measurement::synth::{SynthSpec, synthesize};
use mrpedal::measurement::{Drive, ModelUnderTest};
use mrpedal::params::{EffectSwitches, SystemParams};

#[test]
#[ignore]
fn explore() {
    let scen = std::env::var("SCEN").unwrap_or("intermittent".into());
    let hidden = Effect::parse_list(&std::env::var("HIDDEN").unwrap_or("spring".into())).unwrap();
    let default_on = EffectSwitches::default().enabled();
    let effects: Vec<Effect> = default_on
        .into_iter()
        .filter(|e| !hidden.contains(e))
        .collect();
    let mut spec = SynthSpec::new(&scen, effects.clone(), hidden.clone());
    if let Ok(p) = std::env::var("PARAMS") {
        for kv in p.split_whitespace() {
            let (k, v) = kv.split_once('=').unwrap();
            spec.effect_params.push((k.into(), v.parse().unwrap()));
        }
    }
    let t = std::time::Instant::now();
    let data = synthesize(&spec).unwrap();
    println!("synth {} samples in {:?}", data.len(), t.elapsed());
    let mut truth = PedalModel::new(spec.truth().unwrap());
    truth.params.noise = mrpedal::params::RigNoise::off();
    let t = std::time::Instant::now();
    let floor = diagnose::compare(&truth, &data, Drive::ClosedLoop, 0.0).unwrap();
    println!(
        "sim in {:?}; truth floor MAE {:.3} current {:?} est noise {:.3} {:.4}",
        t.elapsed(),
        floor.force.mae,
        floor.current.map(|c| c.mae),
        floor.estimated_force_noise,
        floor.estimated_current_noise
    );
    let mut p = SystemParams::default();
    p.plant.effects = EffectSwitches::only(&effects);
    let model = PedalModel::new(p);
    let t = std::time::Instant::now();
    let d = diagnose::diagnose(&model, &data, &Options::default(), None).unwrap();
    println!(
        "diagnose in {:?}: baseline {:?} refit {:?}",
        t.elapsed(),
        d.baseline,
        d.refit
    );
    for c in &d.ranking {
        println!(
            "  {} frac {:.4} chi2 {:.1}/{:.1} sig {} mae {:.3} | {}",
            c.effect,
            c.explained_fraction,
            c.chi2,
            c.chi2_threshold,
            c.significant,
            c.mae_force_after,
            c.explanation
        );
        for w in &c.warnings {
            println!("     warn {w}");
        }
    }
    println!("{}", d.summary);
    let _ = model.enabled();
}
