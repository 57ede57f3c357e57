//! The learned-map mode against RTZRC (docs/model.md §6): trained on presses
//! other than the scored ones, learning frozen while scored.

use super::{BrakingRun, CurrentDifference, SCORED, TrackingRun, ramp_of};
use crate::controller::ControllerMode;
use crate::params::SystemParams;
use crate::scenario::{self, Phase, Scenario};
use crate::sim::{self, Recording, RunOptions, step_to};
use crate::vehicle::{FlywheelBench, VehicleKind};

/// How often the training scenarios are driven before a scored one.
pub const TRAINING_ROUNDS: usize = 2;

/// The presses a learning mode trains on before `scored` is scored: the
/// other scored scenarios (never `scored` itself), [`TRAINING_ROUNDS`] times.
pub fn training_for(scored: &str) -> Vec<Scenario> {
    let mut out = Vec::new();
    for _ in 0..TRAINING_ROUNDS {
        for name in SCORED.iter().filter(|&&n| n != scored) {
            out.push(scenario::by_name(name, 0).expect("known scenario"));
        }
    }
    out
}

/// Presses in a list of scenarios: moves towards a larger displacement.
pub fn presses_in(scenarios: &[Scenario]) -> usize {
    let step = sim::DEFAULT_STEP;
    let mut presses = 0;
    for s in scenarios {
        let mut pressing = false;
        for k in 0..=(s.duration() / step).round() as usize {
            let now = s.phase(k as f64 * step) == Phase::Pressing;
            presses += usize::from(now && !pressing);
            pressing = now;
        }
    }
    presses
}

/// A run of `scored` on a system that has first driven `training` (pedal
/// resting at 0 in between, each scenario starting on the control grid).
/// Learning is frozen (`learned_map.rate` = 0) for the scored scenario, so
/// nothing it measures shapes its own score. The recording's times start at
/// 0 with the scored scenario.
pub fn run_after_training(
    params: &SystemParams,
    training: &[Scenario],
    scored: &Scenario,
    vehicle: Option<VehicleKind>,
) -> (Recording, crate::system::PedalSystem) {
    let mut system = crate::system::PedalSystem::new(*params, 0.0).expect("validated");
    let step = sim::DEFAULT_STEP;
    let period = params.controller.pwm_period;
    let per_period = (period / step).round().max(1.0) as usize;
    let mut steps_done = 0usize;
    for s in training {
        let steps = (s.duration() / step).round() as usize;
        // Rest until the next control instant, then the scenario.
        let start = steps_done.div_ceil(per_period) * per_period;
        for k in steps_done..start + steps {
            let t = k.saturating_sub(start) as f64 * step;
            system.set_pedal_displacement(if k < start { 0.0 } else { s.displacement(t) });
            step_to(&mut system, (k + 1) as f64 * step);
        }
        steps_done = start + steps;
    }
    let start = steps_done.div_ceil(per_period) * per_period;
    for k in steps_done..start {
        system.set_pedal_displacement(0.0);
        step_to(&mut system, (k + 1) as f64 * step);
    }
    let mut frozen = *params;
    frozen.controller.learned_map.rate = 0.0;
    system.set_params(frozen).expect("validated");
    let mut options = RunOptions::new(frozen);
    options.vehicle = vehicle;
    let recording = sim::record_on(&mut system, scored, &options, start as f64 * step);
    (recording, system)
}

/// One scored scenario after the training drive of [`training_for`].
#[derive(Clone, Debug)]
pub struct ScoredRun {
    pub mode: ControllerMode,
    pub scenario: &'static str,
    /// Presses driven before the scored scenario.
    pub presses_before: usize,
    /// Presses the learned map learned from (the others were in a sensor fallback).
    pub presses_learned: u32,
    /// Force sensor fallbacks and recoveries logged over training and scoring.
    pub sensor_events: u64,
    pub recording: Recording,
    pub mae_force: f64,
    pub current_difference: CurrentDifference,
}

/// `mode` on `scenario` (one of [`SCORED`]) after the presses of [`training_for`].
pub fn scored_run(
    params: &SystemParams,
    mode: ControllerMode,
    scenario: &'static str,
) -> ScoredRun {
    let mut p = *params;
    p.controller.mode = mode;
    let training = training_for(scenario);
    let scored = scenario::by_name(scenario, 0).expect("known scenario");
    let (recording, system) = run_after_training(&p, &training, &scored, None);
    let map = system.controller().learned_map();
    let (max, mae) = recording.current_difference();
    ScoredRun {
        mode,
        scenario,
        presses_before: presses_in(&training),
        presses_learned: map.presses_learned(),
        sensor_events: map.events_written(),
        mae_force: recording.force_tracking_mae(&p),
        current_difference: CurrentDifference { max, mae },
        recording,
    }
}

/// A Fig. 12 run of a learning mode: scored after training on other presses.
pub(super) fn trained_tracking_run(
    params: &SystemParams,
    mode: ControllerMode,
    velocity: &'static str,
) -> TrackingRun {
    let name = ramp_of(velocity);
    let run = scored_run(params, mode, name);
    TrackingRun {
        mode,
        velocity,
        recording: run.recording,
        mae_force: run.mae_force,
        current_difference: run.current_difference,
    }
}

/// The learned-map mode against RTZRC on the scored scenarios and the bench.
#[derive(Clone, Debug)]
pub struct LearnedMapResults {
    /// The learned map on each of [`SCORED`], after its training drive.
    pub learned: Vec<ScoredRun>,
    /// RTZRC on the same scored presses after the same drive.
    pub rtzrc: Vec<ScoredRun>,
    /// Braking on the bench with the learned map after a training drive.
    pub braking: Vec<BrakingRun>,
}

/// The learned-map mode's braking runs: the bench scenarios after training.
fn learned_braking(params: &SystemParams) -> Vec<BrakingRun> {
    let mut p = *params;
    p.controller.mode = ControllerMode::RtzrcLearnedMap;
    let training = training_for("");
    [
        ("emergency", 1, "emergency I"),
        ("emergency", 2, "emergency II"),
        ("normal", 1, "normal III"),
    ]
    .map(|(name, seed, label)| {
        let s = scenario::by_name(name, seed).expect("known scenario");
        let bench = Some(VehicleKind::Bench(FlywheelBench::default()));
        let (recording, _) = run_after_training(&p, &training, &s, bench);
        BrakingRun {
            label,
            braking_time: recording.braking_time().unwrap_or(f64::NAN),
            recording,
        }
    })
    .into()
}

pub fn learned_map_results(params: &SystemParams) -> LearnedMapResults {
    let runs = |mode| SCORED.map(|name| scored_run(params, mode, name)).to_vec();
    LearnedMapResults {
        learned: runs(ControllerMode::RtzrcLearnedMap),
        rtzrc: runs(ControllerMode::Rtzrc),
        braking: learned_braking(params),
    }
}

impl LearnedMapResults {}
