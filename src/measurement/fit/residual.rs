//! The weighted residual a fit minimises: each channel divided by its
//! sensor's noise, the noise estimated from the record; its cost and its
//! correlation time.

use nalgebra::DVectorView;
use serde::Serialize;

use crate::measurement::data::Measurement;
use crate::measurement::model::{Channels, ModelUnderTest, Prediction};
use crate::measurement::noise;
use crate::measurement::select::Floor;

/// Residual weights: the residual of a channel is divided by its noise level.
#[derive(Clone, Copy, Debug, Serialize, schemars::JsonSchema)]
pub struct Weights {
    /// Force sensor noise, N.
    pub force_sigma: f64,
    /// Current sensor noise, A (used when the drive predicts the current).
    pub current_sigma: f64,
    /// Their standard errors (how well the record tells them).
    pub force_error: f64,
    pub current_error: f64,
    /// What the drive's own inputs leave uncertain in the force, N RMS: in
    /// open loop, what replaying the model's own run logged as the record misses (0 closed loop).
    pub force_replay: f64,
}

impl Weights {
    /// Sensor noise estimated from the record itself (its high-frequency
    /// part, [`noise::white`], over the samples it scores) on the rig's force
    /// and command channels.
    pub fn estimate(data: &Measurement, model: &dyn ModelUnderTest) -> Self {
        let channels = model.channels();
        let floor = |name: &str| {
            let y = data.channel(name).unwrap_or(&[]);
            let e = noise::white(y, &|k| data.used(k));
            let sigma = Self::at_least(y, e.sigma);
            (sigma, e.std_error.min(sigma))
        };
        let (force_sigma, force_error) = floor(channels.force);
        let (current_sigma, current_error) = floor(channels.command);
        Self {
            force_sigma,
            current_sigma,
            force_error,
            current_error,
            force_replay: 0.0,
        }
    }

    /// The two floors as the selection rule takes them.
    pub fn floors(&self) -> (Floor, Floor) {
        (
            Floor {
                sigma: self.force_sigma,
                std_error: self.force_error,
                replay: self.force_replay,
            },
            Floor {
                sigma: self.current_sigma,
                std_error: self.current_error,
                replay: 0.0,
            },
        )
    }

    /// A noise level kept above 10⁻⁴ of the signal's RMS (a noise-free record
    /// still needs a finite weight).
    pub fn at_least(y: &[f64], sigma: f64) -> f64 {
        let rms = (y.iter().map(|v| v * v).sum::<f64>() / y.len().max(1) as f64).sqrt();
        sigma.max(1e-4 * rms).max(1e-9)
    }
}

/// Weighted residuals of a prediction: force rows, then current rows if predicted.
pub fn weighted_residual(
    data: &Measurement,
    prediction: &Prediction,
    offset: f64,
    weights: &Weights,
    channels: &Channels,
) -> Vec<f64> {
    let f = data.channel(channels.force).unwrap_or(&[]);
    // A sample set apart (a spike, a clipped reading, an event's instant) weighs nothing.
    let scored = |k: usize, r: f64| if data.used(k) { r } else { 0.0 };
    let mut r: Vec<f64> = (prediction.force.iter().zip(f).enumerate())
        .map(|(k, (m, y))| scored(k, (m + offset - y) / weights.force_sigma))
        .collect();
    if let (Some(ic), Some(im)) = (&prediction.current, data.channel(channels.command)) {
        r.extend((ic.iter().zip(im).enumerate()).map(|(k, (m, y))| {
            if data.command_used(k) {
                (m - y) / weights.current_sigma
            } else {
                0.0
            }
        }));
    }
    r
}

/// Σ aᵢ·bᵢ over the common length, by nalgebra's dot product (eight partial
/// sums: the lag sums below are the measurement's longest loops).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    DVectorView::from_slice(&a[..n], n).dot(&DVectorView::from_slice(&b[..n], n))
}

/// Integrated autocorrelation time of a residual, in samples (≥ 1).
pub fn correlation_time(r: &[f64]) -> f64 {
    let n = r.len();
    if n < 10 {
        return 1.0;
    }
    let mean = r.iter().sum::<f64>() / n as f64;
    let centred: Vec<f64> = r.iter().map(|v| v - mean).collect();
    let var = dot(&centred, &centred) / n as f64;
    if var <= 0.0 {
        return 1.0;
    }
    let mut tau = 1.0;
    let max_lag = (n / 10).min(2000);
    for lag in 1..max_lag {
        let c = dot(&centred[..n - lag], &centred[lag..]) / (n as f64 * var);
        if c < 0.05 {
            break;
        }
        tau += 2.0 * c;
    }
    tau
}

pub(super) fn cost(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// ½·Σr²: the weighted cost of a residual.
pub fn weighted_cost(r: &[f64]) -> f64 {
    cost(r)
}
