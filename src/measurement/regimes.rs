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
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct ErrorStats {
    pub mae: f64,
    pub rmse: f64,
    pub max_abs: f64,
    /// Mean of the residual (model − measured): a bias.
    pub bias: f64,
    pub samples: usize,
}

impl ErrorStats {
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
#[derive(Clone, Debug, Serialize)]
pub struct RegimeError {
    pub family: String,
    pub regime: String,
    /// Fraction of the samples in this regime.
    pub share: f64,
    pub force: ErrorStats,
}

/// Force error per regime of every family.
pub fn breakdown(families: &[RegimeFamily], residual: &[f64]) -> Vec<RegimeError> {
    let n = residual.len().max(1) as f64;
    let mut out = Vec::new();
    for f in families {
        for (k, label) in f.labels.iter().enumerate() {
            let stats = ErrorStats::of(
                residual
                    .iter()
                    .zip(&f.index)
                    .filter(|(_, i)| **i == Some(k as u8))
                    .map(|(r, _)| *r),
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
#[derive(Clone, Debug, Serialize)]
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

/// The `count` worst non-overlapping windows of `width` seconds by mean |residual|.
pub fn worst_windows(
    time: &[f64],
    residual: &[f64],
    families: &[RegimeFamily],
    width: f64,
    count: usize,
) -> Vec<Window> {
    let n = time.len().min(residual.len());
    if n < 2 {
        return Vec::new();
    }
    // Fixed grid of windows, then the best `count` of them (non-overlapping by construction).
    let start = time[0];
    let mut windows: Vec<(usize, usize, f64)> = Vec::new();
    let mut lo = 0;
    while lo < n {
        let mut hi = lo;
        while hi < n && time[hi] < time[lo] + width {
            hi += 1;
        }
        let mae = residual[lo..hi].iter().map(|r| r.abs()).sum::<f64>() / (hi - lo) as f64;
        windows.push((lo, hi, mae));
        lo = hi;
    }
    let _ = start;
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

/// Robust estimate of white sensor noise on a signal, from its second
/// differences (σ² = var(Δ²y)/6 for white noise; a median keeps kinks out).
/// Robust estimate of the white sensor noise on a signal, from its fourth
/// differences: Δ⁴ of white noise has the variance 70·σ², while a signal of
/// frequency f is scaled by (2·sin(π·f/fs))⁴. At 1/60 of the sampling rate
/// (Dyke's 50 Hz band at 3 kHz) that keeps 0.01 % of the force, where second
/// differences keep 1 % (and read Dyke's record at 5.5 N against the 2 N of
/// its quiet stretch). A median keeps steps and reversals out.
pub fn noise_floor(y: &[f64]) -> f64 {
    const ORDER: usize = 4;
    const VARIANCE_GAIN: f64 = 70.0; // C(2·ORDER, ORDER)
    if y.len() < ORDER + 3 {
        return 0.0;
    }
    let mut d = y.to_vec();
    for _ in 0..ORDER {
        d = d.windows(2).map(|w| w[1] - w[0]).collect();
    }
    let mut a: Vec<f64> = d.into_iter().map(f64::abs).collect();
    let mid = a.len() / 2;
    let (_, median, _) = a.select_nth_unstable_by(mid, |p, q| p.total_cmp(q));
    // median |N(0, s)| = 0.6745·s.
    *median / 0.674_49 / VARIANCE_GAIN.sqrt()
}

/// Noise of a signal over the record's holds: where the imposed motion
/// stands still for at least `HOLD_RUN`, after `HOLD_SETTLE` (the controller
/// and the coil settle) and before the last `HOLD_END` (a smoothed velocity
/// lags the next move, which the force does not), about a line over the rest. It holds
/// the disturbances a model cannot predict but the high-frequency estimate
/// misses (a fluctuating friction, a controller acting on a noisy current
/// sensor); `None` without holds long enough.
pub fn hold_noise(time: &[f64], y: &[f64], velocity: &[f64], still: f64) -> Option<f64> {
    const HOLD_RUN: f64 = 0.2;
    const HOLD_SETTLE: f64 = 0.1;
    const HOLD_END: f64 = 0.05;
    let n = time.len().min(y.len()).min(velocity.len());
    let (mut squares, mut dof, mut k) = (0.0, 0usize, 0);
    while k < n {
        if velocity[k].abs() > still {
            k += 1;
            continue;
        }
        let start = k;
        while k < n && velocity[k].abs() <= still {
            k += 1;
        }
        if time[k - 1] - time[start] < HOLD_RUN {
            continue;
        }
        let from = (start..k)
            .find(|&j| time[j] >= time[start] + HOLD_SETTLE)
            .unwrap_or(k);
        let to = (from..k)
            .rev()
            .find(|&j| time[j] <= time[k - 1] - HOLD_END)
            .map_or(from, |j| j + 1);
        if to >= from + 10 {
            squares += line_residual_squares(&time[from..to], &y[from..to]);
            dof += to - from - 2;
        }
    }
    (dof >= 50).then(|| (squares / dof as f64).sqrt())
}

/// Σ of the squared residuals of `y` about its least-squares line over `t`.
fn line_residual_squares(t: &[f64], y: &[f64]) -> f64 {
    let n = t.len() as f64;
    let (mt, my) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut stt, mut sty) = (0.0, 0.0);
    for (a, b) in t.iter().zip(y) {
        stt += (a - mt) * (a - mt);
        sty += (a - mt) * (b - my);
    }
    let slope = if stt > 0.0 { sty / stt } else { 0.0 };
    t.iter()
        .zip(y)
        .map(|(a, b)| (b - my - slope * (a - mt)).powi(2))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_floor_of_white_noise_on_a_fast_signal() {
        use rand_chacha::ChaCha8Rng;
        use rand_chacha::rand_core::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // 2 N of noise on ±1000 N at 1/60 of the sampling rate.
        let y: Vec<f64> = (0..20_000)
            .map(|k| {
                let z: f64 = StandardNormal.sample(&mut rng);
                1000.0 * (2.0 * std::f64::consts::PI * k as f64 / 60.0).sin() + 2.0 * z
            })
            .collect();
        let sigma = noise_floor(&y);
        assert!((sigma - 2.0).abs() < 0.15, "{sigma}");
    }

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
