//! The paper's own experiments (Section 2.4, Section 4, docs/model.md §11):
//! the static curves of the bench tests, BPCC tracking of each controller
//! mode, braking on the flywheel bench, and everything `mrpedal paper`
//! shows, with the paper's numbers.

use serde::Serialize;

use super::breakdown::{BreakdownRow, breakdown};
use super::learned_map::{LearnedMapResults, learned_map_results, trained_tracking_run};
use super::robustness::{Robustness, robustness};
use super::{BrakingRun, CurrentDifference, TrackingRun, VELOCITIES, ramp_of};
use crate::controller::ControllerMode;
use crate::params::SystemParams;
use crate::scenario::{self, Phase, Scenario};
use crate::sim::{self, Recording, RunOptions};
use crate::vehicle::{FlywheelBench, VehicleKind};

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
    let name = ramp_of(velocity);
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
