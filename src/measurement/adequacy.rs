//! Is the model adequate? The final residual judged against the noise floor
//! the record itself shows, and analysed as system-identification tools do
//! (the residual's autocorrelation and its cross-correlation with the inputs,
//! each with its 99 % bound): at the noise, or unexplained, and then where
//! the residual lives.

use rayon::prelude::*;
use serde::Serialize;

use super::compare::Comparison;
use super::data::Measurement;
use super::fit;
use super::model::ModelUnderTest;
use super::noise::{self, NoiseEstimate};
use super::regimes::local_slope;
use super::signature::{Signature, Signatures};

/// A residual RMSE up to this multiple of the sensor noise is "at the
/// noise": the misfit left, √(RMSE² − σ²), is then smaller than the noise
/// itself. The floor is the sensor's white noise alone (`noise::white`), so
/// an estimate 25 % high still keeps "at the noise" below twice the real noise.
pub const AT_NOISE_RATIO: f64 = std::f64::consts::SQRT_2;

/// Two-sided 99 % quantile of the normal distribution.
const Z99: f64 = 2.576;

crate::catalogue! {
    serde;
    // The name is the JSON's and the report's CSS class; the description is
    // how a person reads it. (No doc comment: it would enter the schemas.)
    #[derive(Clone, Copy, Debug, PartialEq, Eq, schemars::JsonSchema)]
    pub enum Verdict {
        /// The residual is what the sensors' noise leaves: nothing more to learn from this record.
        AtNoise = "at-noise": "at the noise",
        /// The residual is above the noise and the catalogue does not explain it.
        Unexplained = "unexplained": "unexplained",
        /// The record does not move the rig enough to show its physics: no verdict on the model.
        NotExcited = "not-excited": "not excited",
    }
}

/// How a verdict reads once the residual analysis is taken in: the one
/// reading the report's verdict box, the message and the summaries all
/// come from. A residual at the noise in size that still correlates with an
/// input beyond its bound has a shape the noise does not have: it is not
/// shown, nor said to be, "at the noise" without that qualification.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Standing {
    /// At the noise, and independent of every input.
    AtNoise,
    /// At the noise in size, but correlated with an input.
    ShapeLeft,
    Unexplained,
    NotExcited,
}

impl Standing {
    pub fn of(verdict: Verdict, analysis: &ResidualAnalysis) -> Self {
        match verdict {
            Verdict::AtNoise if analysis.cross.iter().any(|c| !c.independent()) => {
                Standing::ShapeLeft
            }
            Verdict::AtNoise => Standing::AtNoise,
            Verdict::Unexplained => Standing::Unexplained,
            Verdict::NotExcited => Standing::NotExcited,
        }
    }

    /// The report's CSS class.
    pub fn name(self) -> &'static str {
        match self {
            Standing::ShapeLeft => "shape-left",
            Standing::AtNoise => Verdict::AtNoise.name(),
            Standing::Unexplained => Verdict::Unexplained.name(),
            Standing::NotExcited => Verdict::NotExcited.name(),
        }
    }

    /// As a person reads it.
    pub fn words(self) -> &'static str {
        match self {
            Standing::ShapeLeft => "at the noise in size, not in shape",
            Standing::AtNoise => Verdict::AtNoise.description(),
            Standing::Unexplained => Verdict::Unexplained.description(),
            Standing::NotExcited => Verdict::NotExcited.description(),
        }
    }

    /// What may be said when no change of the catalogue is significant:
    /// "nothing significant is missing" only of a residual that is noise.
    pub fn nothing_left(self) -> &'static str {
        match self {
            Standing::AtNoise => "nothing significant is missing",
            _ => "no change of the catalogue is significant",
        }
    }
}

/// The correlation of the residual with one input over lags, and its bound.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct CrossCorrelation {
    pub input: String,
    /// The largest |correlation| over the lags, with its sign.
    pub peak: f64,
    /// Lag of the peak, s (positive: the input leads the residual).
    pub lag: f64,
    /// 99 % bound for an independent residual (Bartlett, both autocorrelations).
    pub bound: f64,
    /// Correlation at lags −M..=M samples.
    pub values: Vec<f64>,
}

impl CrossCorrelation {
    pub fn independent(&self) -> bool {
        self.peak.abs() <= self.bound
    }
}

/// The residual analysis of system identification.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct ResidualAnalysis {
    /// Largest lag, samples (and its time, s).
    pub max_lag: usize,
    pub max_lag_time: f64,
    /// Autocorrelation at lags 0..=M.
    pub autocorrelation: Vec<f64>,
    /// 99 % bound of a white residual, ±2.58/√N.
    pub autocorrelation_bound: f64,
    /// Whether every autocorrelation at lags 1..=M lies within its bound.
    pub white: bool,
    pub cross: Vec<CrossCorrelation>,
}

/// The verdict on a model's residual.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Adequacy {
    /// Force noise floor estimated from the record, N: its sensor's white
    /// noise over the samples scored (`force_floor` has its uncertainty).
    pub noise_floor_rmse: f64,
    pub residual_rmse: f64,
    pub ratio: f64,
    pub verdict: Verdict,
    pub force_floor: NoiseEstimate,
    /// The same for the current, when the model predicts it (closed loop), A.
    pub current_noise_floor_rmse: Option<f64>,
    pub current_residual_rmse: Option<f64>,
    pub current_ratio: Option<f64>,
    /// Where the residual is largest: regimes with their RMSE, worst windows.
    pub lives_in: Vec<String>,
    pub residual_analysis: ResidualAnalysis,
    /// What the residual looks like (fitted when it is unexplained or has samples set apart).
    pub signatures: Vec<Signature>,
    /// The one it is named by, if one removes most of the misfit.
    pub signature: Option<Signature>,
    /// One paragraph a person reads.
    pub message: String,
}

/// The record's inputs a residual may depend on: motion, its rates, the command and its rate.
fn inputs(model: &dyn ModelUnderTest, data: &Measurement) -> Vec<(String, Vec<f64>)> {
    let channels = model.channels();
    let v = model.velocity(data);
    let a = local_slope(&data.time, &v, 0.005);
    let mut out = Vec::new();
    if let Some(x) = data.channel(channels.displacement) {
        out.push((channels.displacement.to_string(), x.to_vec()));
    }
    out.push(("velocity".to_string(), v));
    out.push(("acceleration".to_string(), a));
    if let Some(u) = data.channel(channels.command) {
        out.push((
            format!("{} rate", channels.command),
            local_slope(&data.time, u, 0.005),
        ));
        out.push((channels.command.to_string(), u.to_vec()));
    }
    out
}

fn standardised(y: &[f64]) -> Vec<f64> {
    let n = y.len().max(1) as f64;
    let mean = y.iter().sum::<f64>() / n;
    let sd = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    if sd > 0.0 {
        y.iter().map(|v| (v - mean) / sd).collect()
    } else {
        vec![0.0; y.len()]
    }
}

/// Correlation of standardised `a` and `b` at `lag` (b leading by `lag` samples if positive).
fn correlation_at(a: &[f64], b: &[f64], lag: isize) -> f64 {
    let n = a.len().min(b.len());
    let (lo, hi) = (lag.max(0) as usize, (n as isize + lag.min(0)) as usize);
    if lo >= hi {
        return 0.0;
    }
    // b[t - lag] for t in lo..hi, as one slice: no index check per product.
    let shifted = &b[(lo as isize - lag) as usize..(hi as isize - lag) as usize];
    fit::dot(&a[lo..hi], shifted) / n.max(1) as f64
}

/// The residual's autocorrelation and its cross-correlation with each input.
pub fn analyse(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    residual: &[f64],
) -> ResidualAnalysis {
    // A sample set apart says nothing about the residual's correlation.
    let residual: Vec<f64> = (residual.iter().enumerate())
        .map(|(k, r)| if data.used(k) { *r } else { 0.0 })
        .collect();
    let residual = residual.as_slice();
    let n = residual.len();
    let dt = if n > 1 {
        data.duration() / (n - 1) as f64
    } else {
        1.0
    };
    // Lags up to 50 ms: longer than the control period and the coil's lag.
    let max_lag = ((0.05 / dt).round() as usize).clamp(5, 200).min(n / 4);
    let e = standardised(residual);
    let autocorrelation: Vec<f64> = (0..=max_lag)
        .map(|k| correlation_at(&e, &e, k as isize))
        .collect();
    let bound = Z99 / (n.max(1) as f64).sqrt();
    let white = autocorrelation[1..].iter().all(|r| r.abs() <= bound);
    // In parallel: each input is O(samples × lags) and they are independent.
    let cross = inputs(model, data)
        .into_par_iter()
        .map(|(name, u)| {
            cross_correlation(name, &e, &standardised(&u), &autocorrelation, max_lag, dt)
        })
        .collect();
    ResidualAnalysis {
        max_lag,
        max_lag_time: max_lag as f64 * dt,
        autocorrelation,
        autocorrelation_bound: bound,
        white,
        cross,
    }
}

fn cross_correlation(
    name: String,
    e: &[f64],
    u: &[f64],
    e_auto: &[f64],
    max_lag: usize,
    dt: f64,
) -> CrossCorrelation {
    let m = max_lag as isize;
    let values: Vec<f64> = (-m..=m).map(|k| correlation_at(e, u, k)).collect();
    // Bartlett: var r_eu ≈ (1/N)·Σ_k ρ_e(k)·ρ_u(k), so a colored residual and a
    // colored input widen the bound as they should.
    let u_auto: Vec<f64> = (0..=max_lag)
        .map(|k| correlation_at(u, u, k as isize))
        .collect();
    let sum: f64 =
        e_auto[0] * u_auto[0] + 2.0 * (1..=max_lag).map(|k| e_auto[k] * u_auto[k]).sum::<f64>();
    let bound = Z99 * (sum.max(1.0) / e.len().max(1) as f64).sqrt();
    let (k, peak) = values
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map(|(k, v)| (k as isize - m, *v))
        .unwrap_or((0, 0.0));
    CrossCorrelation {
        input: name,
        peak,
        lag: k as f64 * dt,
        bound,
        values,
    }
}

/// Regimes where the RMSE is clearly above the overall, and the worst windows.
fn lives_in(cmp: &Comparison) -> Vec<String> {
    let overall = cmp.force.rmse.max(1e-300);
    let mut regimes: Vec<_> = cmp
        .regimes
        .iter()
        .filter(|r| r.force.samples > 0 && r.force.rmse > 1.2 * overall)
        .collect();
    regimes.sort_by(|a, b| b.force.rmse.total_cmp(&a.force.rmse));
    let mut out: Vec<String> = regimes
        .iter()
        .take(3)
        .map(|r| {
            format!(
                "{}={} (RMSE {:.3} N over {:.0} % of the samples)",
                r.family,
                r.regime,
                r.force.rmse,
                100.0 * r.share
            )
        })
        .collect();
    out.extend(cmp.worst_windows.iter().take(2).map(|w| {
        format!(
            "{:.3}–{:.3} s (MAE {:.3} N{})",
            w.start,
            w.end,
            w.mae_force,
            if w.regimes.is_empty() {
                String::new()
            } else {
                format!(", {}", w.regimes.join(", "))
            }
        )
    }));
    out
}

/// The verdict on the residual of `cmp` (the model on `data`): at the noise
/// when the force residual, and the current's if predicted, are within
/// [`AT_NOISE_RATIO`] of their floors.
pub fn judge(model: &dyn ModelUnderTest, data: &Measurement, cmp: &Comparison) -> Adequacy {
    let channels = model.channels();
    let used = |k: usize| data.used(k);
    let force = data.channel(channels.force).unwrap_or(&[]);
    let floor = noise::white(force, &used);
    let sigma = fit::Weights::at_least(force, floor.sigma);
    let rmse = cmp.force.rmse;
    let ratio = rmse / sigma;
    let current = match (&cmp.current, data.channel(channels.command)) {
        (Some(stats), Some(i)) => {
            let f = fit::Weights::at_least(i, noise::white(i, &used).sigma);
            Some((f, stats.rmse, stats.rmse / f))
        }
        _ => None,
    };
    let current_ok = current.is_none_or(|(_, _, r)| r <= AT_NOISE_RATIO);
    let excitation = super::screen::excitation(data, model);
    let verdict = if !excitation.excited {
        Verdict::NotExcited
    } else if ratio <= AT_NOISE_RATIO && current_ok {
        Verdict::AtNoise
    } else {
        Verdict::Unexplained
    };
    let analysis = analyse(model, data, &cmp.force_residual);
    let lives = lives_in(cmp);
    let mut adequacy = Adequacy {
        noise_floor_rmse: sigma,
        residual_rmse: rmse,
        ratio,
        verdict,
        force_floor: floor,
        current_noise_floor_rmse: current.map(|c| c.0),
        current_residual_rmse: current.map(|c| c.1),
        current_ratio: current.map(|c| c.2),
        lives_in: lives,
        residual_analysis: analysis,
        signatures: Vec::new(),
        signature: None,
        message: excitation.message,
    };
    if verdict != Verdict::NotExcited {
        adequacy.message = adequacy.describe();
    }
    adequacy
}

impl Adequacy {
    /// The verdict with the residual analysis taken in ([`Standing`]).
    pub fn standing(&self) -> Standing {
        Standing::of(self.verdict, &self.residual_analysis)
    }

    /// The verdict in words, with the figures behind it.
    fn describe(&self) -> String {
        let (rmse, sigma, ratio) = (self.residual_rmse, self.noise_floor_rmse, self.ratio);
        let mut m = message(
            self.verdict,
            rmse,
            sigma,
            ratio,
            &self.lives_in,
            &self.residual_analysis,
        );
        if let (Some(f), Some(r), Some(q)) = (
            self.current_noise_floor_rmse,
            self.current_residual_rmse,
            self.current_ratio,
        ) {
            m.push_str(&format!(
                "; current RMSE {:.2} mA against {:.2} mA ({q:.2})",
                1e3 * r,
                1e3 * f
            ));
            if ratio <= AT_NOISE_RATIO && q > AT_NOISE_RATIO {
                m.push_str(
                    "; the force is at the noise but the current is not: the rig's controller may have acted on a noisy current sensor at instants the record does not sample (its updates fall between the samples)",
                );
            }
        }
        m
    }

    /// With the residual's signatures, the named one said in the message:
    /// "unexplained …; it looks like a delay of the force reading of 8 ± 1 ms".
    /// A residual within [`AT_NOISE_RATIO`] of the noise that a signature
    /// tells (see [`super::signature::Signature::told`]) has a shape, not
    /// noise: it is unexplained.
    pub fn with_signatures(mut self, mut found: Signatures) -> Self {
        if self.verdict == Verdict::AtNoise && found.named.as_ref().is_some_and(|s| s.told) {
            self.verdict = Verdict::Unexplained;
            self.message = self.describe();
        }
        // At the noise, a shape the record does not tell is not named.
        if self.verdict == Verdict::AtNoise
            && found
                .named
                .as_ref()
                .is_some_and(|s| !s.told && !s.is_set_apart())
        {
            found.named = found.all.iter().find(|s| s.is_set_apart()).cloned();
        }
        if let Some(s) = &found.named {
            let said = match self.verdict {
                Verdict::Unexplained if s.explained > 0.0 => format!(
                    "; it looks like {} ({:.0} % of the misfit beyond the noise)",
                    s.description,
                    100.0 * s.explained
                ),
                _ => format!("; {}", s.description),
            };
            self.message.push_str(&said);
        } else if self.verdict == Verdict::Unexplained
            && let Some(best) = found.all.first()
        {
            self.message.push_str(&format!(
                "; no signature fits (the closest, {}, removes {:.0} % of the misfit)",
                best.name,
                100.0 * best.explained
            ));
        }
        self.signature = found.named;
        self.signatures = found.all;
        self
    }
}

fn message(
    verdict: Verdict,
    rmse: f64,
    noise: f64,
    ratio: f64,
    lives: &[String],
    analysis: &ResidualAnalysis,
) -> String {
    let figures = format!("force RMSE {rmse:.3} N against a noise floor of {noise:.3} N");
    let mut correlated: Vec<&CrossCorrelation> =
        analysis.cross.iter().filter(|c| !c.independent()).collect();
    correlated.sort_by(|a, b| b.peak.abs().total_cmp(&a.peak.abs()));
    let with: Vec<String> = correlated
        .iter()
        .take(3)
        .map(|c| {
            format!(
                "{} (r = {:+.2} at {:+.0} ms, bound {:.2})",
                c.input,
                c.peak,
                1e3 * c.lag,
                c.bound
            )
        })
        .collect();
    match verdict {
        Verdict::NotExcited => figures,
        Verdict::AtNoise => {
            let words = Standing::of(verdict, analysis).words();
            let mut m = format!("{words}: {figures} (ratio {ratio:.2})");
            if !with.is_empty() {
                m.push_str(&format!(
                    "; the residual still correlates with {}, which noise would not",
                    with.join(", ")
                ));
            }
            m
        }
        Verdict::Unexplained => {
            let mut m = format!("unexplained: {figures}, {ratio:.1} times the noise");
            if !lives.is_empty() {
                m.push_str(&format!("; it lives in {}", lives.join("; ")));
            }
            if !with.is_empty() {
                m.push_str(&format!("; it correlates with {}", with.join(", ")));
            }
            if !analysis.white {
                let lag1 = analysis.autocorrelation.get(1).copied().unwrap_or(0.0);
                m.push_str(&format!(
                    "; it is not white (autocorrelation {lag1:.2} at one sample, bound {:.3})",
                    analysis.autocorrelation_bound
                ));
            }
            m
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn analysis(peak: f64) -> ResidualAnalysis {
        ResidualAnalysis {
            max_lag: 1,
            max_lag_time: 0.001,
            autocorrelation: vec![1.0, 0.0],
            autocorrelation_bound: 0.05,
            white: true,
            cross: vec![CrossCorrelation {
                input: "coil_current rate".into(),
                peak,
                lag: -0.05,
                bound: 0.05,
                values: vec![0.0, peak, 0.0],
            }],
        }
    }

    /// The box, the message and the summary read one standing: a residual
    /// at the noise that still correlates with an input is not "at the noise".
    #[test]
    fn a_correlated_residual_is_not_at_the_noise() {
        let (clean, correlated) = (analysis(0.01), analysis(0.06));
        assert_eq!(Standing::of(Verdict::AtNoise, &clean), Standing::AtNoise);
        let s = Standing::of(Verdict::AtNoise, &correlated);
        assert_eq!(s, Standing::ShapeLeft);
        assert_ne!(s.name(), Verdict::AtNoise.name());
        assert_ne!(s.nothing_left(), Standing::AtNoise.nothing_left());
        let m = message(Verdict::AtNoise, 1.04, 0.99, 1.05, &[], &correlated);
        assert!(m.starts_with(s.words()), "{m}");
        assert!(m.contains("still correlates with coil_current rate"), "{m}");
        let m = message(Verdict::AtNoise, 1.04, 0.99, 1.05, &[], &clean);
        assert!(m.starts_with("at the noise:"), "{m}");
    }
}
