//! How far a model is from a record: the force (and, closed loop, the
//! current) error over the samples scored, by regime and in the worst
//! windows; the same on data held out for validation.

use serde::Serialize;

use super::data::Measurement;
use super::error::{MeasurementError, Result};
use super::fit::Weights;
use super::model::{Drive, ModelUnderTest, Prediction, RegimeFamily};
use super::regimes::{ErrorStats, RegimeError, Window, breakdown, worst_windows};

/// How far the model is from a record, overall and by regime.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Comparison {
    pub source: String,
    pub drive: String,
    pub samples: usize,
    pub duration: f64,
    pub force: ErrorStats,
    /// Closed loop only: the coil current error, A.
    pub current: Option<ErrorStats>,
    /// Sensor noise estimated from the record (second differences).
    pub estimated_force_noise: f64,
    pub estimated_current_noise: f64,
    pub regimes: Vec<RegimeError>,
    pub worst_windows: Vec<Window>,
    #[serde(skip)]
    pub force_model: Vec<f64>,
    #[serde(skip)]
    pub current_model: Option<Vec<f64>>,
    #[serde(skip)]
    pub force_residual: Vec<f64>,
    #[serde(skip)]
    pub families: Vec<RegimeFamily>,
}

/// Runs the model on the record and measures the error (an offset, if
/// given, is added to the model force).
pub fn compare(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    drive: Drive,
    force_offset: f64,
) -> Result<Comparison> {
    let prediction = model.simulate(data, drive)?;
    comparison(model, data, prediction, drive, force_offset)
}

/// The error of a prediction of `data` (already made).
pub fn comparison(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    prediction: Prediction,
    drive: Drive,
    force_offset: f64,
) -> Result<Comparison> {
    let channels = model.channels();
    let measured = data.require(channels.force)?;
    let force_model: Vec<f64> = prediction.force.iter().map(|f| f + force_offset).collect();
    let residual: Vec<f64> = force_model
        .iter()
        .zip(measured)
        .map(|(m, y)| m - y)
        .collect();
    if residual.iter().any(|r| !r.is_finite()) {
        return Err(MeasurementError::Diverged);
    }
    let current = match (&prediction.current, data.channel(channels.command)) {
        (Some(m), Some(y)) => Some(ErrorStats::of(
            (m.iter().zip(y).enumerate())
                .filter(|(k, _)| data.command_used(*k))
                .map(|(_, (a, b))| a - b),
        )),
        _ => None,
    };
    let families = model.regimes(data);
    let w = Weights::estimate(data, model);
    let window = (data.duration() / 40.0).clamp(0.05, 1.0);
    Ok(Comparison {
        source: data.source.clone(),
        drive: drive.name().into(),
        samples: data.len(),
        duration: data.duration(),
        force: ErrorStats::of_used(&residual, data),
        current,
        estimated_force_noise: w.force_sigma,
        estimated_current_noise: w.current_sigma,
        regimes: breakdown(&families, &residual, &|k| data.used(k)),
        worst_windows: worst_windows(&data.time, &residual, &families, window, 5, &|k| {
            data.used(k)
        }),
        force_model,
        current_model: prediction.current,
        force_residual: residual,
        families,
    })
}

/// Data the model is checked on and never fitted to: another record, or the
/// end of the fitted one. The model runs over the whole record, so its state
/// is right where the scored part starts (the end of a pedal record starts
/// mid-press, with the controller and the hysteresis wound up).
#[derive(Clone, Debug)]
pub struct Validation {
    /// What the model runs over.
    pub data: Measurement,
    /// The first scored sample.
    pub from: usize,
    /// The scored part, `data[from..]`.
    pub scored: Measurement,
}

impl Validation {
    /// All of `data` scored.
    pub fn whole(data: Measurement) -> Self {
        Self {
            scored: data.clone(),
            data,
            from: 0,
        }
    }

    /// `data` from sample `from` on scored; the source says which part.
    pub fn tail(data: Measurement, from: usize) -> Self {
        let mut scored = data.slice(from.min(data.len())..data.len());
        let share = 100.0 * scored.len() as f64 / data.len().max(1) as f64;
        scored.source = format!("{} (last {share:.0} %)", data.source);
        Self { data, from, scored }
    }

    /// The model's error on the scored part.
    pub fn compare(
        &self,
        model: &dyn ModelUnderTest,
        drive: Drive,
        force_offset: f64,
    ) -> Result<Comparison> {
        let mut prediction = model.simulate(&self.data, drive)?;
        prediction
            .force
            .drain(..self.from.min(prediction.force.len()));
        if let Some(c) = &mut prediction.current {
            c.drain(..self.from.min(c.len()));
        }
        comparison(model, &self.scored, prediction, drive, force_offset)
    }
}
