//! The model under test: what the compare / diagnose / fit / calibrate
//! machinery needs from a rig, and nothing more.
//!
//! A rig (the pedal simulator of the paper, a bare damper on a test machine,
//! ...) implements [`ModelUnderTest`]: it names its measurement columns, its
//! catalogue of switchable effects, the parameters that calibrate each
//! effect, how to simulate the measured record and how to split a record
//! into regimes. Everything else (residuals, regime breakdowns,
//! Levenberg–Marquardt fitting, significance, the calibrate loop, reports)
//! is generic and lives next to this file.

use super::data::Measurement;

/// Physical quantity of a column, for unit conversion on reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// s
    Time,
    /// m
    Length,
    /// m/s
    Velocity,
    /// m/s² (or uncalibrated)
    Acceleration,
    /// N
    Force,
    /// A
    Current,
    /// V
    Voltage,
    /// 1 (a fraction; `%` accepted)
    Ratio,
    /// N·m
    Torque,
    /// Current or voltage, whichever the rig's command is (A or V).
    Command,
}

/// One column a rig reads from a measurement file (besides `time`).
#[derive(Clone, Copy, Debug)]
pub struct ColumnDef {
    /// Canonical name in files and on the command line, e.g. `pedal_force`.
    pub name: &'static str,
    pub quantity: Quantity,
    pub required: bool,
}

/// One switchable effect of a rig's catalogue.
#[derive(Clone, Debug)]
pub struct EffectInfo {
    /// Name on the command line and in reports, e.g. `coil_lag`.
    pub name: String,
    /// One line of physics.
    pub description: String,
}

/// How a fitted parameter is mapped to the optimiser's unknown.
pub use crate::params::registry::Transform;

/// A parameter the optimiser may move. `id` is private to the rig that made it.
#[derive(Clone, Debug)]
pub struct ParamHandle {
    /// Path as in the parameter file, e.g. `plant.spring.stiffness`.
    pub name: String,
    pub unit: &'static str,
    /// The effect it belongs to (`None` for a nuisance parameter).
    pub effect: Option<String>,
    /// Rig-private index.
    pub id: usize,
    pub transform: Transform,
    /// Typical magnitude: finite-difference steps and "could the data tell" tests use it.
    pub scale: f64,
    /// Hard bounds in physical units.
    pub lower: f64,
    pub upper: f64,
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

/// A rig's model: the pedal simulator ([`super::pedal::PedalModel`]) or another rig.
///
/// Implementations are plain values (parameters plus effect switches); the
/// machinery clones them ([`ModelUnderTest::clone_box`]) to try candidates in parallel.
pub trait ModelUnderTest: Send + Sync {
    /// Rig name, e.g. `pedal` or `damper`.
    fn rig(&self) -> &'static str;

    /// The columns a record of this rig has (besides `time`).
    fn columns(&self) -> Vec<ColumnDef>;

    /// The whole catalogue of switchable effects, switched on or not.
    fn effects(&self) -> Vec<EffectInfo>;

    fn is_enabled(&self, effect: &str) -> bool;

    /// Switch an effect on or off. Switching on keeps the present values of its
    /// parameters (the defaults unless changed), which are the fit's start.
    fn set_enabled(&mut self, effect: &str, on: bool) -> Result<(), String>;

    /// The parameters that calibrate `effect` (a subset of its parameters:
    /// those a record can identify). Empty for an unknown effect.
    fn effect_parameters(&self, effect: &str) -> Vec<ParamHandle>;

    /// Core parameters refitted whatever the effects are (e.g. a damper's
    /// yield and viscous coefficients); may be empty.
    fn base_parameters(&self) -> Vec<ParamHandle> {
        Vec::new()
    }

    fn get(&self, param: &ParamHandle) -> f64;

    /// Sets a parameter (already clamped to its bounds by the caller).
    fn set(&mut self, param: &ParamHandle, value: f64);

    /// Drives the model with the record's inputs and predicts its outputs.
    fn simulate(&self, data: &Measurement, drive: Drive) -> Result<Prediction, String>;

    /// The drives this rig supports, the default first.
    fn drives(&self) -> Vec<Drive> {
        vec![Drive::ClosedLoop, Drive::OpenLoop]
    }

    /// The regimes a breakdown of the error and the diagnosis talk about.
    fn regimes(&self, data: &Measurement) -> Vec<RegimeFamily>;

    /// The calibrated model as a parameter file (JSON text).
    fn parameter_file(&self, comment: Option<String>) -> String;

    /// The enabled effects, in catalogue order.
    fn enabled(&self) -> Vec<String> {
        self.effects()
            .into_iter()
            .map(|e| e.name)
            .filter(|n| self.is_enabled(n))
            .collect()
    }

    /// Every parameter fitted with the present effects switched on:
    /// base parameters, then each enabled effect's.
    fn fitted_parameters(&self) -> Vec<ParamHandle> {
        let mut out = self.base_parameters();
        for effect in self.enabled() {
            out.extend(self.effect_parameters(&effect));
        }
        out
    }

    fn clone_box(&self) -> Box<dyn ModelUnderTest>;
}

impl Clone for Box<dyn ModelUnderTest> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

impl std::fmt::Debug for dyn ModelUnderTest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} model ({})", self.rig(), self.enabled().join(","))
    }
}
