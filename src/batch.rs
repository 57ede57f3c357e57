//! Studies of many runs: a [`Case`] names a run as a user does (scenario,
//! controller, parameters by their registry name, effects, step, seed), and
//! the engine turns a list of them into one row of [`Figures`] each, on all
//! cores, in input order.
//!
//! Every front end goes through here: `mrpedal sweep`, the Python package's
//! `evaluate` and the paper's PID grid search. A case's run is
//! [`sim::figures`], the loop of every native run; the cases are
//! independent, so a row does not depend on the worker that computed it or
//! on how many there were: the parallel rows equal the serial ones bit for bit.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

use crate::controller::ControllerMode;
use crate::effects::Effect;
use crate::params::registry::{self, Param, ParamValue};
use crate::params::{EffectSwitches, SystemParams};
use crate::scenario::{self, Scenario};
use crate::sim::{self, Figures, RunOptions};
use crate::vehicle::{FlywheelBench, VehicleKind};

/// One run of a study, as the user names it.
#[derive(Clone, Debug)]
pub struct Case {
    /// A scenario of [`scenario::CATALOGUE`].
    pub scenario: String,
    pub controller: ControllerMode,
    /// Parameters set over the defaults, in order (a later one wins); they
    /// are applied after `controller` and `effects`, so `controller_mode`
    /// or `enable_friction` given here win over those.
    pub params: Vec<(&'static Param, ParamValue)>,
    /// The effects switched on; None: the defaults (all but thermal).
    pub effects: Option<Vec<Effect>>,
    /// Sample step, s.
    pub step: f64,
    /// The driver's run-to-run variation ([`scenario::by_name`]); the rig
    /// noise has its own seed, the parameter `noise_seed`.
    pub seed: u64,
    /// The braking side, for the scenarios that brake a vehicle.
    pub vehicle: VehicleKind,
}

impl Case {
    /// `scenario` with the defaults: RTZRC, 1 ms, seed 0, the bench.
    pub fn new(scenario: &str) -> Self {
        Self {
            scenario: scenario.to_string(),
            controller: ControllerMode::Rtzrc,
            params: Vec::new(),
            effects: None,
            step: sim::DEFAULT_STEP,
            seed: 0,
            vehicle: VehicleKind::Bench(FlywheelBench::default()),
        }
    }

    /// The run this case names, with every name and value checked: the
    /// messages are the command line's (`registry::lookup`, the registry's
    /// ranges, the scenario and controller catalogues).
    pub fn prepare(&self) -> Result<Run, String> {
        let scenario = scenario::lookup(&self.scenario, self.seed)?;
        let mut params = SystemParams::default();
        params.controller.mode = self.controller;
        if let Some(effects) = &self.effects {
            params.plant.effects = EffectSwitches::only(effects);
        }
        for (param, value) in &self.params {
            param.set_value(&mut params, *value)?;
        }
        params.validate().map_err(|e| e.to_string())?;
        sim::check_step(self.step, &params)
            .map_err(|reason| format!("step {}: {reason}", self.step))?;
        let mut options = RunOptions::new(params);
        options.step = self.step;
        options.vehicle = Some(self.vehicle);
        Ok(Run { scenario, options })
    }
}

/// A parameter and its value from JSON (a number, a boolean or a mode's
/// name), as a parameter file gives them.
pub fn param_from_json(
    name: &str,
    value: &serde_json::Value,
) -> Result<(&'static Param, ParamValue), String> {
    let param = registry::lookup(name)?;
    Ok((param, ParamValue::from_json(param, value)?))
}

/// A real parameter and its value; for a parameter of another kind, the
/// number read as JSON (a seed is an integer).
pub fn param_from_number(name: &str, value: f64) -> Result<(&'static Param, ParamValue), String> {
    let param = registry::lookup(name)?;
    match param.kind {
        registry::Kind::Real { .. } => Ok((param, ParamValue::Real(value))),
        _ => Ok((
            param,
            ParamValue::from_json(param, &serde_json::Value::from(value))?,
        )),
    }
}

/// A parameter and its value from text (a cell of a design table).
pub fn param_from_text(name: &str, text: &str) -> Result<(&'static Param, ParamValue), String> {
    let text = text.trim();
    // Rust's reading of numbers, so `1.`, `.5` and `nan` are numbers too
    // (the range check refuses the last with the registry's message).
    if let Ok(number) = text.parse::<f64>()
        && let Ok(real) = param_from_number(name, number)
    {
        return Ok(real);
    }
    // What is not JSON is a word: a mode's name, or the error's subject.
    let json = serde_json::from_str(text).unwrap_or_else(|_| serde_json::Value::from(text));
    param_from_json(name, &json)
}

/// A case ready to run: its scenario and options, checked.
#[derive(Clone)]
pub struct Run {
    pub scenario: Scenario,
    pub options: RunOptions,
}

impl Run {
    /// The run's figures.
    pub fn evaluate(&self) -> Figures {
        sim::figures(&self.scenario, &self.options).expect("prepare validated the parameters")
    }
}

/// A case that cannot be run: its position in the list and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("case {index}: {reason}")]
pub struct CaseError {
    pub index: usize,
    pub reason: String,
}

/// Every case prepared, or the first one that cannot be (nothing runs then).
pub fn prepare_all(cases: &[Case]) -> Result<Vec<Run>, CaseError> {
    (cases.iter().enumerate())
        .map(|(index, case)| case.prepare().map_err(|reason| CaseError { index, reason }))
        .collect()
}

/// The figures of every run, in input order, on `workers` threads (None:
/// rayon's pool, one per core).
pub fn evaluate_all(runs: &[Run], workers: Option<usize>) -> Vec<Figures> {
    let mut rows = Vec::with_capacity(runs.len());
    evaluate_in_order(runs, workers, |_, figures| {
        rows.push(figures);
        true
    });
    rows
}

/// Runs `runs` on `workers` threads (None: rayon's pool) and hands each
/// row to `each` in input order as soon as it and every row before it are
/// done, so a caller can write rows as they come. Workers take the next
/// case when they finish one, so rows complete nearly in order and few wait.
/// `each` returning false stops the study: cases not started are not run.
pub fn evaluate_in_order(
    runs: &[Run],
    workers: Option<usize>,
    mut each: impl FnMut(usize, Figures) -> bool,
) {
    // On a worker of rayon's pool already (a study inside a parallel map):
    // waiting there for the pool's other workers could leave none to run
    // the cases, so they run here, one after the other.
    if workers.is_none() && rayon::current_thread_index().is_some() {
        for (k, run) in runs.iter().enumerate() {
            if !each(k, run.evaluate()) {
                return;
            }
        }
        return;
    }
    let pool = workers.map(|n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .expect("a thread pool can be made")
    });
    let threads = pool
        .as_ref()
        .map_or_else(rayon::current_num_threads, |p| p.current_num_threads());
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let shared = Shared {
        runs,
        next: &next,
        stop: &stop,
    };
    match &pool {
        Some(pool) => pool.in_place_scope(|scope| ordered(scope, shared, threads, &mut each)),
        None => rayon::in_place_scope(|scope| ordered(scope, shared, threads, &mut each)),
    }
}

/// What the workers of [`evaluate_in_order`] share: the runs, the next one
/// to take, and whether to stop.
#[derive(Clone, Copy)]
struct Shared<'s> {
    runs: &'s [Run],
    next: &'s AtomicUsize,
    stop: &'s AtomicBool,
}

/// `threads` workers on `scope`, and the rows put in order on the caller's thread.
fn ordered<'s>(
    scope: &rayon::Scope<'s>,
    shared: Shared<'s>,
    threads: usize,
    each: &mut impl FnMut(usize, Figures) -> bool,
) {
    let (send, receive) = mpsc::channel::<(usize, Figures)>();
    for _ in 0..threads.min(shared.runs.len()) {
        let send = send.clone();
        scope.spawn(move |_| {
            while !shared.stop.load(Ordering::Relaxed) {
                let k = shared.next.fetch_add(1, Ordering::Relaxed);
                let Some(run) = shared.runs.get(k) else { break };
                if send.send((k, run.evaluate())).is_err() {
                    break;
                }
            }
        });
    }
    drop(send);
    let mut waiting = std::collections::BTreeMap::new();
    let mut done = 0;
    for (k, figures) in receive {
        waiting.insert(k, figures);
        while let Some(figures) = waiting.remove(&done) {
            if !each(done, figures) {
                shared.stop.store(true, Ordering::Relaxed);
                return;
            }
            done += 1;
        }
    }
}

/// The columns of a design table that are no parameter: the case's own fields.
pub const FIELDS: [&str; 6] = [
    "scenario",
    "controller",
    "effects",
    "step",
    "seed",
    "vehicle",
];

impl Case {
    /// Sets a field of [`FIELDS`] or, under any other name, a parameter,
    /// from text (a cell of a design table); an empty cell keeps the default.
    pub fn set_text(&mut self, key: &str, text: &str) -> Result<(), String> {
        let text = text.trim();
        if text.is_empty() {
            return Ok(());
        }
        let number = |what: &str| {
            text.parse::<f64>()
                .map_err(|_| format!("{what} `{text}` is not a number"))
        };
        match key.trim() {
            "scenario" => self.scenario = text.to_string(),
            "controller" => self.controller = ControllerMode::parse(text)?,
            // `none` switches every effect off; an empty cell keeps the defaults.
            "effects" => self.effects = Some(Effect::parse_list(text)?),
            "step" => self.step = number("step")?,
            "seed" => {
                self.seed = text
                    .parse()
                    .map_err(|_| format!("seed `{text}` is not a non-negative integer"))?
            }
            "vehicle" => self.vehicle = VehicleKind::parse(text)?,
            name => self.params.push(param_from_text(name, text)?),
        }
        Ok(())
    }
}
