//! Measurement-like data from the pedal model with hidden effects and the
//! virtual rig's sensor noise, so the workflow can be tried on a known truth.

use super::data::Measurement;
use super::error::{MeasurementError, Result};
use super::rigs::pedal::PedalModel;
use crate::controller::ControllerMode;
use crate::effects::Effect;
use crate::params::{RigNoise, SystemParams};
use crate::scenario;
use crate::sim::{self, RunOptions};
use crate::vehicle::VehicleKind;

/// What to synthesize.
#[derive(Clone, Debug)]
pub struct SynthSpec {
    pub scenario: String,
    pub controller: ControllerMode,
    /// The effects the user's model will have (the truth has these plus `hidden`).
    pub effects: Vec<Effect>,
    /// Effects switched on in the truth only.
    pub hidden: Vec<Effect>,
    /// Parameter values of the truth, `plant.spring.stiffness = 150` style.
    pub effect_params: Vec<(String, f64)>,
    pub noise: RigNoise,
    /// Sample step, s.
    pub step: f64,
}

impl SynthSpec {
    pub fn new(scenario: &str, effects: Vec<Effect>, hidden: Vec<Effect>) -> Self {
        Self {
            scenario: scenario.to_string(),
            controller: ControllerMode::Rtzrc,
            effects,
            hidden,
            effect_params: Vec::new(),
            noise: RigNoise::typical(),
            step: sim::DEFAULT_STEP,
        }
    }

    /// The truth's parameters.
    pub fn truth(&self) -> Result<SystemParams> {
        let mut model = PedalModel::new(SystemParams::default());
        let mut all = self.effects.clone();
        all.extend(self.hidden.iter().copied());
        model.params.plant.effects = crate::params::EffectSwitches::only(&all);
        model.params.controller.mode = self.controller;
        for (name, value) in &self.effect_params {
            model.set_by_name(name, *value)?;
        }
        model.params.noise = self.noise;
        model.params.validate()?;
        Ok(model.params)
    }
}

/// Scenarios only `synth` makes, beside [`scenario::CATALOGUE`]: name, description.
pub const EXTRA_SCENARIOS: [(&str, &str); 1] = [(
    "long-intermittent",
    "60 s of intermittent cycles (the measurement benchmarks' record)",
)];

/// Runs the truth on the scenario and records what the rig's sensors read.
pub fn synthesize(spec: &SynthSpec) -> Result<Measurement> {
    if spec.scenario == EXTRA_SCENARIOS[0].0 {
        return synthesize_scenario(spec, &long_scenario(60.0));
    }
    let sc = scenario::by_name(&spec.scenario, 0).ok_or_else(|| {
        MeasurementError::option(
            format!("--scenario {}", spec.scenario),
            format!(
                "unknown scenario; known: {}, long-intermittent (60 s)",
                scenario::names().join(", ")
            ),
        )
    })?;
    synthesize_scenario(spec, &sc)
}

/// Like [`synthesize`] on a scenario built by the caller (`spec.scenario` only names it).
pub fn synthesize_scenario(spec: &SynthSpec, sc: &scenario::Scenario) -> Result<Measurement> {
    if !(spec.step > 0.0 && spec.step.is_finite()) {
        return Err(MeasurementError::option(
            format!("--step {}", spec.step),
            "the sample step must be a finite number > 0",
        ));
    }
    let params = spec.truth()?;
    let encoder_offset = params.controller.displacement_offset;
    let mut options = RunOptions::new(params);
    options.step = spec.step;
    options.vehicle = sc
        .initial_speed
        .map(|_| VehicleKind::Bench(crate::vehicle::FlywheelBench::default()));
    let rec = sim::run(sc, &options)?;
    let mut m = Measurement::from_recording(&rec);
    m.source = format!("synth:{}", spec.scenario);
    // What a rig's sensors read, not the truth's internal signals.
    m.channels
        .retain(|name, _| PEDAL_ORDER.contains(&name.as_str()));
    // The encoder's reading, as a rig logs it: the travel plus its zero offset.
    if let Some(s) = m.channels.get_mut("pedal_displacement") {
        s.iter_mut().for_each(|s| *s += encoder_offset);
    }
    let names = |v: &[Effect]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.iter().map(|e| e.name()).collect::<Vec<_>>().join(",")
        }
    };
    m.metadata = vec![
        ("generator".into(), "mrpedal synth".into()),
        ("rig".into(), super::rigs::pedal::RIG.name.into()),
        ("scenario".into(), spec.scenario.clone()),
        ("controller".into(), spec.controller.name().into()),
        ("model_effects".into(), names(&spec.effects)),
        ("hidden".into(), names(&spec.hidden)),
        (
            "effect_params".into(),
            spec.effect_params
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(" "),
        ),
        ("seed".into(), spec.noise.seed.to_string()),
        (
            "force_noise".into(),
            format!("{} N", spec.noise.force_noise),
        ),
        (
            "current_noise".into(),
            format!("{} A", spec.noise.current_noise),
        ),
    ];
    Ok(m)
}

/// Column order when writing a pedal record.
pub const PEDAL_ORDER: [&str; 7] = [
    "pedal_displacement",
    "pedal_force",
    "coil_current",
    "pedal_velocity",
    "pwm_duty",
    "brake_torque",
    "vehicle_speed",
];

/// A long record for benchmarks and tests: the intermittent pattern (press,
/// partial release, re-press, then release) at 30, 50 and 80 mm/s in turn,
/// repeated for at least `seconds`.
pub fn long_scenario(seconds: f64) -> scenario::Scenario {
    let mm = 1e-3;
    let cycles = [
        (60.0, 30.0, 90.0),
        (80.0, 40.0, 110.0),
        (100.0, 50.0, 120.0),
    ];
    let cycle = |b: scenario::ScenarioBuilder, k: usize| {
        let (first, back, again) = cycles[k % 3];
        let v = [0.03, 0.05, 0.08][k % 3];
        b.move_to(first * mm, v)
            .hold(0.3)
            .move_to(back * mm, v)
            .hold(0.2)
            .move_to(again * mm, v)
            .hold(0.3)
            .move_to(0.0, 0.12)
            .hold(0.4)
    };
    let mut b = scenario::ScenarioBuilder::new("long-intermittent", "intermittent cycles repeated")
        .hold(0.2);
    let mut total = 0.2;
    let mut k = 0;
    while total < seconds {
        // Each cycle starts and ends at rest at 0: its length is that of the cycle alone.
        total += cycle(scenario::ScenarioBuilder::new("", ""), k)
            .build()
            .duration();
        b = cycle(b, k);
        k += 1;
    }
    b.build()
}
