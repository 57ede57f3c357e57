//! Helpers rigs use to define their regimes, and the error broken down by regime.

use serde::Serialize;

use super::model::RegimeFamily;

/// Least-squares slope of `y` over a centred window of ±`half_width` seconds
/// (works on non-uniform time; robust to sensor noise and encoder steps).
pub fn local_slope(time: &[f64], y: &[f64], half_width: f64) -> Vec<f64> {
    local_line(time, y, half_width)
        .into_iter()
        .map(|(_, s)| s)
        .collect()
}

/// Local least-squares line over ±`half_width` s: (value, slope) at each sample.
/// The value is a zero-phase smoothing of `y` that keeps ramps unbiased.
pub fn local_line(time: &[f64], y: &[f64], half_width: f64) -> Vec<(f64, f64)> {
    let n = time.len().min(y.len());
    let mut out = vec![(0.0, 0.0); n];
    let (mut lo, mut hi) = (0usize, 0usize);
    // Running sums over [lo, hi) for t, y, t², t·y, relative to a local origin.
    for k in 0..n {
        let t0 = time[k];
        while lo < n && time[lo] < t0 - half_width {
            lo += 1;
        }
        while hi < n && time[hi] <= t0 + half_width {
            hi += 1;
        }
        let (mut st, mut sy, mut stt, mut sty) = (0.0, 0.0, 0.0, 0.0);
        let m = (hi - lo) as f64;
        for j in lo..hi {
            let t = time[j] - t0;
            st += t;
            sy += y[j];
            stt += t * t;
            sty += t * y[j];
        }
        let den = m * stt - st * st;
        out[k] = if m >= 2.0 && den > 0.0 {
            let slope = (m * sty - st * sy) / den;
            ((sy - slope * st) / m, slope)
        } else {
            (y[k], 0.0)
        };
    }
    out
}

/// A regime family from a per-sample classification.
pub fn classify(
    name: &str,
    labels: &[&str],
    index: impl Iterator<Item = Option<u8>>,
) -> RegimeFamily {
    RegimeFamily {
        name: name.to_string(),
        labels: labels.iter().map(|s| s.to_string()).collect(),
        index: index.collect(),
    }
}

/// Error statistics of a residual, N (or A for current).
#[derive(Clone, Copy, Debug, Default, Serialize, schemars::JsonSchema)]
pub struct ErrorStats {
    pub mae: f64,
    pub rmse: f64,
    pub max_abs: f64,
    /// Mean of the residual (model − measured): a bias.
    pub bias: f64,
    pub samples: usize,
}

impl ErrorStats {
    /// The statistics of the residual's samples that `data` scores.
    pub fn of_used(residual: &[f64], data: &super::data::Measurement) -> Self {
        Self::of(
            (residual.iter().enumerate())
                .filter(|(k, _)| data.used(*k))
                .map(|(_, r)| *r),
        )
    }

    pub fn of(residual: impl Iterator<Item = f64>) -> Self {
        let (mut sa, mut ss, mut sm, mut s, mut n) = (0.0, 0.0, 0.0f64, 0.0, 0usize);
        for r in residual {
            sa += r.abs();
            ss += r * r;
            sm = sm.max(r.abs());
            s += r;
            n += 1;
        }
        if n == 0 {
            return Self::default();
        }
        let nf = n as f64;
        Self {
            mae: sa / nf,
            rmse: (ss / nf).sqrt(),
            max_abs: sm,
            bias: s / nf,
            samples: n,
        }
    }
}

/// The error within one regime.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct RegimeError {
    pub family: String,
    pub regime: String,
    /// Fraction of the samples in this regime.
    pub share: f64,
    pub force: ErrorStats,
}

/// Force error per regime of every family, over the samples that are `used`.
pub fn breakdown(
    families: &[RegimeFamily],
    residual: &[f64],
    used: &dyn Fn(usize) -> bool,
) -> Vec<RegimeError> {
    let n = (0..residual.len()).filter(|&k| used(k)).count().max(1) as f64;
    let mut out = Vec::new();
    for f in families {
        for (k, label) in f.labels.iter().enumerate() {
            let stats = ErrorStats::of(
                (residual.iter().zip(&f.index).enumerate())
                    .filter(|(j, (_, i))| **i == Some(k as u8) && used(*j))
                    .map(|(_, (r, _))| *r),
            );
            out.push(RegimeError {
                family: f.name.clone(),
                regime: label.clone(),
                share: stats.samples as f64 / n,
                force: stats,
            });
        }
    }
    out
}

/// A stretch of the record where the model is worst.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Window {
    /// s
    pub start: f64,
    /// s
    pub end: f64,
    /// Mean absolute force error in the window, N.
    pub mae_force: f64,
    /// The regimes most of the window is in, e.g. `phase=pressing`.
    pub regimes: Vec<String>,
}

/// The `count` worst non-overlapping windows of `width` seconds by mean
/// |residual| over the samples that are `used`.
pub fn worst_windows(
    time: &[f64],
    residual: &[f64],
    families: &[RegimeFamily],
    width: f64,
    count: usize,
    used: &dyn Fn(usize) -> bool,
) -> Vec<Window> {
    let n = time.len().min(residual.len());
    if n < 2 {
        return Vec::new();
    }
    // Fixed grid of windows, then the best `count` of them (non-overlapping by construction).
    let mut windows: Vec<(usize, usize, f64)> = Vec::new();
    let mut lo = 0;
    while lo < n {
        let mut hi = lo;
        while hi < n && time[hi] < time[lo] + width {
            hi += 1;
        }
        let scored: Vec<f64> = (lo..hi)
            .filter(|&k| used(k))
            .map(|k| residual[k].abs())
            .collect();
        if !scored.is_empty() {
            windows.push((lo, hi, scored.iter().sum::<f64>() / scored.len() as f64));
        }
        lo = hi;
    }
    windows.sort_by(|a, b| b.2.total_cmp(&a.2));
    windows
        .into_iter()
        .take(count)
        .map(|(lo, hi, mae)| Window {
            start: time[lo],
            end: time[hi - 1],
            mae_force: mae,
            regimes: families
                .iter()
                .filter_map(|f| {
                    let mut counts = vec![0usize; f.labels.len()];
                    for i in f.index[lo..hi].iter().flatten() {
                        counts[*i as usize] += 1;
                    }
                    let (k, c) = counts.iter().enumerate().max_by_key(|(_, c)| **c)?;
                    (*c * 2 > hi - lo).then(|| format!("{}={}", f.name, f.labels[k]))
                })
                .collect(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_line_on_non_uniform_time() {
        let t: Vec<f64> = (0..200)
            .map(|k| k as f64 * 0.001 + (k % 3) as f64 * 1e-4)
            .collect();
        let y: Vec<f64> = t.iter().map(|t| 2.0 * t + 1.0).collect();
        for s in local_slope(&t, &y, 0.01) {
            assert!((s - 2.0).abs() < 1e-9);
        }
    }
}
