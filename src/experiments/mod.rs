//! The paper's experiments in simulation (Section 2.4, Section 4), with the
//! paper's numbers beside them (docs/model.md §11), one subject a file:
//! `paper.rs` the paper's own figures, `breakdown.rs` what RTZRC's remaining
//! error is made of, `learned_map.rs` the learned-map mode against RTZRC,
//! `robustness.rs` the controllers with the truth changed. Here what they share.
//!
//! Runs are noise-free (the virtual rig's sensor noise off) so the figures
//! show the physics and the controllers, not a random draw; the encoder is
//! quantized as on the rig. Two emergency runs differ by the driver's
//! run-to-run variation (seeded), as the paper's runs I and II do.

use serde::Serialize;

use crate::controller::ControllerMode;
use crate::sim::Recording;

pub mod breakdown;
/// The paper's figures (docs/model.md §11).
mod document;
pub mod learned_map;
pub mod paper;
pub mod robustness;

pub use breakdown::{
    BreakdownRow, Cause, ErrorFigures, breakdown, breakdown_run, exact_static_current,
    static_pressing_force,
};
pub use document::PaperDocument;
pub use learned_map::{
    LearnedMapResults, ScoredRun, TRAINING_ROUNDS, learned_map_results, presses_in,
    run_after_training, scored_run, training_for,
};
pub use paper::{PaperResults, StaticCurves, braking_run, run_all, static_curves, tracking_run};
pub use robustness::{
    ROBUSTNESS, Robustness, RobustnessRow, TruthChange, pid_grid, robustness, robustness_params,
    robustness_row, tuned_pid,
};

pub const VELOCITIES: [(&str, &str); 3] = [
    ("low", "ramp-low"),
    ("medium", "ramp-medium"),
    ("high", "ramp-high"),
];

/// The ramp scenario of a velocity of [`VELOCITIES`].
fn ramp_of(velocity: &str) -> &'static str {
    (VELOCITIES.iter())
        .find(|(v, _)| *v == velocity)
        .map(|(_, name)| *name)
        .expect("known velocity")
}

/// Controllers compared in Fig. 12–13.
pub const COMPARED: [ControllerMode; 3] = [
    ControllerMode::OpenLoop,
    ControllerMode::Rtzrc,
    ControllerMode::Pid,
];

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

/// The scenarios scored for the learned-map comparison: the three ramps and
/// intermittent braking (Fig. 14).
pub const SCORED: [&str; 4] = ["ramp-low", "ramp-medium", "ramp-high", "intermittent"];

/// Their keys in `paper --json` (the ramps' keys are those of `mae_force`).
pub const SCORED_KEYS: [&str; 4] = ["low", "medium", "high", "intermittent"];
