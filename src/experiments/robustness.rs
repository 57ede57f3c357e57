//! Robustness (docs/model.md §6): the truth changed, the controllers not told;
//! RTZRC, a PID tuned by search and the learned map.

use serde::Serialize;

use super::SCORED;
use super::learned_map::scored_run;
use crate::controller::ControllerMode;
use crate::params::SystemParams;
use crate::params::registry::ParamValue;
use crate::scenario;
use crate::sim::RunOptions;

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
