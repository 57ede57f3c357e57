//! `mrpedal simulate`: one scenario to a CSV in the measurement format (docs/model.md §10).

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, bail};

use crate::measurement::data::create_output;

use crate::controller::ControllerMode;
use crate::effects::Effect;
use crate::params::{EffectSwitches, RigNoise, SystemParams, load_parameter_file};
use crate::scenario;
use crate::sim::{self, Recording, RunOptions};
use crate::vehicle::{FlywheelBench, QuarterCar, VehicleKind};

use super::SimulateArgs;

/// Columns of the measurement format first, then the model's internal signals.
const COLUMNS: [&str; 12] = [
    "time",
    "pedal_displacement",
    "pedal_force",
    "coil_current",
    "pedal_velocity",
    "pwm_duty",
    "reference_force",
    "target_current",
    "pedal_velocity_estimate",
    "rtz_active",
    "brake_demand",
    "phase",
];
const VEHICLE_COLUMNS: [&str; 2] = ["brake_torque", "vehicle_speed"];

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
    ControllerMode::from_name(name).with_context(|| {
        format!(
            "unknown controller mode `{name}`; known modes: {}",
            ControllerMode::ALL.map(|m| m.name()).join(", ")
        )
    })
}

pub fn run(args: SimulateArgs) -> Result<()> {
    let scenario =
        scenario::by_name(&args.scenario, args.seed.unwrap_or(0)).with_context(|| {
            format!(
                "unknown scenario `{}`; known scenarios: {}",
                args.scenario,
                scenario::names().join(", ")
            )
        })?;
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
        if !(step.is_finite() && step > 0.0 && step <= params.controller.pwm_period) {
            bail!(
                "--step {step}: must be > 0 and at most the PWM period ({} s)",
                params.controller.pwm_period
            );
        }
        options.step = step;
    }
    options.vehicle = Some(match args.vehicle.as_str() {
        "bench" => VehicleKind::Bench(FlywheelBench::default()),
        "quarter-car" => VehicleKind::QuarterCar(QuarterCar::default()),
        other => bail!("unknown vehicle `{other}`; use bench or quarter-car"),
    });
    let recording = sim::run(&scenario, &options)?;
    let file = create_output(&args.out, args.force).map_err(anyhow::Error::msg)?;
    let metadata = [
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
    write_csv(file, &recording, &metadata)
        .with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!(
        "{}: {} samples, {:.2} s, force-tracking MAE over pressing {:.2} N",
        args.out.display(),
        recording.samples.len(),
        scenario.duration(),
        recording.force_tracking_mae(&params)
    );
    Ok(())
}

/// Writes a recording with `# key: value` metadata lines and one header row.
pub fn write_csv(
    out: impl Write,
    recording: &Recording,
    metadata: &[(&str, String)],
) -> Result<()> {
    let mut out = std::io::BufWriter::new(out);
    for (key, value) in metadata {
        writeln!(out, "# {key}: {value}")?;
    }
    let mut writer = csv::Writer::from_writer(out);
    let mut header: Vec<&str> = COLUMNS.to_vec();
    if recording.has_vehicle {
        header.extend(VEHICLE_COLUMNS);
    }
    writer.write_record(&header)?;
    let mut row: Vec<String> = Vec::with_capacity(header.len());
    for s in &recording.samples {
        let o = &s.outputs;
        row.clear();
        for value in [
            o.time,
            o.pedal_displacement,
            o.pedal_force,
            o.coil_current,
            o.pedal_velocity,
            o.pwm_duty,
            o.reference_force,
            o.target_current,
            o.pedal_velocity_estimate,
        ] {
            row.push(value.to_string());
        }
        row.push(u8::from(o.rtz_active).to_string());
        row.push(o.brake_demand.to_string());
        row.push(format!("{:?}", s.phase).to_lowercase());
        if recording.has_vehicle {
            row.push(s.brake_torque.to_string());
            row.push(s.vehicle_speed.to_string());
        }
        writer.write_record(&row)?;
    }
    writer.flush()?;
    Ok(())
}
