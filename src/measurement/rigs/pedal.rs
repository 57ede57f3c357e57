//! The pedal simulator of the paper as a [`ModelUnderTest`]: the record's
//! pedal displacement drives [`PedalSystem`]; closed loop, the model's own
//! controller sets the PWM duty; open loop, the measured coil current is imposed.

use std::sync::LazyLock;

use super::{RigEntry, RigOptions};
use crate::controller::ControllerMode;
use crate::effects::Effect;
use crate::measurement::data::Measurement;
use crate::measurement::error::{MeasurementError, Result};
use crate::measurement::model::{
    Channels, ColumnDef, Drive, EffectId, Event, EffectInfo, ModelUnderTest, ParamId, ParamInfo,
    Prediction, Quantity, Reading, RegimeFamily, SensorShape, effect_catalogue,
};
use crate::measurement::regimes::{classify, local_slope};
use crate::measurement::noise;
use crate::measurement::sanity::quantum;
use crate::params::registry::{self, Fit, Param};
use crate::params::{PlantParams, RigNoise, SystemParams, load_parameter_file, parameter_file_json};
use crate::system::{CoilDrive, Outputs, PedalSystem};

/// The pedal in the rig list.
pub const RIG: RigEntry = RigEntry {
    name: "pedal",
    description: "the pedal simulator of the paper (docs/model.md §10 records)",
    build,
};

/// The model `--params`, `--controller` and the record's `controller` metadata describe.
fn build(options: &RigOptions, record: Option<&Measurement>) -> Result<Box<dyn ModelUnderTest>> {
    if options.command_unit.is_some() {
        return Err(MeasurementError::option(
            "--command-unit",
            "an option of the damper rig; the pedal's command is its coil current",
        ));
    }
    let mut params = match options.params {
        Some(path) => load_parameter_file(path)?,
        None => SystemParams::default(),
    };
    // The controller the rig ran: from the options, else from the record's metadata.
    let (option, mode) = match (&options.controller, record.and_then(|d| d.meta("controller"))) {
        (Some(name), _) => ("--controller".to_string(), Some(*name)),
        (None, Some(name)) => (format!("{}: `# controller:`", record.map(|d| d.source.as_str()).unwrap_or("")), Some(name)),
        (None, None) => (String::new(), None),
    };
    if let Some(name) = mode {
        params.controller.mode = ControllerMode::from_name(name).ok_or_else(|| {
            let known: Vec<&str> = ControllerMode::ALL.iter().map(|m| m.name()).collect();
            MeasurementError::option(
                option,
                format!("unknown controller mode `{name}`; known modes: {}", known.join(", ")),
            )
        })?;
    }
    // The noise levels are ignored (the model predicts the mean); the sensor faults are kept.
    Ok(Box::new(PedalModel::new(params)))
}

/// The pedal simulator with its parameters and effect switches.
#[derive(Clone, Debug)]
pub struct PedalModel {
    pub params: SystemParams,
    /// Which sensor faults ([`SensorFault::ALL`] order) the model has; off, the
    /// fault's parameter is taken at its default whatever `params` holds.
    pub sensors: [bool; SensorFault::ALL.len()],
    /// Where the controller's updates fall on the record's clock: at
    /// `control_phase + n·pwm_period` (a logger that did not start on the grid), s.
    pub control_phase: f64,
    /// Closed loop: the controller reads the record's current (and force, in
    /// a mode that reads the force sensor) at the updates that fall on a
    /// sample (the record logged the controller's own sensors).
    pub feedback_from_record: bool,
}

/// The columns of a pedal record (docs/model.md §10).
/// Plausible spreads: a stroke of millimetres to a metre (120 mm full), a
/// force of at least a newton, a coil current below 20 A; above the most,
/// refused. Where the displacement can be at all: [`PedalModel`]'s `columns`.
pub const PEDAL_COLUMNS: [ColumnDef; 7] = [
    ColumnDef::required("pedal_displacement", Quantity::Length).spanning(1e-3, 0.1, 1.0),
    ColumnDef::required("pedal_force", Quantity::Force).spanning(1.0, 300.0, 1e5),
    ColumnDef::required("coil_current", Quantity::Current).spanning(1e-3, 1.0, 20.0),
    ColumnDef::optional("pedal_velocity", Quantity::Velocity).spanning(1e-3, 0.2, 20.0),
    ColumnDef::optional("pwm_duty", Quantity::Ratio),
    ColumnDef::optional("brake_torque", Quantity::Torque),
    ColumnDef::optional("vehicle_speed", Quantity::Velocity),
];

/// The parameters of an effect one record can identify, with their fit
/// bounds: those the registry gives fit bounds.
fn fit_specs(effect: Effect) -> impl Iterator<Item = (&'static Param, Fit)> {
    registry::effect_parameters(effect).filter_map(|p| Some((p, p.fit()?)))
}

/// Over how long a stretch the open-loop replay flattens the measured
/// current's noise, s: about a PWM period.
const OPEN_LOOP_FLATTENING: f64 = 0.016;

/// The measured current as the open-loop replay imposes it: total-variation
/// denoised, so that sensor noise leaves no reversals to stir the
/// rate-independent hysteresis state (each one moves it by κ·|ΔI|) while
/// the steps at control updates stay sharp. The weight λ = 2σ·√(samples in
/// 16 ms) flattens the noise's running sum over that stretch. On the
/// model's own records with 1–3 mA of current noise it keeps the force RMSE
/// within 1–20 % of the noise-free replay's (a local line over ±3 ms, the
/// earlier filter, let it grow 2–9 times).
fn denoised_current(data: &Measurement, current: &[f64]) -> Vec<f64> {
    let sigma = noise::white(current, &|k| data.used(k)).sigma;
    let step = data.duration() / (data.len().max(2) - 1) as f64;
    noise::flattened(current, step, sigma, OPEN_LOOP_FLATTENING)
}


/// The record's sensor readings as the plant's inputs: the true displacement
/// (the reading less the encoder's offset, which the controller's encoder
/// adds back; smoothed if quantised) and, open loop, the imposed current (the
/// reading less its offset, smoothed so that sensor noise does not stir the
/// rate-independent hysteresis state at every sample).
fn drive_inputs(data: &Measurement, drive: Drive, params: &SystemParams) -> Result<(Vec<f64>, Vec<f64>)> {
    let d0 = params.controller.displacement_offset;
    let i0 = params.noise.current_offset;
    data.require("pedal_displacement")?;
    let (s, _) = PedalModel::motion(data);
    let current = data.require("coil_current")?;
    let current = if drive == Drive::OpenLoop {
        denoised_current(data, current)
    } else {
        current.to_vec()
    };
    Ok((
        s.into_iter().map(|s| s - d0).collect(),
        current.into_iter().map(|i| i - i0).collect(),
    ))
}

/// The motion behind a quantised displacement (step `q`): straight lines
/// through the quantum crossings (a step from n·q to (n+1)·q between two
/// samples crossed (n+½)·q between them), leaving and reaching a plateau at
/// the speed of the next and the previous crossing. The steps themselves
/// would hold a release back until half a step is crossed (the clutch lets go
/// at once), and their differences read as spikes of velocity and inertia.
fn reconstructed(time: &[f64], raw: &[f64], q: f64) -> Vec<f64> {
    // Crossing points: (time, level) midway between the samples that step.
    let mut crossings: Vec<(f64, f64)> = Vec::new();
    for k in 1..raw.len() {
        if ((raw[k] - raw[k - 1]) / q).round() != 0.0 {
            crossings.push((0.5 * (time[k - 1] + time[k]), 0.5 * (raw[k - 1] + raw[k])));
        }
    }
    if crossings.len() < 2 {
        return raw.to_vec();
    }
    // Knots: each crossing, and between two crossings whose plateau lasts
    // longer than travelling it at the speeds around it, the plateau's ends.
    let speed = |a: (f64, f64), b: (f64, f64)| ((b.1 - a.1) / (b.0 - a.0).max(1e-12)).abs().max(1e-12);
    // The record's first and last plateaus too: a rest before the first
    // press stays a rest until the motion that leaves it.
    let (first, last) = (crossings[0], crossings[crossings.len() - 1]);
    let (start, end) = ((time[0], raw[0]), (time[time.len() - 1], raw[raw.len() - 1]));
    let leave = first.0 - (first.1 - start.1).abs() / speed(first, crossings[1]);
    let reach = last.0 + (end.1 - last.1).abs() / speed(crossings[crossings.len() - 2], last);
    let mut knots = vec![start];
    if leave > start.0 {
        knots.push((leave, start.1));
    }
    for w in 0..crossings.len() {
        let here = crossings[w];
        knots.push(here);
        let Some(&next) = crossings.get(w + 1) else { break };
        let level = raw[time.partition_point(|&t| t < 0.5 * (here.0 + next.0)).min(raw.len() - 1)];
        let arrive = if w > 0 { speed(crossings[w - 1], here) } else { speed(here, next) };
        let leave = crossings.get(w + 2).map_or(speed(here, next), |&after| speed(next, after));
        let (reach, depart) = (here.0 + (level - here.1).abs() / arrive, next.0 - (next.1 - level).abs() / leave);
        if reach < depart {
            knots.push((reach, level));
            knots.push((depart, level));
        }
    }
    if reach < end.0 {
        knots.push((reach, end.1));
    }
    knots.push(end);
    interpolate(&knots, time)
}

/// Piecewise-linear interpolation of `knots` (increasing times) at `time`.
fn interpolate(knots: &[(f64, f64)], time: &[f64]) -> Vec<f64> {
    let mut j = 0;
    time.iter()
        .map(|&t| {
            while j + 2 < knots.len() && knots[j + 1].0 < t {
                j += 1;
            }
            let ((t0, y0), (t1, y1)) = (knots[j], knots[j + 1]);
            if t1 > t0 {
                y0 + (y1 - y0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
            } else {
                y1
            }
        })
        .collect()
}

/// Velocity below this counts as holding, m/s.
const HOLD_VELOCITY: f64 = 2e-3;

crate::catalogue! {
    /// A sensor fault of the pedal rig: a candidate of its own (`sensor_*`)
    /// with one registry parameter of the same name; off, the parameter keeps its default.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum SensorFault {
        ForceOffset = "sensor_force_offset": "force sensor zero offset",
        ForceGain = "sensor_force_gain": "force sensor gain (calibration) error",
        DisplacementOffset = "sensor_displacement_offset":
            "encoder zero offset: the record's displacement is the true one plus it",
        CurrentOffset = "sensor_current_offset":
            "current sensor zero offset (the controller's feedback reads it too)",
    }
}

impl SensorFault {
    /// What the fault does to which reading.
    const fn shape(self) -> SensorShape {
        match self {
            Self::ForceOffset => SensorShape::Offset(Reading::Force),
            Self::ForceGain => SensorShape::Gain(Reading::Force),
            Self::DisplacementOffset => SensorShape::Offset(Reading::Displacement),
            Self::CurrentOffset => SensorShape::Offset(Reading::Command),
        }
    }

    fn param(self) -> &'static Param {
        registry::find(self.name()).expect("a sensor fault is named after its registry parameter")
    }

    /// The value that means "no fault".
    pub fn default_value(self) -> f64 {
        self.param().get(&SystemParams::default()).unwrap_or(0.0)
    }

    /// The fault's value in `params`.
    pub fn get(self, params: &SystemParams) -> f64 {
        self.param().get(params).unwrap_or(0.0)
    }

    pub fn set(self, params: &mut SystemParams, value: f64) {
        self.param().set(params, value);
    }
}

/// The pedal's catalogues: effects in [`Effect::ALL`] order then the sensor
/// faults, and each one's fitted parameters with the registry entry that reaches them.
struct Catalogue {
    effects: Vec<EffectInfo>,
    parameters: Vec<ParamInfo>,
    accessors: Vec<&'static Param>,
}

/// A registry entry with fit bounds as a fitted parameter of `effect`; the
/// fit bounds kept inside the accepted (physical) range.
fn param_info(p: &'static Param, fit: Fit, effect: EffectId) -> ParamInfo {
    let physical = p.range().unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
    ParamInfo {
        name: p.name.as_str(),
        unit: p.unit(),
        effect: Some(effect),
        transform: fit.transform,
        scale: fit.scale,
        lower: fit.lower.max(physical.0),
        upper: fit.upper.min(physical.1),
        physical,
        plausible: p.plausible().unwrap_or(physical),
    }
}

static CATALOGUE: LazyLock<Catalogue> = LazyLock::new(|| {
    let mut parameters = Vec::new();
    let mut accessors = Vec::new();
    let defaults = SystemParams::default();
    for (k, effect) in Effect::ALL.into_iter().enumerate() {
        // Only real numbers are fitted: `get` then always has a value.
        for (p, fit) in fit_specs(effect).filter(|(p, _)| p.get(&defaults).is_some()) {
            parameters.push(param_info(p, fit, EffectId(k)));
            accessors.push(p);
        }
    }
    for (k, fault) in SensorFault::ALL.into_iter().enumerate() {
        let p = fault.param();
        if let Some(fit) = p.fit() {
            parameters.push(param_info(p, fit, EffectId(Effect::ALL.len() + k)));
            accessors.push(p);
        }
    }
    Catalogue {
        effects: effect_catalogue::<Effect, SensorFault>(SensorFault::shape),
        parameters,
        accessors,
    }
});

impl PedalModel {
    /// The model of `params`; a sensor fault away from its default is switched on.
    pub fn new(params: SystemParams) -> Self {
        let sensors = SensorFault::ALL.map(|f| f.get(&params) != f.default_value());
        Self {
            params,
            sensors,
            control_phase: 0.0,
            feedback_from_record: false,
        }
    }

    /// The handle of one of the pedal's effects.
    pub fn effect_id(effect: Effect) -> EffectId {
        EffectId(Effect::ALL.iter().position(|&e| e == effect).unwrap_or(0))
    }

    /// The handle of one of the pedal's sensor faults.
    pub fn sensor_id(fault: SensorFault) -> EffectId {
        let k = SensorFault::ALL.iter().position(|&f| f == fault).unwrap_or(0);
        EffectId(Effect::ALL.len() + k)
    }

    /// The parameters the simulation runs with: the sensor faults that are off
    /// at their defaults, the rig's noise off (the model predicts the mean).
    fn effective(&self) -> SystemParams {
        let mut params = self.params;
        for (fault, on) in SensorFault::ALL.into_iter().zip(self.sensors) {
            if !on {
                fault.set(&mut params, fault.default_value());
            }
        }
        params.noise = RigNoise {
            force_noise: 0.0,
            current_noise: 0.0,
            friction_fluctuation: 0.0,
            ..params.noise
        };
        params
    }

    /// Sets a real parameter by its name (`spring_stiffness`), as `--effect-param` does.
    pub fn set_by_name(&mut self, name: &str, value: f64) -> Result<()> {
        let param = registry::lookup(name)
            .and_then(|p| match p.get(&self.params) {
                Some(_) => Ok(p),
                None => Err(format!("`{name}` is not a real-valued parameter")),
            })
            .map_err(|reason| MeasurementError::UnknownParameter { reason })?;
        param.set(&mut self.params, value);
        *self = Self {
            control_phase: self.control_phase,
            feedback_from_record: self.feedback_from_record,
            ..Self::new(self.params)
        };
        Ok(())
    }

    /// How far the system's clock runs ahead of the record's: its updates
    /// fall on n·T of its own clock, the record's at the control phase.
    fn clock_shift(&self) -> f64 {
        let period = self.params.controller.pwm_period;
        (period - self.control_phase.rem_euclid(period)).rem_euclid(period)
    }

    /// Simulates the record, letting `watch` see every sample's outputs.
    fn run(&self, data: &Measurement, drive: Drive, mut watch: impl FnMut(&Outputs)) -> Result<Prediction> {
        let params = self.effective();
        let (s, measured_current) = drive_inputs(data, drive, &params)?;
        // The system's updates fall on n·T of its own clock: start it where
        // the record's first sample lies against the controller's grid.
        let period = params.controller.pwm_period;
        let shift = self.clock_shift();
        let (t, on_grid) = on_the_grid(&data.time, period, shift);
        let mut system = PedalSystem::new(params, t[0] + shift)?;
        let n = t.len();
        let recorded = data.require("coil_current")?;
        let feedback = self.feedback_from_record && drive == Drive::ClosedLoop;
        // A mode that reads the force sensor read the record's force too.
        let recorded_force = (params.controller.mode.uses_force_sensor())
            .then(|| data.require("pedal_force"))
            .transpose()?;
        let mut force = Vec::with_capacity(n);
        let mut current = Vec::with_capacity(n);
        let i0 = params.noise.current_offset;
        if drive == Drive::OpenLoop {
            system.set_coil_drive(CoilDrive::Current(measured_current[0]));
        }
        for k in 0..n {
            system.set_pedal_displacement(s[k]);
            if feedback && on_grid[k] {
                system.set_current_reading(recorded[k]);
                if let Some(f) = recorded_force {
                    system.set_force_reading(f[k]);
                }
            }
            let out = system.outputs();
            watch(&out);
            // Noise off, the force reading is the sensor's gain and offset on the true force.
            force.push(out.pedal_force);
            current.push(out.true_coil_current + i0);
            if k + 1 < n {
                if drive == Drive::OpenLoop {
                    // The measured current at the end of the step holds over it:
                    // the plant reaches the sample's current at the sample's time.
                    system.set_coil_drive(CoilDrive::Current(measured_current[k + 1]));
                }
                system.do_step(t[k + 1] - t[k]);
            }
        }
        Ok(Prediction {
            force,
            current: (drive == Drive::ClosedLoop).then_some(current),
        })
    }

    /// The displacement that drives the plant (the encoder's crossings
    /// reconstructed), and the encoder's step if the record has one.
    fn motion(data: &Measurement) -> (Vec<f64>, f64) {
        let raw = data.channel("pedal_displacement").unwrap_or(&[]);
        match quantum(raw) {
            Some(q) => (reconstructed(&data.time, raw, q), q),
            None => (raw.to_vec(), 0.0),
        }
    }
}

/// The pedal's release onsets: where the displacement starts falling after
/// a press or a hold and falls by at least a millimetre. The clutch lets the
/// damper go at once, so the force drops by hundreds of newtons within a
/// sample, at an instant the record knows only to a sample and to the time
/// the pedal takes to leave its last encoder step: a foot easing off from a
/// hold crosses the first half step late. Where the measured force drops
/// clearly (six noise levels and a fifth of its level) between the last
/// step before the visible onset (at most 0.1 s back) and 20 ms after it,
/// that drop marks the true onset; the samples between the two are set apart.
fn release_onsets(
    time: &[f64],
    s: &[f64],
    quantum: f64,
    force: &[f64],
    sigma: f64,
) -> Vec<Event> {
    let n = s.len();
    let mut out = Vec::new();
    let mut k = 1;
    while k < n {
        if !(s[k] < s[k - 1] && (k < 2 || s[k - 1] >= s[k - 2])) {
            k += 1;
            continue;
        }
        let onset = k;
        while k < n && s[k] <= s[k - 1] {
            k += 1;
        }
        if s[onset - 1] - s[k - 1] < RELEASE_DROP {
            continue;
        }
        // The last change of the displacement before the onset: the hold it ends.
        let mut plateau = onset - 1;
        while plateau > 0 && s[plateau - 1] == s[onset - 1] && time[onset] - time[plateau - 1] <= RELEASE_LOOK_BACK {
            plateau -= 1;
        }
        let ahead = time.partition_point(|&t| t <= time[onset] + RELEASE_LOOK_AHEAD).min(n);
        let drop = (plateau.max(1)..ahead)
            .map(|j| (j, force.get(j - 1).zip(force.get(j)).map_or(0.0, |(a, b)| a - b)))
            .filter(|&(j, d)| d > 6.0 * sigma && d > 0.2 * force[j - 1].abs())
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(j, _)| j);
        // Without a clear drop: a sample either side and the time one encoder step takes.
        let after = (onset + 5).min(k - 1);
        let speed = (s[onset - 1] - s[after]) / (time[after] - time[onset - 1]).max(1e-12);
        let early = time[onset] - (time[onset] - time[onset - 1]) - quantum / speed.max(1e-9);
        let from = match drop {
            Some(j) => j.min(onset).saturating_sub(1),
            None => time.partition_point(|&t| t < early).min(onset - 1),
        };
        let to = (drop.unwrap_or(onset).max(onset) + 2).min(n);
        out.push(Event {
            kind: "release onset",
            from,
            to,
            command_only: false,
        });
    }
    out
}

/// The record's times with those within a hundredth of a sample of the
/// controller's grid (at `n·period − shift`) put on it, and which those are:
/// a logger's rounded clock (an epoch's 0.1 µs) must not move an update to
/// the other side of the sample it reads.
fn on_the_grid(time: &[f64], period: f64, shift: f64) -> (Vec<f64>, Vec<bool>) {
    let n = time.len();
    let step = if n > 1 { (time[n - 1] - time[0]) / (n - 1) as f64 } else { period };
    let tolerance = 0.01 * step.min(period);
    let mut on = vec![false; n];
    let snapped = (time.iter().enumerate())
        .map(|(k, &t)| {
            let grid = ((t + shift) / period).round() * period - shift;
            let off = (t - grid).abs();
            on[k] = off <= tolerance;
            // Within the system's own epsilon it is on the grid already: left as it is.
            if on[k] && off > 1e-9 * period { grid } else { t }
        })
        .collect();
    (snapped, on)
}

/// How far back and ahead of a visible release onset the force's drop is looked for, s.
const RELEASE_LOOK_BACK: f64 = 0.1;
const RELEASE_LOOK_AHEAD: f64 = 0.02;

/// A release that drops the pedal by less than this is the encoder's jitter, m.
const RELEASE_DROP: f64 = 1e-3;

/// Rest on the stop lasting this long counts (the coil and the contact settle first), s.
const REST_RUN: f64 = 0.3;
const REST_SETTLE: f64 = 0.2;
/// The stop's position may read this far from 0 (an encoder offset), m.
const REST_OFFSET: f64 = 3e-3;

impl ModelUnderTest for PedalModel {
    fn rig(&self) -> &'static str {
        RIG.name
    }

    /// [`PEDAL_COLUMNS`], the displacement within the pedal's travel: from
    /// its stop at 0 to its full stroke, read with an encoder offset the fit
    /// can still take (`sensor_displacement_offset`'s fit bounds).
    fn columns(&self) -> Vec<ColumnDef> {
        let stroke = self.params.plant.kinematics.max_displacement;
        let offset = SensorFault::DisplacementOffset
            .param()
            .fit()
            .map_or((0.0, 0.0), |f| (f.lower, f.upper));
        PEDAL_COLUMNS
            .iter()
            .map(|c| match c.name {
                "pedal_displacement" => c.within(offset.0, stroke + offset.1),
                _ => *c,
            })
            .collect()
    }

    fn channels(&self) -> Channels {
        Channels {
            force: "pedal_force",
            command: "coil_current",
            displacement: "pedal_displacement",
            velocity: Some("pedal_velocity"),
        }
    }

    fn effects(&self) -> &'static [EffectInfo] {
        &CATALOGUE.effects
    }

    fn parameters(&self) -> &'static [ParamInfo] {
        &CATALOGUE.parameters
    }

    fn is_enabled(&self, effect: EffectId) -> bool {
        match Effect::ALL.get(effect.0) {
            Some(&e) => self.params.plant.effects.get(e),
            None => self.sensors[effect.0 - Effect::ALL.len()],
        }
    }

    fn set_enabled(&mut self, effect: EffectId, on: bool) {
        match Effect::ALL.get(effect.0) {
            Some(&e) => self.params.plant.effects.set(e, on),
            None => self.sensors[effect.0 - Effect::ALL.len()] = on,
        }
    }

    fn get(&self, param: ParamId) -> f64 {
        // The catalogue holds real parameters only (see CATALOGUE).
        CATALOGUE.accessors[param.0]
            .get(&self.params)
            .unwrap_or(f64::NAN)
    }

    fn set(&mut self, param: ParamId, value: f64) {
        CATALOGUE.accessors[param.0].set(&mut self.params, value);
    }

    fn simulate(&self, data: &Measurement, drive: Drive) -> Result<Prediction> {
        self.run(data, drive, |_| {})
    }

    fn input_smoothing(&self) -> Option<&'static str> {
        Some("pedal_displacement")
    }

    fn events(&self, data: &Measurement) -> Vec<Event> {
        let (s, q) = Self::motion(data);
        let force = data.channel("pedal_force").unwrap_or(&[]);
        let sigma = noise::white(force, &|k| data.used(k)).sigma;
        let mut events = release_onsets(&data.time, &s, q, force, sigma);
        // The controller's return to zero starts at the first update that
        // sees a release and ends at the first that sees it over, both known
        // from the record only to an update: the current may leave or come
        // back a period apart from the model's, and the two settle apart
        // over about four coil time constants. Where the model's RTZ changes
        // is where its controller, run on the record, changes it.
        let c = &self.params.controller;
        let tau = c.nominal_coil.inductance / c.nominal_coil.resistance;
        let mut changes = Vec::new();
        let mut before: Option<bool> = None;
        let watched = self.run(data, Drive::ClosedLoop, |out: &Outputs| {
            if before.is_some_and(|b| b != out.rtz_active) {
                changes.push(out.time);
            }
            before = Some(out.rtz_active);
        });
        if watched.is_ok() {
            for at in changes {
                let at = at - self.clock_shift();
                let (back, ahead) = (at - c.pwm_period, at + c.pwm_period + 4.0 * tau);
                events.push(Event {
                    kind: "return to zero",
                    from: data.time.partition_point(|&t| t < back),
                    to: data.time.partition_point(|&t| t <= ahead).min(data.len()),
                    command_only: true,
                });
            }
        }
        events
    }

    /// On the stop: at the record's lowest displacement (within an encoder
    /// step and the stop's travel), near 0, still for 0.3 s; the first
    /// 0.2 s of each rest left out while current and contact settle.
    fn at_rest(&self, data: &Measurement) -> Vec<bool> {
        let (s, q) = Self::motion(data);
        let n = s.len();
        let lowest = s.iter().copied().fold(f64::INFINITY, f64::min);
        let mut rest = vec![false; n];
        if lowest.is_nan() || lowest.abs() > REST_OFFSET {
            return rest;
        }
        let near = lowest + q + self.params.plant.kinematics.stop_travel + 1e-6;
        let mut k = 0;
        while k < n {
            if s[k] > near {
                k += 1;
                continue;
            }
            let start = k;
            while k < n && s[k] <= near {
                k += 1;
            }
            let (t0, t1) = (data.time[start], data.time[k - 1]);
            if t1 - t0 >= REST_RUN {
                for (j, r) in rest.iter_mut().enumerate().take(k).skip(start) {
                    *r = data.time[j] >= t0 + REST_SETTLE;
                }
            }
        }
        rest
    }

    /// A foot presses at 1 mm/s to 5 m/s.
    fn plausible_speed(&self) -> (f64, f64) {
        (1e-3, 5.0)
    }

    /// Every mode updates on the PWM grid (open-loop too: Eq. 14 on the encoder).
    fn control_period(&self) -> Option<f64> {
        Some(self.params.controller.pwm_period)
    }

    fn set_control_phase(&mut self, phase: f64) {
        self.control_phase = phase;
    }

    fn control_phase(&self) -> f64 {
        self.control_phase
    }

    fn set_feedback_from_record(&mut self, on: bool) {
        self.feedback_from_record = on;
    }

    fn feedback_from_record(&self) -> bool {
        self.feedback_from_record
    }

    fn velocity(&self, data: &Measurement) -> Vec<f64> {
        match data.channel("pedal_velocity") {
            Some(v) => v.to_vec(),
            None => local_slope(
                &data.time,
                data.channel("pedal_displacement").unwrap_or(&[]),
                0.010,
            ),
        }
    }

    fn regimes(&self, data: &Measurement) -> Vec<RegimeFamily> {
        let s = data.channel("pedal_displacement").unwrap_or(&[]);
        let v = self.velocity(data);
        let i = data.channel("coil_current").unwrap_or(&[]);
        let di = local_slope(&data.time, i, 0.020);
        let phase = classify(
            "phase",
            &["pressing", "holding", "releasing"],
            v.iter().map(|&v| {
                Some(if v > HOLD_VELOCITY {
                    0
                } else if v < -HOLD_VELOCITY {
                    2
                } else {
                    1
                })
            }),
        );
        // The paper's three ramp velocities are 30, 50, 80 mm/s: split between them.
        let velocity = classify(
            "velocity",
            &["low (<40 mm/s)", "medium (40-65 mm/s)", "high (>65 mm/s)"],
            v.iter().map(|&v| {
                let a = v.abs();
                if a <= HOLD_VELOCITY {
                    None
                } else if a < 0.040 {
                    Some(0)
                } else if a < 0.065 {
                    Some(1)
                } else {
                    Some(2)
                }
            }),
        );
        let stage = classify(
            "bpcc_stage",
            &["OA (0-20 mm)", "AB (20-70 mm)", "BC (70-120 mm)"],
            s.iter().map(|&s| {
                Some(if s < 0.020 {
                    0
                } else if s < 0.070 {
                    1
                } else {
                    2
                })
            }),
        );
        let current = classify(
            "current",
            &["rising", "steady", "falling"],
            di.iter().map(|&d| {
                Some(if d > 0.2 {
                    0
                } else if d < -0.2 {
                    2
                } else {
                    1
                })
            }),
        );
        vec![phase, velocity, stage, current]
    }

    /// The parameters the model ran with (a sensor fault that is off at its
    /// default), the rig's noise off.
    fn parameter_file(&self, comment: Option<String>) -> Result<String> {
        Ok(parameter_file_json(self.effective(), comment))
    }

    fn clone_box(&self) -> Box<dyn ModelUnderTest> {
        Box::new(self.clone())
    }
}

/// The pedal's plant parameters with exactly `effects` on.
pub fn plant_with(effects: &[Effect]) -> PlantParams {
    PlantParams {
        effects: crate::params::EffectSwitches::only(effects),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rest, a press at 10 mm/s, a hold and a release: the reconstruction
    /// stays on each plateau until the motion that leaves it, and lies within
    /// a step of the true motion everywhere.
    #[test]
    fn reconstruction_keeps_the_first_and_last_rests() {
        let q = 3.77e-4;
        let time: Vec<f64> = (0..1500).map(|k| k as f64 * 2e-3).collect();
        let truth = |t: f64| match t {
            t if t < 0.3 => 0.0,
            t if t < 1.3 => 0.01 * (t - 0.3),
            t if t < 2.0 => 0.01,
            t if t < 2.5 => 0.01 - 0.02 * (t - 2.0),
            _ => 0.0,
        };
        let raw: Vec<f64> = time.iter().map(|&t| (truth(t) / q).floor() * q).collect();
        let s = reconstructed(&time, &raw, q);
        for (k, &t) in time.iter().enumerate() {
            let rest = !(0.3..2.5).contains(&t);
            let tolerance = if rest { 1e-12 } else { q };
            assert!((s[k] - truth(t)).abs() <= tolerance, "t = {t}: {} vs {}", s[k], truth(t));
        }
    }
}
