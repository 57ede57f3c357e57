//! `mrpedal paper --json`: the results as typed JSON, SI units (N, A, s, m/s).

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::Serialize;

use super::{
    BreakdownRow, Cause, CurrentDifference, ErrorFigures, LearnedMapResults, PaperResults,
    Robustness, RobustnessRow, SCORED_KEYS, TRAINING_ROUNDS, VELOCITIES, paper,
};
use crate::controller::ControllerMode;
use crate::{scenario, sim};

/// A figure per velocity (`low`, `medium`, `high`) or per scored scenario
/// (those and `intermittent`).
pub type ByKey = BTreeMap<&'static str, f64>;

/// A figure per controller mode, by its name.
pub type ByMode<T> = BTreeMap<&'static str, T>;

fn scored(values: [f64; 4]) -> ByKey {
    SCORED_KEYS.into_iter().zip(values).collect()
}

/// The static characteristic (Fig. 5 bench tests), N.
#[derive(Serialize, JsonSchema)]
pub struct Static {
    #[serde(rename = "force_at_0A")]
    pub force_at_0a: f64,
    #[serde(rename = "force_at_1_1A")]
    pub force_at_1_1a: f64,
    #[serde(rename = "force_at_0A_by_velocity")]
    pub force_at_0a_by_velocity: Vec<VelocityForce>,
    pub return_to_zero: Vec<PeakForce>,
}

#[derive(Serialize, JsonSchema)]
pub struct VelocityForce {
    /// Pedal velocity, m/s.
    pub velocity: f64,
    pub force: f64,
}

#[derive(Serialize, JsonSchema)]
pub struct PeakForce {
    /// The coil current before the return to zero, A.
    pub peak_current: f64,
    #[serde(rename = "force_at_0A")]
    pub force_at_0a: f64,
}

/// Current difference (target − true), A.
#[derive(Clone, Copy, Serialize, JsonSchema)]
pub struct Difference {
    pub max: f64,
    pub mae: f64,
}

impl From<CurrentDifference> for Difference {
    fn from(d: CurrentDifference) -> Self {
        Self {
            max: d.max,
            mae: d.mae,
        }
    }
}

/// A mode's current difference pooled over the velocities, and per velocity.
#[derive(Serialize, JsonSchema)]
pub struct Pooled {
    pub max: f64,
    pub mae: f64,
    pub by_velocity: BTreeMap<&'static str, Difference>,
}

/// Braking times, s (Fig. 16); `null` where the vehicle did not stop.
#[derive(Serialize, JsonSchema)]
pub struct BrakingTimes {
    pub emergency: Option<f64>,
    #[serde(rename = "emergency_II")]
    pub emergency_ii: Option<f64>,
    pub normal: Option<f64>,
}

#[derive(Serialize, JsonSchema)]
pub struct Repeatability {
    /// Largest vehicle-speed difference between the emergency runs, m/s.
    pub emergency_max_speed_difference: f64,
}

#[derive(Serialize, JsonSchema)]
pub struct Intermittent {
    pub mae_force_rtzrc: f64,
}

/// Force error with one cause of RTZRC's error switched off, N.
#[derive(Serialize, JsonSchema)]
pub struct Figures {
    /// MAE per scored scenario.
    pub mae: ByKey,
    /// Mean force error over the medium ramp's press (OA), hold (AB) and release (BC).
    pub bias_medium: BTreeMap<&'static str, f64>,
}

impl From<&ErrorFigures> for Figures {
    fn from(f: &ErrorFigures) -> Self {
        Self {
            mae: scored(f.mae),
            bias_medium: ["OA", "AB", "BC"].into_iter().zip(f.bias_medium).collect(),
        }
    }
}

#[derive(Serialize, JsonSchema)]
pub struct BreakdownEntry {
    pub cause: Cause,
    pub description: &'static str,
    pub off_alone: Figures,
    pub off_with_exact_map: Figures,
}

impl From<&BreakdownRow> for BreakdownEntry {
    fn from(row: &BreakdownRow) -> Self {
        Self {
            cause: row.cause,
            description: row.cause.description(),
            off_alone: (&row.off_alone).into(),
            off_with_exact_map: (&row.off_with_exact_map).into(),
        }
    }
}

/// The learned map against RTZRC on one scored scenario.
#[derive(Serialize, JsonSchema)]
pub struct LearnedScored {
    /// RTZRC's MAE in a fresh run, N.
    pub rtzrc_fresh: f64,
    /// RTZRC's MAE after the same training presses, N.
    pub rtzrc: f64,
    #[serde(rename = "rtzrc-learned-map")]
    pub learned_map: f64,
    /// 1 − learned / min(rtzrc, rtzrc_fresh).
    pub reduction: f64,
    pub presses_before: usize,
    pub presses_learned: u32,
    pub sensor_events: u64,
    pub current_difference: Difference,
}

#[derive(Serialize, JsonSchema)]
pub struct LearnedMap {
    pub mode: &'static str,
    pub training: String,
    pub scored: BTreeMap<&'static str, LearnedScored>,
    pub braking_time: BrakingTimes,
}

/// Each controller's MAE per scored scenario in one plant case, N.
#[derive(Serialize, JsonSchema)]
pub struct RobustnessCase {
    pub case: &'static str,
    pub rtzrc: ByKey,
    pub pid: ByKey,
    #[serde(rename = "rtzrc-learned-map")]
    pub learned_map: ByKey,
    pub mean: ByMode<f64>,
}

#[derive(Serialize, JsonSchema)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

#[derive(Serialize, JsonSchema)]
pub struct RobustnessTable {
    /// The PID gains the grid search found on the nominal plant.
    pub pid_gains: PidGains,
    pub nominal: RobustnessCase,
    pub cases: Vec<RobustnessCase>,
    pub mean_reduction: f64,
}

/// The paper's own numbers the results are compared with.
#[derive(Serialize, JsonSchema)]
pub struct PaperNumbers {
    #[serde(rename = "force_at_0A")]
    pub force_at_0a: f64,
    #[serde(rename = "force_at_1_1A")]
    pub force_at_1_1a: f64,
    pub mae_force: ByMode<ByKey>,
    pub current_difference: ByMode<BTreeMap<&'static str, f64>>,
    pub braking_time: BTreeMap<&'static str, f64>,
}

/// How the experiments ran.
#[derive(Serialize, JsonSchema)]
pub struct Conditions {
    pub noise: &'static str,
    /// Sample step, s.
    pub sample_step: f64,
    pub bench: &'static str,
    /// Vehicle speed at the start of braking, m/s.
    pub initial_speed: f64,
}

/// `mrpedal paper --json`.
#[derive(Serialize, JsonSchema)]
pub struct PaperDocument {
    #[serde(rename = "static")]
    pub static_curves: Static,
    /// Force-tracking MAE per mode and velocity, N.
    pub mae_force: ByMode<ByKey>,
    pub current_difference: ByMode<Pooled>,
    pub braking_time: BrakingTimes,
    pub repeatability: Repeatability,
    pub intermittent: Intermittent,
    pub rtzrc_breakdown: Vec<BreakdownEntry>,
    pub learned_map: LearnedMap,
    pub robustness: RobustnessTable,
    pub paper: PaperNumbers,
    pub conditions: Conditions,
}

impl crate::versioned::Document for PaperDocument {
    const FORMAT: &'static str = "mrpedal-paper";
    const VERSION: u32 = 1;
}

fn braking_times(find: impl Fn(&str) -> Option<f64>) -> BrakingTimes {
    BrakingTimes {
        emergency: find("emergency I"),
        emergency_ii: find("emergency II"),
        normal: find("normal III"),
    }
}

impl PaperResults {
    pub fn document(&self) -> PaperDocument {
        let s = &self.static_curves;
        let modes = ControllerMode::ALL;
        PaperDocument {
            static_curves: Static {
                force_at_0a: s.force_at_0a,
                force_at_1_1a: s.force_at_1_1a,
                force_at_0a_by_velocity: (s.force_at_0a_by_velocity.iter())
                    .map(|&(velocity, force)| VelocityForce { velocity, force })
                    .collect(),
                return_to_zero: (s.return_to_zero.iter())
                    .map(|&(peak_current, force_at_0a)| PeakForce {
                        peak_current,
                        force_at_0a,
                    })
                    .collect(),
            },
            mae_force: (modes.iter())
                .map(|&m| {
                    (
                        m.name(),
                        self.per_velocity(|v| self.tracking(m, v).mae_force),
                    )
                })
                .collect(),
            current_difference: modes.iter().map(|&m| (m.name(), self.pooled(m))).collect(),
            braking_time: braking_times(|label| {
                Some(self.braking_time(label)).filter(|t| t.is_finite())
            }),
            repeatability: Repeatability {
                emergency_max_speed_difference: self.emergency_max_speed_difference,
            },
            intermittent: Intermittent {
                mae_force_rtzrc: self.intermittent_mae,
            },
            rtzrc_breakdown: self.breakdown.iter().map(Into::into).collect(),
            learned_map: self.learned_map.document(self),
            robustness: self.robustness.document(),
            paper: paper_numbers(),
            conditions: Conditions {
                noise: "off (encoder quantized)",
                sample_step: sim::DEFAULT_STEP,
                bench: "flywheel, Table 1",
                initial_speed: scenario::BRAKING_INITIAL_SPEED,
            },
        }
    }

    fn per_velocity(&self, figure: impl Fn(&str) -> f64) -> ByKey {
        VELOCITIES.iter().map(|&(v, _)| (v, figure(v))).collect()
    }

    fn pooled(&self, mode: ControllerMode) -> Pooled {
        let pooled = self.pooled_current_difference(mode);
        Pooled {
            max: pooled.max,
            mae: pooled.mae,
            by_velocity: (VELOCITIES.iter())
                .map(|&(v, _)| (v, self.tracking(mode, v).current_difference.into()))
                .collect(),
        }
    }
}

impl LearnedMapResults {
    fn document(&self, all: &PaperResults) -> LearnedMap {
        let scored = (SCORED_KEYS.iter().enumerate())
            .map(|(k, &key)| {
                let (learned, rtzrc) = (&self.learned[k], &self.rtzrc[k]);
                let fresh = all.rtzrc_fresh(k);
                let entry = LearnedScored {
                    rtzrc_fresh: fresh,
                    rtzrc: rtzrc.mae_force,
                    learned_map: learned.mae_force,
                    reduction: 1.0 - learned.mae_force / rtzrc.mae_force.min(fresh),
                    presses_before: learned.presses_before,
                    presses_learned: learned.presses_learned,
                    sensor_events: learned.sensor_events,
                    current_difference: learned.current_difference.into(),
                };
                (key, entry)
            })
            .collect();
        let find = |label: &str| {
            (self.braking.iter())
                .find(|b| b.label == label)
                .map(|b| b.braking_time)
        };
        LearnedMap {
            mode: ControllerMode::RtzrcLearnedMap.name(),
            training: format!(
                "before each scored scenario the other scored scenarios, {TRAINING_ROUNDS} times; learning frozen while scored"
            ),
            scored,
            braking_time: braking_times(find),
        }
    }
}

impl RobustnessRow {
    fn document(&self) -> RobustnessCase {
        let (rtzrc, pid, learned) = self.means();
        let learned_name = ControllerMode::RtzrcLearnedMap.name();
        RobustnessCase {
            case: self.case,
            rtzrc: scored(self.rtzrc),
            pid: scored(self.pid),
            learned_map: scored(self.learned_map),
            mean: [("rtzrc", rtzrc), ("pid", pid), (learned_name, learned)].into(),
        }
    }
}

impl Robustness {
    fn document(&self) -> RobustnessTable {
        RobustnessTable {
            pid_gains: PidGains {
                kp: self.pid.kp,
                ki: self.pid.ki,
                kd: self.pid.kd,
            },
            nominal: self.nominal.document(),
            cases: self.cases.iter().map(RobustnessRow::document).collect(),
            mean_reduction: self.mean_reduction(),
        }
    }
}

fn paper_numbers() -> PaperNumbers {
    let ramps =
        |values: [f64; 3]| -> ByKey { ["low", "medium", "high"].into_iter().zip(values).collect() };
    PaperNumbers {
        force_at_0a: paper::FORCE_AT_0A,
        force_at_1_1a: paper::FORCE_AT_1_1A,
        mae_force: [
            ("open-loop", ramps(paper::MAE_OPEN_LOOP)),
            ("rtzrc", ramps(paper::MAE_RTZRC)),
        ]
        .into(),
        current_difference: [
            (
                "rtzrc",
                [
                    ("max", paper::RTZRC_CURRENT_MAX),
                    ("mae", paper::RTZRC_CURRENT_MAE),
                ]
                .into(),
            ),
            ("pid", [("mae", paper::PID_CURRENT_MAE)].into()),
        ]
        .into(),
        braking_time: [
            ("emergency", paper::BRAKING_TIME_EMERGENCY),
            ("normal", paper::BRAKING_TIME_NORMAL),
        ]
        .into(),
    }
}
