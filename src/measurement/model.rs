//! The model under test: what the compare / diagnose / fit / calibrate
//! machinery needs from a rig, and nothing more.
//!
//! A rig (the pedal simulator of the paper, a bare damper on a test machine,
//! ...) implements [`ModelUnderTest`]: it names its measurement columns, its
//! catalogue of switchable effects and of the parameters that calibrate
//! them, how to simulate the measured record and how to split a record into
//! regimes. Effects and parameters are addressed by [`EffectId`] and
//! [`ParamId`], indices into the rig's two catalogues. Everything else
//! (residuals, regime breakdowns, Levenberg–Marquardt fitting, significance,
//! the calibrate loop, reports) is generic and lives next to this file.

use super::data::Measurement;
pub use super::data::{ColumnDef, Quantity};
use super::error::{MeasurementError, Result};
use crate::catalogue::Catalogue;

/// The columns the generic machinery compares and plots.
#[derive(Clone, Copy, Debug)]
pub struct Channels {
    /// The measured force the model predicts.
    pub force: &'static str,
    /// The command: the coil current, or the driver's current or voltage.
    pub command: &'static str,
    /// The imposed motion.
    pub displacement: &'static str,
    /// The motion's velocity, when a record may carry it measured.
    pub velocity: Option<&'static str>,
}

/// An effect of the rig's catalogue: its index in [`ModelUnderTest::effects`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EffectId(pub usize);

/// A parameter the optimiser may move: its index in [`ModelUnderTest::parameters`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ParamId(pub usize);

/// What an entry of the catalogue stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EffectKind {
    /// A physical effect of the rig (spring, command lag, ...).
    Physical,
    /// A fault of a sensor (offset, gain), named `sensor_*`: off, the sensor reads true.
    Sensor,
}

/// Which reading a sensor fault distorts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reading {
    Force,
    Command,
    Displacement,
}

impl Reading {
    /// The channel of the rig that holds this reading.
    pub fn channel(self, channels: &Channels) -> &'static str {
        match self {
            Reading::Force => channels.force,
            Reading::Command => channels.command,
            Reading::Displacement => channels.displacement,
        }
    }
}

/// What a sensor fault does to its reading: the evidence only such a fault leaves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorShape {
    /// reading = true + offset: it shows where the true value is known (at rest).
    Offset(Reading),
    /// reading = gain · true: the error scales with the level, in every regime alike.
    Gain(Reading),
}

/// One switchable effect of a rig's catalogue.
#[derive(Clone, Copy, Debug)]
pub struct EffectInfo {
    /// Name on the command line and in reports, e.g. `coil_lag`, `sensor_force_offset`.
    pub name: &'static str,
    /// One line of physics.
    pub description: &'static str,
    pub kind: EffectKind,
    /// For a sensor fault: what it does to which reading.
    pub shape: Option<SensorShape>,
}

impl EffectInfo {
    pub const fn physical(name: &'static str, description: &'static str) -> Self {
        Self {
            name,
            description,
            kind: EffectKind::Physical,
            shape: None,
        }
    }

    pub const fn sensor(name: &'static str, description: &'static str, shape: SensorShape) -> Self {
        Self {
            name,
            description,
            kind: EffectKind::Sensor,
            shape: Some(shape),
        }
    }
}

/// A rig's effect catalogue from its two catalogues: the physical effects
/// `P`, then the sensor faults `S` with what each does to its reading; an
/// effect's [`EffectId`] is its place in that order.
pub fn effect_catalogue<P: Catalogue, S: Catalogue>(
    shape: impl Fn(S) -> SensorShape,
) -> Vec<EffectInfo> {
    let physical = (P::ENTRIES.iter()).map(|e| EffectInfo::physical(e.name(), e.description()));
    let sensors =
        (S::ENTRIES.iter()).map(|&s| EffectInfo::sensor(s.name(), s.description(), shape(s)));
    physical.chain(sensors).collect()
}

/// How a fitted parameter is mapped to the optimiser's unknown.
pub use crate::params::registry::Transform;

/// A parameter the optimiser may move, as the rig's catalogue describes it.
#[derive(Clone, Copy, Debug)]
pub struct ParamInfo {
    /// Path as in the parameter file, e.g. `plant.spring.stiffness`.
    pub name: &'static str,
    pub unit: &'static str,
    /// The effect it belongs to (`None` for the rig's always-fitted core).
    pub effect: Option<EffectId>,
    pub transform: Transform,
    /// Typical magnitude: finite-difference steps use it.
    pub scale: f64,
    /// Fit bounds in physical units, inside `physical`.
    pub lower: f64,
    pub upper: f64,
    /// The values the physics allows (a mass ≥ 0, a stiffness ≥ 0, ...): a fit
    /// that ends on one of them is compensating for something the model lacks.
    pub physical: (f64, f64),
    /// The values a rig of this kind plausibly has: "the data cannot tell" is
    /// said only after moving the effect over them; a fit outside is warned about.
    pub plausible: (f64, f64),
}

impl ParamInfo {
    /// Whether `value` sits on a bound of the physics (not only of the fit).
    pub fn at_physical_bound(&self, value: f64) -> Option<f64> {
        let tol = 1e-9 * self.scale.abs().max(1e-300);
        [self.physical.0, self.physical.1]
            .into_iter()
            .find(|b| b.is_finite() && (value - b).abs() <= tol)
    }

    /// Whether `value` lies outside the plausible values.
    pub fn implausible(&self, value: f64) -> bool {
        value < self.plausible.0 || value > self.plausible.1
    }
}

/// An event of the rig: samples `from..to` are within its timing uncertainty.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Event {
    pub kind: &'static str,
    pub from: usize,
    pub to: usize,
    /// Only the command's samples are set apart (its timing follows the
    /// event's), not the force's.
    pub command_only: bool,
}

/// How the model is driven by the record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    /// The model's own controller/driver acts on the measured motion; force
    /// and (if the rig has one) current are both predicted and compared.
    ClosedLoop,
    /// The measured command (coil current) drives the plant directly, to
    /// isolate the plant's physics from the controller.
    OpenLoop,
}

impl Drive {
    pub fn name(self) -> &'static str {
        match self {
            Drive::ClosedLoop => "closed-loop",
            Drive::OpenLoop => "open-loop",
        }
    }
}

/// What the model predicts for a record, one value per sample.
#[derive(Clone, Debug, Default)]
pub struct Prediction {
    /// Force at the force sensor, N.
    pub force: Vec<f64>,
    /// Coil current, A (closed loop on rigs that predict it).
    pub current: Option<Vec<f64>>,
}

/// A way of splitting a record into regimes, e.g. "phase": pressing / holding / releasing.
#[derive(Clone, Debug)]
pub struct RegimeFamily {
    /// e.g. `phase`, `velocity`, `bpcc_stage`, `current`.
    pub name: String,
    /// Regime names, e.g. `["pressing", "holding", "releasing"]`.
    pub labels: Vec<String>,
    /// Per sample: index into `labels`, or `None` when the sample belongs to none.
    pub index: Vec<Option<u8>>,
}

/// A rig's model: the pedal simulator ([`super::rigs::pedal::PedalModel`]),
/// the bare damper ([`super::rigs::damper::DamperRigModel`]) or another rig.
///
/// Implementations are plain values (parameters plus effect switches); the
/// machinery clones them ([`ModelUnderTest::clone_box`]) to try candidates in parallel.
pub trait ModelUnderTest: Send + Sync {
    /// Rig name, e.g. `pedal` or `damper`.
    fn rig(&self) -> &'static str;

    /// The columns a record of this rig has (besides `time`).
    fn columns(&self) -> Vec<ColumnDef>;

    /// Which of the columns are the force, the command and the motion.
    fn channels(&self) -> Channels;

    /// The whole catalogue of switchable effects, switched on or not.
    fn effects(&self) -> &'static [EffectInfo];

    /// Every parameter the optimiser may move: the core ones (no effect) and,
    /// for each effect, those a record can identify.
    fn parameters(&self) -> &'static [ParamInfo];

    fn is_enabled(&self, effect: EffectId) -> bool;

    /// Switches an effect on or off. Switching on keeps the present values of its
    /// parameters (the defaults unless changed), which are the fit's start.
    fn set_enabled(&mut self, effect: EffectId, on: bool);

    fn get(&self, param: ParamId) -> f64;

    /// Sets a parameter (already clamped to its bounds by the caller).
    fn set(&mut self, param: ParamId, value: f64);

    /// Drives the model with the record's inputs and predicts its outputs.
    fn simulate(&self, data: &Measurement, drive: Drive) -> Result<Prediction>;

    /// The drives this rig supports, the default first.
    fn drives(&self) -> &'static [Drive] {
        &[Drive::ClosedLoop, Drive::OpenLoop]
    }

    /// The velocity of the imposed motion, m/s: measured if the record has it.
    fn velocity(&self, data: &Measurement) -> Vec<f64>;

    /// The regimes a breakdown of the error and the diagnosis talk about.
    fn regimes(&self, data: &Measurement) -> Vec<RegimeFamily>;

    /// A column the model reconstructs from its quantum crossings before it
    /// drives the plant, when the column is quantised (an encoder).
    fn input_smoothing(&self) -> Option<&'static str> {
        None
    }

    /// Events whose instants the record resolves only to a sample or a
    /// quantum of its motion (a pedal's release onset: its clutch lets the
    /// damper go at once), with the samples within that uncertainty.
    fn events(&self, _data: &Measurement) -> Vec<Event> {
        Vec::new()
    }

    /// Per sample, whether the rig is at rest where its true outputs are
    /// known (a pedal on its stop: no force, no current, displacement 0);
    /// empty when the rig has no such state.
    fn at_rest(&self, _data: &Measurement) -> Vec<bool> {
        Vec::new()
    }

    /// The fastest motion a record of this rig plausibly shows, least and
    /// most, m/s: outside, its time column is in another unit.
    fn plausible_speed(&self) -> (f64, f64) {
        (1e-5, 100.0)
    }

    /// The least spread of the imposed motion that can show the rig's physics, SI.
    fn least_motion(&self) -> f64 {
        self.columns()
            .iter()
            .find(|c| c.name == self.channels().displacement)
            .and_then(|c| c.span)
            .map_or(0.0, |(least, _, _)| least)
    }

    /// The period of the rig's controller, when it has one whose updates
    /// fall on a grid (their phase against the record's clock matters).
    fn control_period(&self) -> Option<f64> {
        None
    }

    /// Where the controller's grid lies on the record's clock: its updates
    /// at `phase + n·period`, s.
    fn set_control_phase(&mut self, _phase: f64) {}

    fn control_phase(&self) -> f64 {
        0.0
    }

    /// Whether the rig's controller read the sensor the record logged
    /// (closed loop): the model's controller then reads the record's
    /// readings at its updates instead of its own noise-free ones, so that
    /// what the sensor's noise did through the loop is replayed, not missed.
    fn set_feedback_from_record(&mut self, _on: bool) {}

    fn feedback_from_record(&self) -> bool {
        false
    }

    /// How long a stretch the report's force loops show, s (`None`: the whole record).
    fn report_window(&self) -> Option<f64> {
        None
    }

    /// The calibrated model as a parameter file (JSON text).
    fn parameter_file(&self, comment: Option<String>) -> Result<String>;

    fn clone_box(&self) -> Box<dyn ModelUnderTest>;

    /// The effect of this name (`-` and `_` alike), or which ones there are.
    fn effect(&self, name: &str) -> Result<EffectId> {
        let wanted = name.trim().replace('-', "_");
        self.effects()
            .iter()
            .position(|e| e.name == wanted)
            .map(EffectId)
            .ok_or_else(|| MeasurementError::UnknownEffect {
                rig: self.rig(),
                name: name.trim().to_string(),
                known: self
                    .effects()
                    .iter()
                    .map(|e| e.name)
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    fn effect_name(&self, effect: EffectId) -> &'static str {
        self.effects()[effect.0].name
    }

    fn param(&self, param: ParamId) -> ParamInfo {
        self.parameters()[param.0]
    }

    /// The parameters that calibrate `effect`.
    fn effect_parameters(&self, effect: EffectId) -> Vec<ParamId> {
        parameters_where(self.parameters(), |p| p.effect == Some(effect))
    }

    /// Core parameters refitted whatever the effects are (e.g. a damper's
    /// yield and viscous coefficients); may be empty.
    fn base_parameters(&self) -> Vec<ParamId> {
        parameters_where(self.parameters(), |p| p.effect.is_none())
    }

    /// The enabled effects, in catalogue order.
    fn enabled(&self) -> Vec<EffectId> {
        (0..self.effects().len())
            .map(EffectId)
            .filter(|&e| self.is_enabled(e))
            .collect()
    }

    fn effect_kind(&self, effect: EffectId) -> EffectKind {
        self.effects()[effect.0].kind
    }

    /// The switched-off effects, in catalogue order: the candidates of a diagnosis.
    fn disabled(&self) -> Vec<EffectId> {
        (0..self.effects().len())
            .map(EffectId)
            .filter(|&e| !self.is_enabled(e))
            .collect()
    }

    /// The names of the enabled effects.
    fn enabled_names(&self) -> Vec<&'static str> {
        self.enabled()
            .into_iter()
            .map(|e| self.effect_name(e))
            .collect()
    }

    /// Every parameter fitted with the present effects switched on:
    /// base parameters, then each enabled effect's.
    fn fitted_parameters(&self) -> Vec<ParamId> {
        let mut out = self.base_parameters();
        for effect in self.enabled() {
            out.extend(self.effect_parameters(effect));
        }
        out
    }
}

fn parameters_where(catalogue: &[ParamInfo], keep: impl Fn(&ParamInfo) -> bool) -> Vec<ParamId> {
    (0..catalogue.len())
        .filter(|&k| keep(&catalogue[k]))
        .map(ParamId)
        .collect()
}

impl Clone for Box<dyn ModelUnderTest> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

impl std::fmt::Debug for dyn ModelUnderTest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} model ({})",
            self.rig(),
            self.enabled_names().join(",")
        )
    }
}
