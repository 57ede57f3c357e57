//! What a residual looks like when the catalogue does not explain it: a small
//! set of signatures of things outside any rig's catalogue, each fitted with
//! one number and judged by the share of the force misfit beyond the noise it
//! removes. A signature is a diagnosis, never a change to the model.
//!
//! - `delay`: the measured force is the model's shifted in time (a slow
//!   sensor or logger), fitted by scanning the shift (sub-sample, parabolic);
//! - `low-pass`: the measured force is the model's through a first-order
//!   filter (an amplifier's bandwidth);
//! - `drift`: the residual has a trend over time (a warming load cell);
//! - `play`: the force follows the imposed motion late after each reversal
//!   (free travel between where the motion is measured and the rig): the
//!   model re-run on the motion through a backlash of the fitted width;
//! - `outliers` and `clipping`: readings the screening set apart.

use serde::Serialize;

use super::data::{Apart, Measurement};
use super::error::Result;
use super::model::{Drive, ModelUnderTest, Prediction};
use super::parallel;
use super::select::{Floor, chi2_threshold};

/// A signature is named when it removes at least this share of the force
/// misfit beyond the noise.
pub const NAMED_SHARE: f64 = 0.5;

/// One signature fitted to the residual.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Signature {
    /// `delay`, `low-pass`, `drift`, `play`, `outliers`, `clipping`.
    pub name: &'static str,
    /// Share of the force misfit beyond the noise (MSE − σ²) it removes.
    pub explained: f64,
    /// The force MSE it removes, N², and that as a χ² with one degree of
    /// freedom (the residual's correlation time counted).
    pub removed: f64,
    pub chi2: f64,
    /// Whether the record tells it: named by its share, significant at
    /// p = 0.001 and an RMS change the noise floor resolves (the selection
    /// rule's effect size, [`Floor::least_change`]).
    pub told: bool,
    /// Its one number and standard error, in `unit`.
    pub value: f64,
    pub std_error: f64,
    pub unit: &'static str,
    /// "a delay of the force sensor of 8 ± 1 ms".
    pub description: String,
}

impl Signature {
    /// Readings the screening set apart (outliers, clipping), not a shape fitted to the residual.
    pub fn is_set_apart(&self) -> bool {
        matches!(self.name, "outliers" | "clipping")
    }
}

/// The signatures of a residual and the one it is named by, if any.
#[derive(Clone, Debug, Default, Serialize, schemars::JsonSchema)]
pub struct Signatures {
    pub all: Vec<Signature>,
    pub named: Option<Signature>,
}

/// What the signatures are fitted to: the measured force, the model's, which
/// samples count, the noise.
struct Target<'a> {
    measured: &'a [f64],
    time: &'a [f64],
    used: Vec<bool>,
    sigma: f64,
}

impl Target<'_> {
    fn mse(&self, model: &[f64]) -> f64 {
        let (mut s, mut n) = (0.0, 0usize);
        for ((m, y), _) in (model.iter().zip(self.measured).zip(&self.used)).filter(|(_, u)| **u) {
            s += (m - y).powi(2);
            n += 1;
        }
        s / n.max(1) as f64
    }

    fn scored(&self) -> usize {
        self.used.iter().filter(|u| **u).count()
    }
}

/// The signatures of `prediction`'s force residual on `data`, against the
/// force's noise `floor`.
pub fn examine(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    drive: Drive,
    prediction: &Prediction,
    floor: &Floor,
    correlation_time: f64,
) -> Result<Signatures> {
    let sigma = floor.sigma;
    let channels = model.channels();
    let Some(measured) = data.channel(channels.force) else {
        return Ok(Signatures::default());
    };
    let target = Target {
        measured,
        time: &data.time,
        used: (0..data.len()).map(|k| data.used(k)).collect(),
        sigma,
    };
    let base = target.mse(&prediction.force);
    // Within the noise there is nothing beyond it to explain.
    let excess = base - sigma * sigma;
    let share = |mse: f64| {
        if excess > 0.0 {
            ((base - mse) / excess).clamp(0.0, 1.0)
        } else {
            0.0
        }
    };
    let tau = correlation_time.max(1.0);
    let mut all = vec![
        delay(&target, &prediction.force, tau, &share),
        low_pass(&target, &prediction.force, &share),
        drift(&target, &prediction.force, &share),
        play(model, data, drive, &target, &share)?,
    ];
    let scored = target.scored() as f64;
    for s in &mut all {
        s.removed = s.explained * excess.max(0.0);
        s.chi2 = s.removed * scored / (sigma * sigma * tau);
        s.told = s.explained >= NAMED_SHARE
            && s.chi2 > chi2_threshold(1)
            && s.removed.sqrt() >= floor.least_change();
    }
    all.extend(set_apart(data));
    all.sort_by(|a, b| b.explained.total_cmp(&a.explained));
    let named = all
        .iter()
        .find(|s| s.explained >= NAMED_SHARE)
        .or_else(|| all.iter().find(|s| s.name == "clipping"))
        .or_else(|| all.iter().find(|s| s.name == "outliers"))
        .cloned();
    Ok(Signatures { all, named })
}

/// `f(x)` minimised over a grid and refined by a parabola through the best
/// point and its neighbours: (argmin, min, curvature f'').
fn scan(grid: &[f64], f: impl Fn(f64) -> f64) -> (f64, f64, f64) {
    let values: Vec<f64> = grid.iter().map(|&x| f(x)).collect();
    let k = (0..grid.len())
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap_or(0);
    if k == 0 || k + 1 >= grid.len() {
        return (grid[k], values[k], 0.0);
    }
    let (x0, x1, x2) = (grid[k - 1], grid[k], grid[k + 1]);
    let (y0, y1, y2) = (values[k - 1], values[k], values[k + 1]);
    // Parabola through three points (equal spacing not assumed).
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    if a <= 0.0 {
        return (x1, y1, 0.0);
    }
    let x = (-b / (2.0 * a)).clamp(x0, x2);
    let y = f(x);
    if y < y1 {
        (x, y, 2.0 * a)
    } else {
        (x1, y1, 2.0 * a)
    }
}

/// The model's force shifted later by `d` seconds (interpolated on the record's time).
fn shifted(time: &[f64], y: &[f64], d: f64) -> Vec<f64> {
    let mut j = 0;
    time.iter()
        .map(|&t| {
            let at = t - d;
            while j + 2 < time.len() && time[j + 1] < at {
                j += 1;
            }
            while j > 0 && time[j] > at {
                j -= 1;
            }
            let (t0, t1) = (time[j], time[(j + 1).min(time.len() - 1)]);
            if t1 > t0 {
                let u = ((at - t0) / (t1 - t0)).clamp(0.0, 1.0);
                y[j] + u * (y[(j + 1).min(y.len() - 1)] - y[j])
            } else {
                y[j]
            }
        })
        .collect()
}

fn sample_step(time: &[f64]) -> f64 {
    if time.len() < 2 {
        return 1e-3;
    }
    (time[time.len() - 1] - time[0]) / (time.len() - 1) as f64
}

fn delay(target: &Target, model: &[f64], tau: f64, share: &dyn Fn(f64) -> f64) -> Signature {
    let dt = sample_step(target.time);
    let reach = 0.03f64.max(3.0 * dt);
    let steps = (reach / dt).ceil() as i64;
    let grid: Vec<f64> = (-steps..=steps).map(|k| k as f64 * dt).collect();
    let (d, mse, curvature) = scan(&grid, |d| target.mse(&shifted(target.time, model, d)));
    // Gauss–Newton: var(d) = 2σ²τ / (N·MSE''), the residual's correlation time included.
    let n = target.scored() as f64;
    let se = if curvature > 0.0 {
        (2.0 * target.sigma.powi(2) * tau / (n * curvature)).sqrt()
    } else {
        f64::INFINITY
    };
    Signature {
        name: "delay",
        explained: share(mse),
        removed: 0.0,
        chi2: 0.0,
        told: false,
        value: 1e3 * d,
        std_error: 1e3 * se.max(0.1 * dt),
        unit: "ms",
        description: format!(
            "a delay of the force reading of {:.1} ± {:.1} ms ({} the model's)",
            1e3 * d,
            1e3 * se.max(0.1 * dt),
            if d >= 0.0 { "behind" } else { "ahead of" }
        ),
    }
}

/// The model's force through a first-order low-pass of cut-off `fc` (exact
/// for a signal held over each sample).
fn filtered(time: &[f64], y: &[f64], fc: f64) -> Vec<f64> {
    let tau = 1.0 / (std::f64::consts::TAU * fc);
    let mut out = Vec::with_capacity(y.len());
    let mut state = y.first().copied().unwrap_or(0.0);
    for k in 0..y.len() {
        if k > 0 {
            let a = (-(time[k] - time[k - 1]) / tau).exp();
            state = y[k - 1] + (state - y[k - 1]) * a;
        }
        out.push(state);
    }
    out
}

fn low_pass(target: &Target, model: &[f64], share: &dyn Fn(f64) -> f64) -> Signature {
    let dt = sample_step(target.time);
    let nyquist = 0.5 / dt;
    // Log-spaced cut-offs from 1 Hz to half the Nyquist frequency.
    let grid: Vec<f64> = (0..40)
        .map(|k| (k as f64 / 39.0 * (0.5 * nyquist).ln()).exp())
        .filter(|f| *f >= 1.0)
        .collect();
    let (log_fc, mse, _) = scan(&grid.iter().map(|f| f.ln()).collect::<Vec<_>>(), |l| {
        target.mse(&filtered(target.time, model, l.exp()))
    });
    let fc = log_fc.exp();
    Signature {
        name: "low-pass",
        explained: share(mse),
        removed: 0.0,
        chi2: 0.0,
        told: false,
        value: fc,
        std_error: f64::NAN,
        unit: "Hz",
        description: format!("a low-pass on the force reading with a cut-off near {fc:.0} Hz"),
    }
}

fn drift(target: &Target, model: &[f64], share: &dyn Fn(f64) -> f64) -> Signature {
    // r = a + b·t by least squares over the scored samples, against r = a alone.
    let (mut n, mut st, mut sr, mut stt, mut str_) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let scored = (model.iter().zip(target.measured).zip(target.time))
        .zip(&target.used)
        .filter(|(_, used)| **used);
    for (((m, y), &t), _) in scored {
        let r = y - m;
        n += 1.0;
        st += t;
        sr += r;
        stt += t * t;
        str_ += t * r;
    }
    let den = n * stt - st * st;
    let slope = if den > 0.0 {
        (n * str_ - st * sr) / den
    } else {
        0.0
    };
    let intercept = (sr - slope * st) / n.max(1.0);
    let trend: Vec<f64> = (0..model.len())
        .map(|k| model[k] + intercept + slope * target.time[k])
        .collect();
    let offset: Vec<f64> = model.iter().map(|m| m + sr / n.max(1.0)).collect();
    // The slope's own part: what the trend removes beyond a constant offset.
    let (with_trend, with_offset) = (target.mse(&trend), target.mse(&offset));
    let base = target.mse(model);
    let own = if base > with_trend {
        (with_offset - with_trend) / (base - with_trend)
    } else {
        0.0
    };
    let span = slope
        * (target.time.last().copied().unwrap_or(0.0)
            - target.time.first().copied().unwrap_or(0.0));
    Signature {
        name: "drift",
        // A constant is an offset, in the catalogue: a trend counts as a drift
        // when its slope does a fifth of what it removes (a ramp from 0 does a quarter).
        explained: if own >= 0.2 { share(with_trend) } else { 0.0 },
        removed: 0.0,
        chi2: 0.0,
        told: false,
        value: span,
        std_error: f64::NAN,
        unit: "N",
        description: format!(
            "a drift of the force reading: {:+.2} N over the record ({:+.3} N/s)",
            span, slope
        ),
    }
}

/// Free travel of total width `width` between the measured motion `x` and the rig.
fn backlash(x: &[f64], width: f64) -> Vec<f64> {
    let mut side = x.first().copied().unwrap_or(0.0);
    x.iter()
        .map(|&s| {
            side = side.clamp(s - 0.5 * width, s + 0.5 * width);
            side
        })
        .collect()
}

fn play(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    drive: Drive,
    target: &Target,
    share: &dyn Fn(f64) -> f64,
) -> Result<Signature> {
    let name = model.channels().displacement;
    let Some(x) = data.channel(name) else {
        return Ok(none("play"));
    };
    let span = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Widths of 0.1 to 5 % of the stroke the record spans (0.12 to 6 mm on a pedal).
    let grid: Vec<f64> = [0.001, 0.002, 0.004, 0.008, 0.016, 0.025, 0.035, 0.05]
        .iter()
        .map(|f| f * span)
        .collect();
    let mse = |width: f64| -> Result<f64> {
        let mut moved = data.clone();
        moved.channels.insert(name.to_string(), backlash(x, width));
        Ok(target.mse(&model.simulate(&moved, drive)?.force))
    };
    let values = parallel::map(&grid, "fitting a play", |&w| mse(w))
        .into_iter()
        .collect::<Result<Vec<f64>>>()?;
    let k = (0..grid.len())
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap_or(0);
    let width = grid[k];
    Ok(Signature {
        name: "play",
        explained: share(values[k]),
        removed: 0.0,
        chi2: 0.0,
        told: false,
        value: 1e3 * width,
        std_error: f64::NAN,
        unit: "mm",
        description: format!(
            "play (free travel) of about {:.2} mm between where the motion is measured and the rig: the force follows each reversal late",
            1e3 * width
        ),
    })
}

fn none(name: &'static str) -> Signature {
    Signature {
        name,
        explained: 0.0,
        removed: 0.0,
        chi2: 0.0,
        told: false,
        value: f64::NAN,
        std_error: f64::NAN,
        unit: "",
        description: String::new(),
    }
}

/// Outliers and clipped readings the screening set apart, as signatures of their own.
fn set_apart(data: &Measurement) -> Vec<Signature> {
    let count = |what: Apart| data.apart.iter().filter(|a| **a == what).count();
    let mut out = Vec::new();
    for (what, name, text) in [
        (
            Apart::Outlier,
            "outliers",
            "spikes: force readings far from their neighbours",
        ),
        (
            Apart::Clipped,
            "clipping",
            "readings stuck at a limit of their channel",
        ),
    ] {
        let n = count(what);
        if n > 0 {
            out.push(Signature {
                name,
                explained: 0.0,
                removed: 0.0,
                chi2: 0.0,
                told: false,
                value: n as f64,
                std_error: 0.0,
                unit: "samples",
                description: format!("{text} ({n} samples, set apart)"),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target<'a>(measured: &'a [f64], time: &'a [f64]) -> Target<'a> {
        Target {
            measured,
            time,
            used: vec![true; measured.len()],
            sigma: 0.01,
        }
    }

    #[test]
    fn a_delay_and_a_low_pass_are_told_apart() {
        let time: Vec<f64> = (0..4000).map(|k| k as f64 * 1e-3).collect();
        // Presses with sharp corners: a triangle wave at 2 Hz, 400 N.
        let model: Vec<f64> = time
            .iter()
            .map(|t| 400.0 * (1.0 - (2.0 * (2.0 * t).fract() - 1.0).abs()))
            .collect();
        let late = shifted(&time, &model, 0.008);
        let t = target(&late, &time);
        let base = t.mse(&model);
        let share = |mse: f64| (base - mse) / base;
        let d = delay(&t, &model, 1.0, &share);
        assert!((d.value - 8.0).abs() < 0.2, "{d:?}");
        assert!(d.explained > 0.99);
        let lp = filtered(&time, &model, 20.0);
        let t = target(&lp, &time);
        let base = t.mse(&model);
        let share = |mse: f64| (base - mse) / base;
        let l = low_pass(&t, &model, &share);
        let d = delay(&t, &model, 1.0, &share);
        assert!((l.value - 20.0).abs() < 3.0, "{l:?}");
        assert!(l.explained > d.explained, "{l:?} {d:?}");
    }

    #[test]
    fn a_trend_is_a_drift_and_a_constant_is_not() {
        let time: Vec<f64> = (0..1000).map(|k| k as f64 * 1e-2).collect();
        let model = vec![0.0; 1000];
        let trend = time.clone();
        let t = target(&trend, &time);
        let base = t.mse(&model);
        let d = drift(&t, &model, &|mse| (base - mse) / base);
        assert!(d.explained > 0.9 && (d.value - 9.99).abs() < 0.01, "{d:?}");
        let constant = vec![3.0; 1000];
        let t = target(&constant, &time);
        let base = t.mse(&model);
        let d = drift(&t, &model, &|mse| (base - mse) / base);
        assert!(d.explained < 0.01, "{d:?}");
    }
}
