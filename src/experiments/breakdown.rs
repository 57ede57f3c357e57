//! What RTZRC's remaining force error is made of (docs/model.md §6): each
//! cause switched off on its own.

use serde::Serialize;

use super::SCORED;
use crate::controller::ControllerMode;
use crate::params::SystemParams;
use crate::scenario::{self, Phase, Scenario};
use crate::sim;

// Its name is the cause in a few words, as tables show it, its description
// how the model is changed to take it away; in JSON it is the snake_case of
// the variant (the doc line below is the schema's description).
crate::catalogue! {
    /// A cause of RTZRC's remaining error that the breakdown switches off.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
    #[serde(rename_all = "snake_case")]
    pub enum Cause {
        /// Nothing off: RTZRC as it runs.
        None = "none": "RTZRC as it runs",
        /// The inverse of Eq. 14 disagrees with the plant's static force–current map.
        StaticMap = "static-map mismatch":
            "Eq. 14 replaced by the plant's own static map at its present magnetic state",
        /// The reference sampled every 20 ms and the duty held in between.
        SampleAndHold = "sampling and hold":
            "control at every 1 ms sample instead of every 20 ms (tracking time 1 ms)",
        /// The coil's L/R lag (Eq. 9).
        CoilLag = "coil lag": "coil_lag off in the plant, nominal inductance ~0 in Eq. 12",
        Spring = "spring": "spring off in the plant",
        Friction = "friction": "friction off in the plant",
        Hysteresis = "hysteresis": "hysteresis off in the plant",
        EncoderQuantisation = "encoder quantisation": "ideal encoder",
        /// The virtual rig's typical sensor noise and friction fluctuation (added, not removed).
        Noise = "noise (added)": "typical rig noise switched on (the other rows are noise-free)",
    }
}

impl Cause {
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
