//! Sensor noise, spikes and clipping measured from a record alone, before
//! any model runs (no rig, no model: signals and masks only).
//!
//! The noise is a robust scale of the signal's fourth differences (Rice
//! 1984; Hall, Kay & Titterington 1990 for difference-based variance): Δ⁴
//! of white noise has the variance 70·σ², while a signal of frequency f is
//! scaled by (2·sin(π·f/fs))⁴, which keeps 0.01 % of a force at 1/60 of the
//! sampling rate. The median of |Δ⁴| (σ = MAD/0.6745, Donoho & Johnstone
//! 1994) ignores steps, kinks and spikes, and a hold's slow dynamics are not
//! high-frequency at all: the estimate measures the sensor, not the model's
//! misfit. Its uncertainty is the spread of the same estimate over ten
//! contiguous blocks of the record.

use serde::Serialize;

/// Binomial weights of the fourth difference.
const DELTA4: [f64; 5] = [1.0, -4.0, 6.0, -4.0, 1.0];
/// Var(Δ⁴ε) / σ² for white ε: Σ of the squared weights, C(8, 4).
const DELTA4_GAIN: f64 = 70.0;
/// median |N(0, 1)|.
const MAD_NORMAL: f64 = 0.674_49;
/// Blocks for the estimate's uncertainty.
const BLOCKS: usize = 10;

/// A noise level with its standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, schemars::JsonSchema)]
pub struct NoiseEstimate {
    /// Standard deviation of the white noise, in the signal's unit.
    pub sigma: f64,
    /// Standard error of `sigma`.
    pub std_error: f64,
    /// Fourth differences it was estimated from.
    pub samples: usize,
}

impl NoiseEstimate {
    /// Relative uncertainty, std_error / sigma.
    pub fn relative_error(&self) -> f64 {
        if self.sigma > 0.0 {
            self.std_error / self.sigma
        } else {
            f64::INFINITY
        }
    }
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

/// |Δ⁴y| at every start whose five samples are all `used`, scaled to σ.
fn scaled_differences(y: &[f64], used: &dyn Fn(usize) -> bool) -> Vec<f64> {
    let scale = 1.0 / (MAD_NORMAL * DELTA4_GAIN.sqrt());
    (0..y.len().saturating_sub(4))
        .filter(|&k| (k..k + 5).all(used))
        .map(|k| {
            let d: f64 = DELTA4.iter().zip(&y[k..k + 5]).map(|(c, v)| c * v).sum();
            d.abs() * scale
        })
        .collect()
}

/// The white noise of `y` over the samples that are `used`.
pub fn white(y: &[f64], used: &dyn Fn(usize) -> bool) -> NoiseEstimate {
    let mut d = scaled_differences(y, used);
    let m = d.len();
    if m < 20 {
        return NoiseEstimate {
            sigma: median(&mut d),
            std_error: f64::INFINITY,
            samples: m,
        };
    }
    let blocks: Vec<f64> = d
        .chunks(m.div_ceil(BLOCKS))
        .map(|c| median(&mut c.to_vec()))
        .collect();
    let sigma = median(&mut d);
    let mean = blocks.iter().sum::<f64>() / blocks.len() as f64;
    let spread = (blocks.iter().map(|b| (b - mean).powi(2)).sum::<f64>()
        / (blocks.len() - 1).max(1) as f64)
        .sqrt();
    // The MAD's own sampling error on m correlated differences (efficiency
    // 37 %, neighbouring fourth differences overlap: about m/2.5 independent).
    let sampling = 1.166 * sigma / (m as f64 / 2.5).sqrt();
    NoiseEstimate {
        sigma,
        std_error: (spread / (blocks.len() as f64).sqrt()).max(sampling),
        samples: m,
    }
}

/// Isolated samples far from their neighbours (spikes): away by more than
/// 4·√6 noise levels from both straight-line extrapolations of the two
/// samples on either side, the same way (each extrapolation error has the
/// noise √6·σ), and from the line through its two neighbours the other way
/// (a spike bends the signal back at the sample itself; a curve, however
/// sharp, bends it the same way there as on either side). A steady ramp, a
/// sharp turn of the signal (both extrapolations meet at its tip), a fast
/// but smooth transition and a step (one side agrees) are no spikes.
/// Returns their indices.
pub fn spikes(y: &[f64], sigma: f64) -> Vec<usize> {
    if y.len() < 5 || sigma <= 0.0 {
        return Vec::new();
    }
    let threshold = 4.0 * 6f64.sqrt() * sigma;
    let size = |k: usize| {
        let left = y[k] - 2.0 * y[k - 1] + y[k - 2];
        let right = y[k] - 2.0 * y[k + 1] + y[k + 2];
        // Twice the sample's departure from its neighbours' midpoint.
        let centre = 2.0 * y[k] - y[k - 1] - y[k + 1];
        if left * right > 0.0 && centre * left > 0.0 {
            left.abs().min(right.abs()).min(centre.abs())
        } else {
            0.0
        }
    };
    let found: Vec<(usize, f64)> = (2..y.len() - 2)
        .map(|k| (k, size(k)))
        .filter(|(_, s)| *s > threshold)
        .collect();
    // A spike's neighbours see it in their own extrapolations: keep the largest within two samples.
    (found.iter())
        .filter(|(k, s)| {
            !found
                .iter()
                .any(|(j, t)| j != k && j.abs_diff(*k) <= 2 && (t > s || (t == s && j < k)))
        })
        .map(|(k, _)| *k)
        .collect()
}

/// A channel that sits on a limit: readings exactly at its largest (or
/// smallest) value, more than noise would ever repeat.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Clipping {
    /// The value the readings stick to.
    pub level: f64,
    /// The samples at it.
    #[serde(skip)]
    pub samples: Vec<usize>,
    pub count: usize,
}

/// Readings stuck at the channel's extreme: at least 5 (and 0.1 % of the
/// record) exactly equal to its maximum or minimum, on a channel with noise
/// (a noise-free record legitimately repeats a held value).
pub fn clipping(y: &[f64], sigma: f64) -> Vec<Clipping> {
    let n = y.len();
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    if n < 20 || sigma.is_nan() || sigma <= 1e-9 * (hi - lo).abs() {
        return Vec::new();
    }
    let least = 5.max(n / 1000);
    [hi, lo]
        .into_iter()
        .filter_map(|level| {
            let samples: Vec<usize> = (0..n).filter(|&k| y[k] == level).collect();
            let count = samples.len();
            (count >= least).then_some(Clipping {
                level,
                count,
                samples,
            })
        })
        .collect()
}

/// Total-variation denoising (Rudin–Osher–Fatemi in 1-D): the `x` that
/// minimises ½·Σ(y − x)² + λ·Σ|x[k+1] − x[k]|, by Condat's direct algorithm
/// (L. Condat, "A direct algorithm for 1-D total variation denoising", IEEE
/// Signal Processing Letters 20(11), 2013), O(n) in practice. Noise leaves no
/// reversals in it smaller than λ allows, while steps and ramps stay: what a
/// rate-independent memory (hysteresis) driven by a measured signal needs.
/// Written here because the one crate that has it (`tv1d` 0.1, 2017) pulls
/// in deprecated dependencies.
pub fn total_variation(y: &[f64], lambda: f64) -> Vec<f64> {
    let n = y.len();
    if n < 2 || lambda.is_nan() || lambda <= 0.0 {
        return y.to_vec();
    }
    let mut x = vec![0.0; n];
    let (mut k, mut k0, mut kminus, mut kplus) = (0usize, 0usize, 0usize, 0usize);
    let (mut vmin, mut vmax) = (y[0] - lambda, y[0] + lambda);
    let (mut umin, mut umax) = (lambda, -lambda);
    loop {
        if k == n - 1 {
            if umin < 0.0 {
                x[k0..=kminus].fill(vmin);
                k = kminus + 1;
                (k0, kminus) = (k, k);
                vmin = y[k];
                umin = lambda;
                umax = y[k] + lambda - vmax;
            } else if umax > 0.0 {
                x[k0..=kplus].fill(vmax);
                k = kplus + 1;
                (k0, kplus) = (k, k);
                vmax = y[k];
                umax = -lambda;
                umin = y[k] - lambda - vmin;
            } else {
                vmin += umin / (k - k0 + 1) as f64;
                x[k0..=k].fill(vmin);
                return x;
            }
            continue;
        }
        umin += y[k + 1] - vmin;
        umax += y[k + 1] - vmax;
        if umin < -lambda {
            x[k0..=kminus].fill(vmin);
            k = kminus + 1;
            (k0, kminus, kplus) = (k, k, k);
            vmin = y[k];
            vmax = y[k] + 2.0 * lambda;
            umin = lambda;
            umax = -lambda;
        } else if umax > lambda {
            x[k0..=kplus].fill(vmax);
            k = kplus + 1;
            (k0, kminus, kplus) = (k, k, k);
            vmax = y[k];
            vmin = y[k] - 2.0 * lambda;
            umin = lambda;
            umax = -lambda;
        } else {
            k += 1;
            if umin >= lambda {
                vmin += (umin - lambda) / (k - k0 + 1) as f64;
                umin = lambda;
                kminus = k;
            }
            if umax <= -lambda {
                vmax += (umax + lambda) / (k - k0 + 1) as f64;
                umax = -lambda;
                kplus = k;
            }
        }
    }
}

/// A sampled signal (step `step` s, white noise `sigma`) with its noise
/// flattened over stretches of `over` seconds by [`total_variation`]:
/// λ = 2σ·√(samples in `over`) bounds the noise's running sum over them.
pub fn flattened(y: &[f64], step: f64, sigma: f64, over: f64) -> Vec<f64> {
    total_variation(y, 2.0 * sigma * (over / step.max(1e-12)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    fn noisy(n: usize, sigma: f64, seed: u64, signal: impl Fn(usize) -> f64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|k| {
                let z: f64 = StandardNormal.sample(&mut rng);
                signal(k) + sigma * z
            })
            .collect()
    }

    #[test]
    fn white_noise_on_a_fast_signal_with_holds_and_spikes() {
        // 2 N on ±1000 N at 1/period of the sampling rate, then a hold whose
        // force creeps by 40 N, and 0.5 % of the samples spiking by 100 N.
        let signal = |period: f64| {
            move |k: usize| {
                if k < 10_000 {
                    1000.0 * (std::f64::consts::TAU * k as f64 / period).sin()
                } else {
                    300.0 + 40.0 * ((k - 10_000) as f64 / 10_000.0)
                }
            }
        };
        let spiked = |mut y: Vec<f64>| {
            for k in (0..y.len()).step_by(200) {
                y[k] += 100.0;
            }
            y
        };
        let e = white(&spiked(noisy(20_000, 2.0, 3, signal(60.0))), &|_| true);
        assert!((e.sigma - 2.0).abs() < 0.15, "{e:?}");
        assert!(e.std_error > 0.0 && e.std_error < 0.1, "{e:?}");
        // Spikes found on a press-like signal (±1000 N over 200 samples), none made up.
        let found = spikes(&spiked(noisy(20_000, 2.0, 3, signal(200.0))), e.sigma);
        assert_eq!(found.len(), 99, "{found:?}");
        assert!(found.iter().all(|k| k % 200 == 0));
    }

    /// The optimality conditions of the ROF problem: with r = y − x and its
    /// running sum S (S = 0 at both ends), |S| ≤ λ everywhere and S = ±λ where
    /// x steps up or down.
    fn rof_optimal(y: &[f64], x: &[f64], lambda: f64) -> bool {
        let mut s = 0.0;
        let tol = 1e-7 * (1.0 + lambda);
        for k in 0..y.len() {
            s += y[k] - x[k];
            if s.abs() > lambda + tol {
                return false;
            }
            if k + 1 < y.len() {
                let step = x[k + 1] - x[k];
                if step > 1e-12 && (s + lambda).abs() > tol {
                    return false;
                }
                if step < -1e-12 && (s - lambda).abs() > tol {
                    return false;
                }
            }
        }
        s.abs() < tol
    }

    #[test]
    fn total_variation_meets_the_optimality_conditions() {
        for (seed, lambda) in [(1u64, 0.3), (2, 2.0), (3, 10.0), (4, 0.01)] {
            let y = noisy(
                500,
                1.0,
                seed,
                |k| if k % 200 < 100 { 0.0 } else { 5.0 } + 0.01 * k as f64,
            );
            let x = total_variation(&y, lambda);
            assert!(rof_optimal(&y, &x, lambda), "seed {seed}, λ {lambda}");
        }
        assert_eq!(total_variation(&[1.0], 1.0), vec![1.0]);
        let flat = total_variation(&[1.0, 2.0, 3.0], 100.0);
        assert!(flat.iter().all(|v| (v - 2.0).abs() < 1e-12), "{flat:?}");
    }

    #[test]
    fn a_sharp_turn_is_no_spike_and_a_clipped_channel_is_found() {
        // A triangle at 200 samples a period: steep, with sharp tips.
        let tri = |k: usize| {
            let u = (k % 200) as f64 / 200.0;
            400.0 * (1.0 - (2.0 * u - 1.0).abs())
        };
        let y = noisy(4000, 1.0, 5, tri);
        assert!(spikes(&y, 1.0).is_empty());
        // Fast smooth transitions: 1000 noise levels within a few samples, both ways.
        let edges = noisy(4000, 1.0, 6, |k| {
            500.0 * ((k % 400) as f64 / 3.0 - 30.0).tanh()
                - 500.0 * ((k % 400) as f64 / 2.0 - 150.0).tanh()
        });
        assert!(spikes(&edges, 1.0).is_empty());
        let mut spiked = edges.clone();
        spiked[1234] += 40.0;
        assert_eq!(spikes(&spiked, 1.0), [1234]);
        let clipped: Vec<f64> = y.iter().map(|v| v.min(350.0)).collect();
        let c = clipping(&clipped, 1.0);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].level, 350.0);
        assert!(c[0].count > 100);
        assert!(clipping(&y, 1.0).is_empty());
    }
}
