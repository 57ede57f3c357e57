//! `mrpedal simulate`: one scenario to a CSV in the measurement format (docs/model.md §10).

use std::path::Path;

use anyhow::Result;

use crate::measurement::data::{self, Measurement};

use crate::controller::ControllerMode;
use crate::effects::Effect;
use crate::params::{EffectSwitches, RigNoise, SystemParams, load_parameter_file};
use crate::scenario;
use crate::sim::{self, RunOptions};
use crate::vehicle::VehicleKind;

use super::SimulateArgs;

/// Parameters from `--params`, `--controller` and `--effects` on top of the defaults.
pub fn model_params(
    params_file: Option<&Path>,
    controller: Option<&str>,
    effects: Option<&str>,
) -> Result<SystemParams> {
    let mut params = match params_file {
        Some(path) => load_parameter_file(path)?,
        None => SystemParams::default(),
    };
    if let Some(name) = controller {
        params.controller.mode = parse_mode(name)?;
    }
    if let Some(list) = effects {
        let effects = Effect::parse_list(list).map_err(anyhow::Error::msg)?;
        params.plant.effects = EffectSwitches::only(&effects);
    }
    Ok(params)
}

pub fn parse_mode(name: &str) -> Result<ControllerMode> {
    ControllerMode::parse(name).map_err(anyhow::Error::msg)
}

pub fn run(args: SimulateArgs) -> Result<()> {
    let scenario =
        scenario::lookup(&args.scenario, args.seed.unwrap_or(0)).map_err(anyhow::Error::msg)?;
    let mut params = model_params(
        args.params.as_deref(),
        args.controller.as_deref(),
        args.effects.as_deref(),
    )?;
    if args.noise {
        let seed = args.seed.unwrap_or(params.noise.seed);
        params.noise = RigNoise {
            seed,
            ..RigNoise::typical()
        };
    }
    let mut options = RunOptions::new(params);
    if let Some(step) = args.step {
        sim::check_step(step, &params)
            .map_err(|reason| anyhow::anyhow!("--step {step}: {reason}"))?;
        options.step = step;
    }
    options.vehicle = Some(VehicleKind::parse(&args.vehicle).map_err(anyhow::Error::msg)?);
    // The output is checked (and its place made) before the run.
    let mut outputs = super::output::Outputs::new(args.force);
    let at = outputs.file("--out", &args.out)?;
    let recording = sim::run(&scenario, &options)?;
    let mut record = Measurement::from_recording(&recording);
    let run_metadata = [
        ("scenario", scenario.name.clone()),
        ("description", scenario.description.clone()),
        ("controller", params.controller.mode.name().to_string()),
        (
            "effects",
            params
                .plant
                .effects
                .enabled()
                .iter()
                .map(|e| e.name())
                .collect::<Vec<_>>()
                .join(","),
        ),
        (
            "noise",
            if args.noise { "typical" } else { "off" }.to_string(),
        ),
        ("seed", args.seed.unwrap_or(0).to_string()),
        (
            "generator",
            format!("mrpedal {}", env!("CARGO_PKG_VERSION")),
        ),
    ];
    record.metadata.splice(
        0..0,
        run_metadata.map(|(key, value)| (key.to_string(), value)),
    );
    // The error names the file already.
    data::write_csv(&record, &data::recording_order(), &at, true)?;
    outputs.commit()?;
    eprintln!(
        "{}: {} samples, {:.2} s, force-tracking MAE over pressing {:.2} N",
        args.out.display(),
        recording.samples.len(),
        scenario.duration(),
        recording.force_tracking_mae(&params)
    );
    Ok(())
}
