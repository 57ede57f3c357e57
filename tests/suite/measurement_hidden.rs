//! Hidden-effect tests of the measurement workflow, on synthetic
//! data from the virtual rig (`RigNoise::typical()`: force 1 N, current
//! 0.003 A, friction ±5 %).
//!
//! Detectable at the virtual rig's noise (and tested here): spring, friction,
//! coil_lag, hysteresis. Not detectable at their default magnitudes (tested
//! to be reported as not significant): viscous (≤ 0.4 N at 80 mm/s against
//! 1 N noise), inertia (0.55 kg × ≤ 2 m/s² for 40 ms per move, ≤ 1.1 N) and
//! thermal (ΔR < 1 % within a record of seconds).

use mrpedal::effects::Effect;
use mrpedal::measurement::adequacy::Verdict;
use mrpedal::measurement::calibrate::calibrate;
use mrpedal::measurement::compare;
use mrpedal::measurement::diagnose;
use mrpedal::measurement::fit::Options;
use mrpedal::measurement::fit::{self, Problem, Weights};
use mrpedal::measurement::rigs::pedal::PedalModel;
use mrpedal::measurement::screen;
use mrpedal::measurement::synth::{SynthSpec, synthesize, synthesize_scenario};
use mrpedal::measurement::{Drive, Measurement, ModelUnderTest};
use mrpedal::params::{EffectSwitches, RigNoise, SystemParams};

fn model_with(effects: &[Effect]) -> PedalModel {
    let mut p = SystemParams::default();
    p.plant.effects = EffectSwitches::only(effects);
    PedalModel::new(p)
}

fn as_built_without(hidden: &[Effect]) -> Vec<Effect> {
    EffectSwitches::default()
        .enabled()
        .into_iter()
        .filter(|e| !hidden.contains(e))
        .collect()
}

/// Data with `hidden` (truth parameters moved off the defaults), and the truth's noise floor.
fn data(scenario: &str, hidden: &[Effect], truth: &[(&str, f64)], seed: u64) -> (Measurement, f64) {
    let mut spec = SynthSpec::new(scenario, as_built_without(hidden), hidden.to_vec());
    spec.effect_params = truth.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    spec.noise.seed = seed;
    let m = synthesize(&spec).unwrap();
    let mut truth_model = PedalModel::new(spec.truth().unwrap());
    truth_model.params.noise = RigNoise::off();
    let floor = compare::compare(&truth_model, &m, Drive::ClosedLoop, 0.0)
        .unwrap()
        .force
        .mae;
    (m, floor)
}

/// The record readied for the model as every command readies it
/// (`screen::prepare`: samples set apart, the noise, the controller's timing), and the options that gives.
fn prepared(model: &mut PedalModel, m: &mut Measurement) -> Options {
    let p = screen::prepare(model, m, Drive::ClosedLoop, None, screen::Timing::default()).unwrap();
    Options {
        weights: Some(p.weights),
        ..Options::default()
    }
}

/// `fit` of every parameter the model has on, as `mrpedal fit` sets it up.
fn fit_everything<'a>(m: &'a Measurement, model: &PedalModel) -> Problem<'a> {
    Problem {
        data: m,
        drive: Drive::ClosedLoop,
        params: model.fitted_parameters(),
        weights: Weights::estimate(m, model),
        max_iterations: 25,
    }
}

fn check_detectable(hidden: Effect, truth: &[(&str, f64)]) {
    let (mut m, floor) = data("intermittent", &[hidden], truth, 7);
    let mut model = model_with(&as_built_without(&[hidden]));
    let o = prepared(&mut model, &mut m);
    let d = diagnose::diagnose(&model, &m, &o, None).unwrap();
    let top = &d.ranking[0];
    assert_eq!(top.effect, hidden.name(), "{:#?}", d.ranking);
    assert!(top.significant, "{}", top.explanation);
    assert!(d.summary.contains(hidden.name()), "{}", d.summary);
    for other in &d.ranking[1..] {
        assert!(!other.significant, "{}", other.explanation);
    }

    // fit --add <hidden>
    let mut m2 = model.clone();
    m2.set_enabled(PedalModel::effect_id(hidden), true);
    assert_eq!(
        m2.effect(hidden.name()).unwrap(),
        PedalModel::effect_id(hidden)
    );
    let problem = fit_everything(&m, &m2);
    let (fitted, _) = fit::fit(&m2, &problem, None).unwrap();
    let before = compare::compare(&model, &m, Drive::ClosedLoop, 0.0)
        .unwrap()
        .force
        .mae;
    let after = compare::compare(fitted.as_ref(), &m, Drive::ClosedLoop, 0.0)
        .unwrap()
        .force
        .mae;
    println!(
        "{hidden}: baseline MAE {before:.3} N, after fit {after:.3} N, noise floor {floor:.3} N, {}",
        top.explanation
    );
    assert!(after <= 0.5 * before, "{hidden}: {before} -> {after}");
    assert!(after <= 1.3 * floor, "{hidden}: {after} vs floor {floor}");
}

#[test]
fn hidden_spring_is_found_and_fitted() {
    check_detectable(Effect::Spring, &[("spring_stiffness", 150.0)]);
}

#[test]
fn hidden_friction_is_found_and_fitted() {
    check_detectable(Effect::Friction, &[("friction_force", 20.0)]);
}

#[test]
fn hidden_coil_lag_is_found_and_fitted() {
    check_detectable(Effect::CoilLag, &[("coil_inductance", 1.1)]);
}

#[test]
fn hidden_hysteresis_is_found_and_fitted() {
    check_detectable(Effect::Hysteresis, &[("hysteresis_weight", 0.08)]);
}

/// A fit handed the prediction and finite-difference columns at its start
/// (what a screening has) skips those simulations and is otherwise the same
/// fit, bit for bit: the joint refits of calibrate's later rounds rely on it.
#[test]
fn a_fit_from_known_columns_is_the_same_fit() {
    let (m, _) = data(
        "intermittent",
        &[Effect::Spring],
        &[("spring_stiffness", 150.0)],
        7,
    );
    let model = model_with(&as_built_without(&[]));
    let problem = fit_everything(&m, &model);
    let (_, plain) = fit::fit(&model, &problem, None).unwrap();
    let (prediction, lin) = fit::linearise(&model, &problem, None, None).unwrap();
    let columns = (problem.params.iter().enumerate())
        .map(|(k, &p)| (p, lin.jacobian.column(k).into_owned()))
        .collect();
    let known = fit::Known {
        prediction,
        columns,
    };
    let (_, reused) = fit::fit_from(&model, &problem, Some(known), None).unwrap();
    let np = problem.params.len();
    assert_eq!(reused.simulations, plain.simulations - 1 - np);
    assert_eq!(reused.cost_after.to_bits(), plain.cost_after.to_bits());
    for (a, b) in plain.params.iter().zip(&reused.params) {
        assert_eq!(a.value.to_bits(), b.value.to_bits(), "{}", a.name);
        assert_eq!(a.std_error.to_bits(), b.std_error.to_bits(), "{}", a.name);
    }
    assert!(
        plain.cost_after < 0.5 * plain.cost_before,
        "the fit did something"
    );
}

#[test]
fn weak_effects_are_not_claimed_wrongly() {
    // Viscous and inertia at their defaults are near the noise: the diagnosis
    // may miss them, and may find them only as themselves, at their value
    // (the inertia's 0.22 kg pedal mass is found at 0.23 ± 0.04 kg since issue 19).
    for hidden in [Effect::Viscous, Effect::Inertia] {
        let (mut m, _) = data("intermittent", &[hidden], &[], 3);
        let mut model = model_with(&as_built_without(&[hidden]));
        let o = prepared(&mut model, &mut m);
        let d = diagnose::diagnose(&model, &m, &o, None).unwrap();
        println!("{hidden}: {}", d.summary);
        for c in &d.ranking {
            println!("   {}", c.explanation);
        }
        for c in d.ranking.iter().filter(|c| c.significant) {
            assert_eq!(c.effect, hidden.name(), "{}", d.summary);
            let m = c.magnitude.as_ref().unwrap();
            let truth = SystemParams::default();
            let default = mrpedal::params::registry::find(m.name)
                .unwrap()
                .get(&truth)
                .unwrap();
            assert!((m.value / default - 1.0).abs() < 0.3, "{}", m.display());
        }
    }
}

#[test]
fn clean_data_nothing_significant() {
    let effects = [
        Effect::Friction,
        Effect::CoilLag,
        Effect::Hysteresis,
        Effect::Spring,
    ];
    let mut spec = SynthSpec::new("intermittent", effects.to_vec(), vec![]);
    spec.noise.seed = 11;
    let mut m = synthesize(&spec).unwrap();
    let mut model = model_with(&effects);
    let o = prepared(&mut model, &mut m);
    let d = diagnose::diagnose(&model, &m, &o, None).unwrap();
    for c in &d.ranking {
        println!("clean: {}", c.explanation);
    }
    assert!(d.ranking.iter().all(|c| !c.significant));
    assert!(
        d.summary.starts_with("nothing significant"),
        "{}",
        d.summary
    );
}

/// A pedal that never moves cannot show a missing spring, nor anything else:
/// its own verdict, "not excited", and no change claimed (issue 19: it was "at the noise").
#[test]
fn spring_on_a_pedal_that_never_moves_cannot_be_told() {
    let sc = mrpedal::scenario::ScenarioBuilder::new("rest", "pedal at rest")
        .hold(2.0)
        .build();
    let hidden = [Effect::Spring];
    let spec = SynthSpec::new("rest", as_built_without(&hidden), hidden.to_vec());
    let mut m = synthesize_scenario(&spec, &sc).unwrap();
    let mut model = model_with(&as_built_without(&hidden));
    let o = prepared(&mut model, &mut m);
    let d = diagnose::diagnose(&model, &m, &o, None).unwrap();
    assert_eq!(d.adequacy.verdict, Verdict::NotExcited, "{}", d.summary);
    assert!(d.ranking.iter().all(|c| !c.significant), "{}", d.summary);
    assert!(d.decision.is_none());
    assert!(
        d.summary.contains("does not excite the model"),
        "{}",
        d.summary
    );
}

#[test]
fn two_hidden_effects_found_in_two_rounds() {
    let spring_and_hysteresis = (
        [Effect::Spring, Effect::Hysteresis],
        [("spring_stiffness", 150.0), ("hysteresis_weight", 0.08)],
    );
    // On 60 s the spring alone fits 0 N/m (implausible) standing in for the
    // hysteresis: found as a pair.
    for (scenario, (hidden, truth)) in [
        ("intermittent", spring_and_hysteresis),
        ("long-intermittent", spring_and_hysteresis),
        (
            "intermittent",
            (
                [Effect::Friction, Effect::CoilLag],
                [("friction_force", 20.0), ("coil_inductance", 1.1)],
            ),
        ),
    ] {
        let (mut m, floor) = data(scenario, &hidden, &truth, 5);
        let mut model = model_with(&as_built_without(&hidden));
        let o = prepared(&mut model, &mut m);
        let cal = calibrate(&model, &m, None, &o, 4, None, |_| {}).unwrap();
        let mut found = cal.added.clone();
        found.sort();
        let mut want: Vec<String> = hidden.iter().map(|e| e.name().to_string()).collect();
        want.sort();
        for r in &cal.rounds {
            println!(
                "{:?}: round {} {:?} MAE {:.3}",
                want, r.round, r.added, r.mae_force
            );
        }
        assert_eq!(found, want);
        // One per round, or both in one round as a pair when neither alone is
        // significant: a missing spring's preload (docs/model.md §4) masks the
        // missing hysteresis.
        let rounds = cal.rounds.len();
        assert!(
            rounds == 3 || (rounds == 2 && cal.added.len() == 2),
            "{rounds} rounds"
        );
        let maes: Vec<f64> = cal.rounds.iter().map(|r| r.mae_force).collect();
        assert!(maes.windows(2).all(|w| w[1] < w[0]), "{maes:?}");
        assert!(maes[rounds - 1] <= 1.3 * floor, "{maes:?} vs floor {floor}");
    }
}

/// An encoder's zero offset larger than a millimetre: on the stop the model
/// pedal rests below its travel, so the cost is flat on one side of the
/// truth and Levenberg–Marquardt from 0 stalls short of it (issue 19: −1.7 mm
/// fitted as −0.2 mm, "unexplained"). The coarse start on the offset's
/// plausible range reaches it; a smaller one the grid misses is left
/// unexplained, never put on another effect.
#[test]
fn an_encoder_offset_beyond_the_fits_reach_is_found() {
    for (offset, found) in [
        (-1.7e-3, true),
        (1.3e-3, true),
        (-2.5e-3, true),
        (-1.1e-3, false),
    ] {
        let truth = [("sensor_displacement_offset", offset)];
        let (mut m, _) = data("ramp-medium", &[], &truth, 3);
        let mut model = model_with(&as_built_without(&[]));
        let o = prepared(&mut model, &mut m);
        let cal = calibrate(&model, &m, None, &o, 3, None, |_| {}).unwrap();
        let summary = &cal.rounds.last().unwrap().why;
        if found {
            assert_eq!(
                cal.added,
                ["sensor_displacement_offset"],
                "{offset}: {summary}"
            );
            let fitted = (cal.rounds[1].parameters.iter())
                .find(|p| p.name == "sensor_displacement_offset")
                .map_or(f64::NAN, |p| p.value);
            assert!(
                (fitted - offset).abs() <= 0.1 * offset.abs(),
                "{offset}: fitted {fitted}"
            );
        } else {
            assert!(
                cal.added.iter().all(|a| a == "sensor_displacement_offset"),
                "{offset}: {:?}",
                cal.added
            );
        }
    }
}

/// An open-loop replay of a record whose controller read a noisy current
/// sensor (the noise is in the loop, so the coil's true current responds to
/// it) misses the truth by more than the sensor noise, because the replay
/// can only follow the logged current, not the true one. What it misses by
/// is the least change a fit can claim, measured on the model's twin: it
/// must come out as the truth's own replay error (issue 19: a clean record
/// replayed open loop had the hysteresis weight refitted by a third to absorb
/// it, with the cost estimated from the noise alone at a seventh of it).
#[test]
fn an_open_loop_replay_claims_nothing_its_own_error_explains() {
    let effects = as_built_without(&[]);
    for (scenario, seed) in [("long-intermittent", 5), ("intermittent", 8)] {
        let mut spec = SynthSpec::new(scenario, effects.clone(), vec![]);
        spec.noise.seed = seed;
        spec.noise.friction_fluctuation = 0.0;
        let mut m = synthesize(&spec).unwrap();
        let mut model = model_with(&effects);
        let p = screen::prepare(
            &mut model,
            &mut m,
            Drive::OpenLoop,
            None,
            Default::default(),
        )
        .unwrap();
        let replay = p.weights.force_replay;
        let misfit = compare::compare(&model, &m, Drive::OpenLoop, 0.0)
            .unwrap()
            .force
            .rmse;
        let own = (misfit.powi(2) - p.weights.force_sigma.powi(2))
            .max(0.0)
            .sqrt();
        println!(
            "{scenario}: replay cost {replay:.3} N, the truth's own replay error {own:.3} N (RMSE {misfit:.3} N)"
        );
        assert!(
            (replay - own).abs() <= 0.3 * own.max(0.2),
            "{scenario}: the twin says {replay:.3} N, the truth's replay misses by {own:.3} N"
        );
        let o = Options {
            drive: Drive::OpenLoop,
            weights: Some(p.weights),
            ..Options::default()
        };
        let cal = calibrate(&model, &m, None, &o, 2, None, |_| {}).unwrap();
        let summary = &cal.rounds.last().unwrap().why;
        assert!(
            cal.added.is_empty(),
            "{scenario}: {:?}: {summary}",
            cal.added
        );
        assert_eq!(
            cal.rounds.len(),
            1,
            "{scenario}: a round was kept: {summary}"
        );
    }
}
