//! The paper's experiments in simulation (Section 2.4, Section 4), with the
//! paper's numbers beside them (docs/model.md §11).
//!
//! Runs are noise-free (the virtual rig's sensor noise off) so the figures
//! show the physics and the controllers, not a random draw; the encoder is
//! quantized as on the rig. Two emergency runs differ by the driver's
//! run-to-run variation (seeded), as the paper's runs I and II do.

use serde::Serialize;

use crate::controller::ControllerMode;
use crate::params::SystemParams;
use crate::params::registry::ParamValue;
use crate::scenario::{self, Phase, Scenario};
use crate::sim::{self, Recording, RunOptions};
use crate::vehicle::{FlywheelBench, VehicleKind};

/// The paper's figures (docs/model.md §11).
mod document;

pub use document::PaperDocument;

pub mod paper {
    pub const FORCE_AT_0A: f64 = 16.0;
    pub const FORCE_AT_1_1A: f64 = 552.0;
    /// Force-tracking MAE, N, at low / medium / high pedal velocity (Fig. 12).
    pub const MAE_OPEN_LOOP: [f64; 3] = [17.19, 19.90, 30.49];
    pub const MAE_RTZRC: [f64; 3] = [8.19, 8.90, 10.49];
    /// Current difference, A (Fig. 13(b)): RTZRC within 0.04 A, MAE < 0.016 A; PID MAE about 0.049 A.
    pub const RTZRC_CURRENT_MAX: f64 = 0.04;
    pub const RTZRC_CURRENT_MAE: f64 = 0.016;
    pub const PID_CURRENT_MAE: f64 = 0.049;
    /// Braking times, s (Fig. 16).
    pub const BRAKING_TIME_EMERGENCY: f64 = 5.5;
    pub const BRAKING_TIME_NORMAL: f64 = 6.8;
}

pub const VELOCITIES: [(&str, &str); 3] = [
    ("low", "ramp-low"),
    ("medium", "ramp-medium"),
    ("high", "ramp-high"),
];

/// Controllers compared in Fig. 12–13.
pub const COMPARED: [ControllerMode; 3] = [
    ControllerMode::OpenLoop,
    ControllerMode::Rtzrc,
    ControllerMode::Pid,
];

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct StaticCurves {
    /// Pedal force at 0 A for each pedal velocity `(m/s, N)` (Fig. 5(a)).
    pub force_at_0a_by_velocity: Vec<(f64, f64)>,
    pub force_at_0a: f64,
    pub force_at_1_1a: f64,
    /// Force against current, rising then falling 0 → 1.1 → 0 A: `(A, N)` (Fig. 5(c)).
    pub ascending: Vec<(f64, f64)>,
    pub descending: Vec<(f64, f64)>,
    /// Force at 0 A after returning from 0.4, 0.8, 1.1 A (Fig. 7): `(peak A, N)`.
    pub return_to_zero: Vec<(f64, f64)>,
}

#[derive(Clone, Copy, Debug, Serialize, schemars::JsonSchema)]
pub struct CurrentDifference {
    pub max: f64,
    pub mae: f64,
}

/// One run of the BPCC tracking experiment.
#[derive(Clone, Debug)]
pub struct TrackingRun {
    pub mode: ControllerMode,
    pub velocity: &'static str,
    pub recording: Recording,
    pub mae_force: f64,
    pub current_difference: CurrentDifference,
}

#[derive(Clone, Debug)]
pub struct BrakingRun {
    pub label: &'static str,
    pub recording: Recording,
    pub braking_time: f64,
}

#[derive(Clone, Debug)]
pub struct PaperResults {
    pub params: SystemParams,
    pub static_curves: StaticCurves,
    pub tracking: Vec<TrackingRun>,
    pub braking: Vec<BrakingRun>,
    pub intermittent: Recording,
    pub intermittent_mae: f64,
    pub stepped: Recording,
    pub emergency_max_speed_difference: f64,
    /// What RTZRC's force error is made of (docs/model.md §6).
    pub breakdown: Vec<BreakdownRow>,
    /// The learned-map mode against RTZRC.
    pub learned_map: LearnedMapResults,
    /// RTZRC, a searched PID and the learned map with the truth changed.
    pub robustness: Robustness,
}

/// Constant-velocity press with an imposed current profile (bench test).
fn bench_press(
    params: &SystemParams,
    scenario: &Scenario,
    current: std::sync::Arc<dyn Fn(f64) -> f64 + Send + Sync>,
) -> Recording {
    let mut options = RunOptions::new(*params);
    options.imposed_current = Some(current);
    sim::run(scenario, &options).expect("validated parameters")
}

const MM: f64 = 1e-3;

/// Fig. 5 and Fig. 7: static force–current behaviour with an imposed current.
pub fn static_curves(params: &SystemParams) -> StaticCurves {
    let by_velocity = force_at_0a_by_velocity(params);
    let (ascending, descending, force_at_1_1a) = current_cycle(params);
    StaticCurves {
        force_at_0a: by_velocity[0].1,
        force_at_0a_by_velocity: by_velocity,
        force_at_1_1a,
        ascending,
        descending,
        return_to_zero: return_to_zero_reads(params),
    }
}

/// Fig. 5(a): 0 A at several velocities, force averaged over 10–20 mm.
fn force_at_0a_by_velocity(params: &SystemParams) -> Vec<(f64, f64)> {
    [0.010, 0.050, 0.100, 0.200, 0.300, 0.500]
        .into_iter()
        .map(|v| {
            let s = scenario::ScenarioBuilder::new("static-0A", "")
                .start_at(5.0 * MM)
                .hold(0.1)
                .move_to(25.0 * MM, v)
                .build();
            let rec = bench_press(params, &s, std::sync::Arc::new(|_| 0.0));
            (v, mean_force_between(&rec, 10.0 * MM, 20.0 * MM))
        })
        .collect()
}

/// Current–force pairs of one press.
type Branch = Vec<(f64, f64)>;

/// Fig. 5(c): 0 → 1.1 → 0 A over 2 s while pressing at 10 mm/s from 5 mm:
/// the ascending and descending branches and the force at the peak current.
fn current_cycle(params: &SystemParams) -> (Branch, Branch, f64) {
    let s = scenario::ScenarioBuilder::new("static-cycle", "")
        .start_at(5.0 * MM)
        .hold(0.1)
        .move_to(30.0 * MM, 0.010)
        .build();
    let start = 0.1 + 0.3; // pressing, pre-yield developed (3 mm travelled)
    let triangle = move |t: f64| {
        let u = t - start;
        if u <= 0.0 {
            0.0
        } else if u <= 1.0 {
            1.1 * u
        } else if u <= 2.0 {
            1.1 * (2.0 - u)
        } else {
            0.0
        }
    };
    let rec = bench_press(params, &s, std::sync::Arc::new(triangle));
    let mut ascending = Vec::new();
    let mut descending = Vec::new();
    let mut peak = (0.0, 0.0);
    for sample in &rec.samples {
        let u = sample.outputs.time - start;
        let pair = (sample.outputs.true_coil_current, sample.outputs.pedal_force);
        if pair.0 > peak.0 {
            peak = pair;
        }
        if (0.0..1.0).contains(&u) {
            ascending.push(pair);
        } else if (1.0..=2.0).contains(&u) {
            descending.push(pair);
        }
    }
    (ascending, descending, peak.1)
}

/// Fig. 7: 0 → 0.4 → 0 → 0.8 → 0 → 1.1 → 0 A, one press stroke per cycle
/// from 3 mm, read at 0 A at 20 mm each time (same spring force).
fn return_to_zero_reads(params: &SystemParams) -> Vec<(f64, f64)> {
    let mut return_to_zero = Vec::new();
    let stroke = scenario::ScenarioBuilder::new("static-rtz", "")
        .start_at(3.0 * MM)
        .hold(0.05)
        .move_to(20.0 * MM, 0.010)
        .move_to(3.0 * MM, 0.050)
        .build();
    let mut system = crate::system::PedalSystem::new(*params, 0.0).expect("validated");
    let step = sim::DEFAULT_STEP;
    for peak in [0.4, 0.8, 1.1] {
        let steps = (stroke.duration() / step).round() as usize;
        let mut read = f64::NAN;
        for k in 0..=steps {
            let t = k as f64 * step;
            system.set_pedal_displacement(stroke.displacement(t));
            // Current cycle within the first 1.2 s of pressing (3 → 15 mm).
            let u = (t - 0.1) / 0.5;
            let current = if (0.0..1.0).contains(&u) {
                peak * u
            } else if (1.0..2.0).contains(&u) {
                peak * (2.0 - u)
            } else {
                0.0
            };
            system.set_coil_drive(crate::system::CoilDrive::Current(current));
            let o = system.outputs();
            if read.is_nan() && o.pedal_displacement >= 20.0 * MM - 1e-9 {
                read = o.pedal_force;
            }
            if k < steps {
                system.do_step(step);
            }
        }
        return_to_zero.push((peak, read));
    }
    return_to_zero
}

fn mean_force_between(rec: &Recording, from: f64, to: f64) -> f64 {
    let values: Vec<f64> = rec
        .samples
        .iter()
        .filter(|s| {
            (from..=to).contains(&s.outputs.pedal_displacement) && s.phase == Phase::Pressing
        })
        .map(|s| s.outputs.pedal_force)
        .collect();
    values.iter().sum::<f64>() / values.len() as f64
}

/// One BPCC tracking run: a ramp scenario with a controller mode.
pub fn tracking_run(
    params: &SystemParams,
    mode: ControllerMode,
    velocity: &'static str,
    step: f64,
) -> TrackingRun {
    let name = VELOCITIES
        .iter()
        .find(|(v, _)| *v == velocity)
        .map(|(_, n)| *n)
        .expect("known velocity");
    let scenario = scenario::by_name(name, 0).expect("known scenario");
    let mut p = *params;
    p.controller.mode = mode;
    let mut options = RunOptions::new(p);
    options.step = step;
    let recording = sim::run(&scenario, &options).expect("validated parameters");
    let mae_force = recording.force_tracking_mae(&p);
    let (max, mae) = recording.current_difference();
    TrackingRun {
        mode,
        velocity,
        recording,
        mae_force,
        current_difference: CurrentDifference { max, mae },
    }
}

/// A braking run on the flywheel bench.
pub fn braking_run(
    params: &SystemParams,
    name: &str,
    seed: u64,
    label: &'static str,
) -> BrakingRun {
    let scenario = scenario::by_name(name, seed).expect("known scenario");
    let mut options = RunOptions::new(*params);
    options.vehicle = Some(VehicleKind::Bench(FlywheelBench::default()));
    let recording = sim::run(&scenario, &options).expect("validated parameters");
    let braking_time = recording.braking_time().unwrap_or(f64::NAN);
    BrakingRun {
        label,
        recording,
        braking_time,
    }
}

/// Everything `mrpedal paper` shows.
pub fn run_all(params: &SystemParams) -> PaperResults {
    let static_curves = static_curves(params);
    let mut tracking = Vec::new();
    for mode in ControllerMode::ALL {
        for (velocity, _) in VELOCITIES {
            tracking.push(if mode.learns_across_presses() {
                trained_tracking_run(params, mode, velocity)
            } else {
                tracking_run(params, mode, velocity, sim::DEFAULT_STEP)
            });
        }
    }
    let braking = vec![
        braking_run(params, "emergency", 1, "emergency I"),
        braking_run(params, "emergency", 2, "emergency II"),
        braking_run(params, "normal", 1, "normal III"),
    ];
    let emergency_max_speed_difference = braking[0]
        .recording
        .samples
        .iter()
        .zip(&braking[1].recording.samples)
        .map(|(a, b)| (a.vehicle_speed - b.vehicle_speed).abs())
        .fold(0.0, f64::max);
    let intermittent_scenario = scenario::by_name("intermittent", 0).expect("known");
    let intermittent =
        sim::run(&intermittent_scenario, &RunOptions::new(*params)).expect("validated");
    let intermittent_mae = intermittent.force_tracking_mae(params);
    let stepped_scenario = scenario::by_name("stepped", 0).expect("known");
    let mut options = RunOptions::new(*params);
    options.vehicle = Some(VehicleKind::Bench(FlywheelBench::default()));
    let stepped = sim::run(&stepped_scenario, &options).expect("validated");
    PaperResults {
        params: *params,
        static_curves,
        tracking,
        braking,
        intermittent,
        intermittent_mae,
        stepped,
        emergency_max_speed_difference,
        breakdown: breakdown(params),
        learned_map: learned_map_results(params),
        robustness: robustness(params),
    }
}

impl PaperResults {
    pub fn tracking(&self, mode: ControllerMode, velocity: &str) -> &TrackingRun {
        self.tracking
            .iter()
            .find(|r| r.mode == mode && r.velocity == velocity)
            .expect("every mode and velocity is run")
    }

    /// Current difference pooled over the three velocities: worst max, mean MAE.
    pub fn pooled_current_difference(&self, mode: ControllerMode) -> CurrentDifference {
        let runs: Vec<_> = self.tracking.iter().filter(|r| r.mode == mode).collect();
        CurrentDifference {
            max: runs
                .iter()
                .map(|r| r.current_difference.max)
                .fold(0.0, f64::max),
            mae: runs.iter().map(|r| r.current_difference.mae).sum::<f64>() / runs.len() as f64,
        }
    }

    /// RTZRC's force MAE on scored scenario `k` of [`SCORED`] in a fresh
    /// run (the figure `paper` compares with the paper's), N.
    pub fn rtzrc_fresh(&self, k: usize) -> f64 {
        match VELOCITIES.get(k) {
            Some((v, _)) => self.tracking(ControllerMode::Rtzrc, v).mae_force,
            None => self.intermittent_mae,
        }
    }

    pub fn braking_time(&self, label: &str) -> f64 {
        self.braking
            .iter()
            .find(|b| b.label == label)
            .map(|b| b.braking_time)
            .unwrap_or(f64::NAN)
    }
}

// ---------------------------------------------------------------------------
// What RTZRC's remaining force error is made of (docs/model.md §6): each
// cause switched off on its own.

/// The scenarios scored for the learned-map comparison: the three ramps and
/// intermittent braking (Fig. 14).
pub const SCORED: [&str; 4] = ["ramp-low", "ramp-medium", "ramp-high", "intermittent"];

/// Their keys in `paper --json` (the ramps' keys are those of `mae_force`).
pub const SCORED_KEYS: [&str; 4] = ["low", "medium", "high", "intermittent"];

/// A cause of RTZRC's remaining error that the breakdown switches off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// Nothing off: RTZRC as it runs.
    None,
    /// The inverse of Eq. 14 disagrees with the plant's static force–current map.
    StaticMap,
    /// The reference sampled every 20 ms and the duty held in between.
    SampleAndHold,
    /// The coil's L/R lag (Eq. 9).
    CoilLag,
    Spring,
    Friction,
    Hysteresis,
    EncoderQuantisation,
    /// The virtual rig's typical sensor noise and friction fluctuation (added, not removed).
    Noise,
}

impl Cause {
    pub const ALL: [Cause; 9] = [
        Cause::None,
        Cause::StaticMap,
        Cause::SampleAndHold,
        Cause::CoilLag,
        Cause::Spring,
        Cause::Friction,
        Cause::Hysteresis,
        Cause::EncoderQuantisation,
        Cause::Noise,
    ];

    /// The cause in a few words, as tables show it.
    pub fn name(self) -> &'static str {
        match self {
            Cause::None => "none",
            Cause::StaticMap => "static-map mismatch",
            Cause::SampleAndHold => "sampling and hold",
            Cause::CoilLag => "coil lag",
            Cause::Spring => "spring",
            Cause::Friction => "friction",
            Cause::Hysteresis => "hysteresis",
            Cause::EncoderQuantisation => "encoder quantisation",
            Cause::Noise => "noise (added)",
        }
    }

    /// How the model is changed to take the cause away.
    pub fn description(self) -> &'static str {
        match self {
            Cause::None => "RTZRC as it runs",
            Cause::StaticMap => {
                "Eq. 14 replaced by the plant's own static map at its present magnetic state"
            }
            Cause::SampleAndHold => {
                "control at every 1 ms sample instead of every 20 ms (tracking time 1 ms)"
            }
            Cause::CoilLag => "coil_lag off in the plant, nominal inductance ~0 in Eq. 12",
            Cause::Spring => "spring off in the plant",
            Cause::Friction => "friction off in the plant",
            Cause::Hysteresis => "hysteresis off in the plant",
            Cause::EncoderQuantisation => "ideal encoder",
            Cause::Noise => "typical rig noise switched on (the other rows are noise-free)",
        }
    }

    /// The model with the cause taken away (the static map is the run's business).
    fn apply(self, params: &mut SystemParams) {
        use crate::effects::Effect;
        let c = &mut params.controller;
        match self {
            Cause::None | Cause::StaticMap => {}
            Cause::SampleAndHold => {
                c.pwm_period = sim::DEFAULT_STEP;
                c.tracking_time = sim::DEFAULT_STEP;
            }
            Cause::CoilLag => {
                params.plant.effects.set(Effect::CoilLag, false);
                c.nominal_coil.inductance = 1.0e-6;
            }
            Cause::Spring => params.plant.effects.set(Effect::Spring, false),
            Cause::Friction => params.plant.effects.set(Effect::Friction, false),
            Cause::Hysteresis => params.plant.effects.set(Effect::Hysteresis, false),
            Cause::EncoderQuantisation => c.encoder_counts_per_rev = 0.0,
            Cause::Noise => params.noise = crate::params::RigNoise::typical(),
        }
    }
}

/// RTZRC's force error in one configuration of the breakdown.
#[derive(Clone, Copy, Debug, Serialize, schemars::JsonSchema)]
pub struct ErrorFigures {
    /// Force-tracking MAE on [`SCORED`] (30, 50, 80 mm/s, intermittent), N.
    pub mae: [f64; 4],
    /// Mean signed error F − BPCC on the 50 mm/s ramp over stages OA, AB, BC
    /// (0–20, 20–70, 70–120 mm, docs/model.md §7), N.
    pub bias_medium: [f64; 3],
}

#[derive(Clone, Copy, Debug, Serialize, schemars::JsonSchema)]
pub struct BreakdownRow {
    pub cause: Cause,
    /// The cause off in the full model, Eq. 14 kept.
    pub off_alone: ErrorFigures,
    /// The cause off with the static map exact as well (for `StaticMap`
    /// itself: the static map exact alone).
    pub off_with_exact_map: ErrorFigures,
}

/// What RTZRC's error is made of: each cause switched off on its own, with
/// Eq. 14 as it is and with the static map exact (docs/model.md §6).
pub fn breakdown(params: &SystemParams) -> Vec<BreakdownRow> {
    let mut base = *params;
    base.controller.mode = ControllerMode::Rtzrc;
    Cause::ALL
        .iter()
        .map(|&cause| {
            let mut p = base;
            cause.apply(&mut p);
            let figures = |exact_map: bool| {
                let runs = SCORED.map(|name| {
                    let s = scenario::by_name(name, 0).expect("known scenario");
                    breakdown_run(&p, &s, exact_map)
                });
                ErrorFigures {
                    mae: runs.map(|(mae, _)| mae),
                    bias_medium: runs[1].1,
                }
            };
            BreakdownRow {
                cause,
                off_alone: figures(cause == Cause::StaticMap),
                off_with_exact_map: figures(true),
            }
        })
        .collect()
}

/// One run for the breakdown: `(MAE, bias over OA/AB/BC)`.
///
/// The loop is `PedalSystem`'s for 1 ms steps on the control grid, written
/// out on the plant, the rig and the controller, because the exact map
/// needs the plant's state at each update, which no controller has: it is
/// an experiment, not a controller mode. Without it the run is `sim::run`'s
/// to the last bit, noise included (tested).
pub fn breakdown_run(
    params: &SystemParams,
    scenario: &Scenario,
    exact_map: bool,
) -> (f64, [f64; 3]) {
    let mut plant = crate::plant::Plant::new(params.plant);
    let mut rig = crate::rig::Rig::new(params.noise);
    let mut controller = crate::controller::Controller::new(params.controller);
    let bpcc = crate::controller::Bpcc::new(params.controller.bpcc);
    let (arm, period) = (
        params.plant.kinematics.pedal_arm,
        params.controller.pwm_period,
    );
    let step = sim::DEFAULT_STEP;
    let steps = (scenario.duration() / step).round() as usize;
    let (mut time, mut input_time, mut next_control, mut duty) = (0.0, 0.0, 0u64, 0.0);
    let mut score = TrackingScore::default();
    for k in 0..=steps {
        let s = scenario.displacement(k as f64 * step);
        if time > input_time {
            plant.move_to(s, time - input_time);
        } else {
            plant.state.displacement = s;
        }
        input_time = time;
        // The rig's draws in PedalSystem::settle's order: current, then force.
        let current = rig.current_reading(plant.state.current);
        let force = rig.force_reading(plant.pedal_force());
        if next_control as f64 * period <= time + 1e-9 * period {
            let encoder = controller.encoder(plant.state.displacement, arm);
            let out = controller.update(encoder, current, None);
            duty = if exact_map {
                let target = if out.rtz_active {
                    exact_static_current(&plant, out.reference_force)
                } else {
                    0.0
                };
                let command = crate::controller::eq12_command(&controller.params, target, current);
                crate::controller::free_duty(&controller.params, command).clamp(0.0, 1.0)
            } else {
                out.duty
            };
            next_control += 1;
        }
        if scenario.phase(k as f64 * step) == Phase::Pressing {
            let s = plant.state.displacement;
            score.add(s, force - bpcc.force(s));
        }
        let end = crate::system::step_end(time, step, period);
        plant.friction_scale = rig.friction_scale(end - time);
        plant.drive_duty(duty, end - time);
        time = end;
    }
    score.figures()
}

/// Absolute and signed force errors over the pressing samples of a run.
#[derive(Default)]
struct TrackingScore {
    sum: f64,
    n: usize,
    bias: [(f64, usize); 3],
}

impl TrackingScore {
    fn add(&mut self, displacement: f64, error: f64) {
        self.sum += error.abs();
        self.n += 1;
        // BPCC stages OA, AB, BC (docs/model.md §7).
        let stage = if displacement < 0.020 {
            0
        } else if displacement < 0.070 {
            1
        } else {
            2
        };
        self.bias[stage].0 += error;
        self.bias[stage].1 += 1;
    }

    fn figures(&self) -> (f64, [f64; 3]) {
        (
            self.sum / self.n as f64,
            self.bias.map(|(s, n)| s / n.max(1) as f64),
        )
    }
}

/// The plant's static force while pressing with coil current `current`
/// reached straight from its present one: pre-yield and friction fully
/// developed, no viscous or inertial part, the hysteresis state moved along
/// by the Duhem law (docs/model.md §2–§4), N.
pub fn static_pressing_force(plant: &crate::plant::Plant, current: f64) -> f64 {
    let mut p = *plant;
    p.state.preyield = 1.0;
    p.state.friction_state = 1.0;
    p.state.engaged = true;
    p.friction_scale = 1.0;
    p.drive_current(current, 0.0);
    let f = p.force_breakdown();
    // What the pedal side exerts, whether or not the end stop still carries
    // part of it (docs/model.md §1): the stop's share does not depend on the current.
    let share = p.foot_share();
    if share > 0.0 {
        (f.damper + f.friction + f.spring) / share
    } else {
        0.0
    }
}

/// The coil current at which the plant's static pressing force is `force`
/// (bisection; the static force rises with the current), A.
pub fn exact_static_current(plant: &crate::plant::Plant, force: f64) -> f64 {
    let coil = &plant.params.coil;
    let (mut lo, mut hi) = (0.0, coil.supply_voltage / coil.resistance);
    // On the stop, or already there at 0 A: nothing to aim for.
    if plant.foot_share() == 0.0 || static_pressing_force(plant, lo) >= force {
        return 0.0;
    }
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if static_pressing_force(plant, mid) < force {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

// ---------------------------------------------------------------------------
// The learned-map mode against RTZRC (docs/model.md §6): trained on presses
// other than the scored ones, learning frozen while scored.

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
    let recording = record(&mut system, scored, vehicle, start as f64 * step);
    (recording, system)
}

/// Steps to the communication point `time`, as a master does that keeps
/// its own time `k·h`: a minute of 1 ms steps summed would drift past the
/// tolerance of the control grid (docs/model.md §6, Timing).
fn step_to(system: &mut crate::system::PedalSystem, time: f64) {
    system.do_step(time - system.time());
}

/// Records `scenario` on `system` from its present state, times shifted by `offset`.
fn record(
    system: &mut crate::system::PedalSystem,
    scenario: &Scenario,
    vehicle: Option<VehicleKind>,
    offset: f64,
) -> Recording {
    let step = sim::DEFAULT_STEP;
    let steps = (scenario.duration() / step).round() as usize;
    let period = system.params().controller.pwm_period;
    let mut vehicle = match (vehicle, scenario.initial_speed) {
        (Some(kind), Some(speed)) => Some(crate::vehicle::Vehicle::new(
            kind,
            crate::vehicle::MrBrake::default(),
            speed,
        )),
        _ => None,
    };
    let mut samples = Vec::with_capacity(steps + 1);
    let mut updates_before = 0u64;
    for k in 0..=steps {
        let t = k as f64 * step;
        system.set_pedal_displacement(scenario.displacement(t));
        let mut outputs = system.outputs();
        outputs.time -= offset;
        // As sim::run counts them: the scored scenario starts on the grid.
        let updates = ((t / period) + 1e-9).floor() as u64 + 1;
        let control_update = updates != updates_before;
        updates_before = updates;
        let (brake_torque, vehicle_speed) = vehicle
            .as_ref()
            .map(|v| (v.brake_torque, v.speed))
            .unwrap_or((0.0, 0.0));
        samples.push(sim::Sample {
            outputs,
            phase: scenario.phase(t),
            control_update,
            brake_torque,
            vehicle_speed,
        });
        if k < steps {
            step_to(system, offset + (k + 1) as f64 * step);
            if let Some(v) = vehicle.as_mut() {
                v.advance(outputs.brake_demand, step);
            }
        }
    }
    Recording {
        scenario: scenario.name.clone(),
        samples,
        has_vehicle: vehicle.is_some(),
    }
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
fn trained_tracking_run(
    params: &SystemParams,
    mode: ControllerMode,
    velocity: &'static str,
) -> TrackingRun {
    let name = VELOCITIES
        .iter()
        .find(|(v, _)| *v == velocity)
        .map(|(_, n)| *n)
        .expect("known velocity");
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

// ---------------------------------------------------------------------------
// Robustness (docs/model.md §6): the truth changed, the controllers not told;
// RTZRC, a PID tuned by search and the learned map.

/// A change of the truth the controller is not told of.
pub type TruthChange = fn(&mut SystemParams);

/// The robustness cases: name and change of the plant (or rig).
pub const ROBUSTNESS: [(&str, TruthChange); 7] = [
    ("coil 40 K warm", |p| {
        p.plant.effects.set(crate::effects::Effect::Thermal, true);
        p.plant.thermal.initial_temperature_rise = 40.0;
    }),
    ("coil inductance +30 %", |p| p.plant.coil.inductance *= 1.3),
    ("hysteresis weight x 2", |p| {
        p.plant.hysteresis.weight *= 2.0
    }),
    ("spring x 2", |p| p.plant.spring.stiffness *= 2.0),
    ("friction x 1.5", |p| p.plant.friction.force *= 1.5),
    ("supply voltage -10 %", |p| {
        p.plant.coil.supply_voltage *= 0.9
    }),
    ("typical sensor noise", |p| {
        p.noise = crate::params::RigNoise::typical()
    }),
];

/// The force MAE of RTZRC, the searched PID and the learned map in one case,
/// on each of [`SCORED`], each after the same training drive, N.
#[derive(Clone, Copy, Debug, Serialize, schemars::JsonSchema)]
pub struct RobustnessRow {
    pub case: &'static str,
    pub rtzrc: [f64; 4],
    pub pid: [f64; 4],
    pub learned_map: [f64; 4],
}

impl RobustnessRow {
    /// `(RTZRC, PID, learned map)` averaged over the scored scenarios, N.
    pub fn means(&self) -> (f64, f64, f64) {
        let mean = |x: &[f64; 4]| x.iter().sum::<f64>() / 4.0;
        (mean(&self.rtzrc), mean(&self.pid), mean(&self.learned_map))
    }
}

/// One robustness case (`change` applied to `params`), all three controllers.
pub fn robustness_row(
    params: &SystemParams,
    pid: crate::params::PidGains,
    case: &'static str,
    change: TruthChange,
) -> RobustnessRow {
    let mut p = *params;
    p.controller.pid = pid;
    change(&mut p);
    let scores = |mode| SCORED.map(|name| scored_run(&p, mode, name).mae_force);
    RobustnessRow {
        case,
        rtzrc: scores(ControllerMode::Rtzrc),
        pid: scores(ControllerMode::Pid),
        learned_map: scores(ControllerMode::RtzrcLearnedMap),
    }
}

/// The PID gains [`tuned_pid`] searches, in its order.
pub fn pid_grid() -> Vec<crate::params::PidGains> {
    let mut grid = Vec::new();
    for kp in [0.5, 1.0, 2.0, 4.0, 8.0] {
        for ki in [10.0, 20.0, 40.0, 80.0, 160.0] {
            for kd in [0.0, 0.002] {
                grid.push(crate::params::PidGains { kp, ki, kd });
            }
        }
    }
    grid
}

/// PID gains tuned by a grid search on the nominal model: the lowest mean
/// force MAE over [`SCORED`] (fresh runs), as an external tool would tune
/// them; the runs go through the batch engine, on all cores.
pub fn tuned_pid(params: &SystemParams) -> crate::params::PidGains {
    let grid = pid_grid();
    let runs: Vec<crate::batch::Run> = (grid.iter())
        .flat_map(|&pid| {
            let mut p = *params;
            p.controller.mode = ControllerMode::Pid;
            p.controller.pid = pid;
            SCORED.map(|name| crate::batch::Run {
                scenario: scenario::by_name(name, 0).expect("known scenario"),
                options: RunOptions::new(p),
            })
        })
        .collect();
    let rows = crate::batch::evaluate_all(&runs, None);
    let mut best = (f64::INFINITY, params.controller.pid);
    for (pid, figures) in grid.iter().zip(rows.chunks(SCORED.len())) {
        let mae: f64 = figures.iter().map(|f| f.mae_force).sum();
        if mae < best.0 {
            best = (mae, *pid);
        }
    }
    best.1
}

/// The robustness cases by parameter name: each [`ROBUSTNESS`] change as
/// the parameters whose values it changes from the defaults, for tools
/// that name parameters (the Python package's studies).
pub fn robustness_params() -> Vec<(&'static str, Vec<(&'static str, ParamValue)>)> {
    let nominal = SystemParams::default();
    (ROBUSTNESS.iter())
        .map(|&(case, change)| {
            let mut changed = nominal;
            change(&mut changed);
            let params = (crate::params::registry::registry().iter())
                .filter(|p| p.value(&changed) != p.value(&nominal))
                .map(|p| (p.name.as_str(), p.value(&changed)))
                .collect();
            (case, params)
        })
        .collect()
}

/// The robustness comparison: the searched PID gains, the nominal model and the cases.
#[derive(Clone, Debug)]
pub struct Robustness {
    pub pid: crate::params::PidGains,
    pub nominal: RobustnessRow,
    pub cases: Vec<RobustnessRow>,
}

impl Robustness {
    /// Mean over the cases of each case's reduction of the mean MAE against RTZRC, 1.
    pub fn mean_reduction(&self) -> f64 {
        let n = self.cases.len() as f64;
        self.cases
            .iter()
            .map(|r| {
                let (rtzrc, _, learned) = r.means();
                1.0 - learned / rtzrc
            })
            .sum::<f64>()
            / n
    }
}

/// RTZRC, the searched PID and the learned map in every robustness case.
pub fn robustness(params: &SystemParams) -> Robustness {
    let pid = tuned_pid(params);
    Robustness {
        pid,
        nominal: robustness_row(params, pid, "nominal", |_| {}),
        cases: ROBUSTNESS
            .iter()
            .map(|&(case, change)| robustness_row(params, pid, case, change))
            .collect(),
    }
}
