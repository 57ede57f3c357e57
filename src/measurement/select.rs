//! The one rule every change to a model is judged by (docs/model.md §14):
//! an effect or a sensor fault switched on, or a parameter already in
//! refitted. It knows no rig: costs, residuals and noise levels only.
//!
//! A change is a finding only when all of these hold:
//! - **significant**: χ² of the cost drop, divided by the residual's
//!   correlation time, above its p = 0.001 threshold for the change's number
//!   of parameters;
//! - **worth telling**: it moves the force (or the current) by more RMS than
//!   the noise floor's own uncertainty can resolve, `√(4·σ̂·se(σ̂))`: a change
//!   smaller than that cannot move the verdict on the residual;
//! - **it predicts**: on held-out time blocks (leave one of ten contiguous
//!   blocks out) it keeps at least half of the cost drop it makes in-sample;
//! - **it explains the misfit**: at least [`MIN_EXCESS_SHARE`] of the cost
//!   above what the noise alone leaves (a change that absorbs a sliver of a
//!   structure outside the catalogue is not its explanation);
//! - **it holds all along**: no time block gets clearly worse (by a tenth of
//!   what the change removes overall, and beyond the noise of a block's cost):
//!   a change constant in time that helps late and hurts early stands in for
//!   something that changes over time (a drift).
//!
//! No kind of change is preferred: the candidates are ranked by the cost
//! they remove on held-out blocks.

use serde::Serialize;

/// The least share of the misfit beyond the noise a change must remove.
pub const MIN_EXCESS_SHARE: f64 = 0.25;

/// The least share of its in-sample gain a change must keep on held-out blocks.
pub const MIN_HELD_OUT_RATIO: f64 = 0.5;

/// The one-sided normal quantile at p = 0.001, the level of every test here.
pub const Z_THRESHOLD: f64 = 3.090_232;

/// χ² quantile at p = 0.001 for `q` degrees of freedom (Wilson–Hilferty).
pub fn chi2_threshold(q: usize) -> f64 {
    let q = q.max(1) as f64;
    let z = Z_THRESHOLD;
    let a = 2.0 / (9.0 * q);
    q * (1.0 - a + z * a.sqrt()).powi(3)
}

/// How far the fit with weighted residuals `a` beats the one with `b` on
/// the same rows, in standard errors of the noise (positive: `a` fits
/// better). Two changes that are not nested in each other (a force gain
/// against a refitted hysteresis weight) differ in cost by ½Σ(b² − a²);
/// were `a` the truth, noise alone would move that by √Σ(a − b)², which the
/// correlation time of `a` (rows: its residual is then the noise) widens. Two
/// predictions that hardly differ cannot be told apart, whatever the costs.
pub fn advantage(a: &[f64], b: &[f64], correlation_time: f64) -> f64 {
    let (gain, spread) = (a.iter().zip(b)).fold((0.0, 0.0), |(g, s), (x, y)| {
        (g + 0.5 * (y * y - x * x), s + (x - y) * (x - y))
    });
    gain / (spread * correlation_time.max(1.0)).sqrt().max(1e-300)
}

/// A noise level and its standard error, in a channel's unit.
#[derive(Clone, Copy, Debug, Default, Serialize, schemars::JsonSchema)]
pub struct Floor {
    pub sigma: f64,
    pub std_error: f64,
    /// What the drive's own inputs leave uncertain in the prediction (a
    /// replayed measured current's noise), RMS.
    pub replay: f64,
}

impl Floor {
    /// The least RMS change of a prediction the floor can tell: `√(4·σ·se)`,
    /// whose MSE is twice the uncertainty of σ² (2·σ·se), and no less than
    /// what the drive's inputs leave uncertain.
    pub fn least_change(&self) -> f64 {
        (4.0 * self.sigma * self.std_error.min(self.sigma))
            .sqrt()
            .max(self.replay)
    }
}

/// A model's fit on the record: what the rule compares.
#[derive(Clone, Debug, Default)]
pub struct Fitted {
    /// Weighted cost ½Σr² (residuals divided by the noise levels).
    pub cost: f64,
    /// The same per contiguous time block.
    pub blocks: Vec<f64>,
    /// The same on held-out blocks.
    pub held_out: f64,
    /// Mean square of the force residual over the scored samples, N².
    pub force_mse: f64,
    /// The current's, A², when it is predicted.
    pub current_mse: Option<f64>,
}

/// The statistics that decide whether a change is a finding.
#[derive(Clone, Copy, Debug, Default, Serialize, schemars::JsonSchema)]
pub struct Evidence {
    /// The weighted cost the change removes (½Σr², residuals over their noise).
    pub gain: f64,
    /// Share of the weighted cost the change removes.
    pub explained_fraction: f64,
    /// Share of the cost above the noise's own (½ per scored row) it removes.
    pub excess_fraction: f64,
    /// Share of the held-out cost it removes.
    pub held_out_fraction: f64,
    /// χ² of the cost drop, corrected for the residual's correlation time.
    pub chi2: f64,
    /// Threshold for the change's number of parameters (p < 0.001).
    pub chi2_threshold: f64,
    /// RMS change of the force residual, N, and the least the floor tells.
    pub effect_size: f64,
    pub least_effect_size: f64,
    /// The same for the current, A (closed loop).
    pub current_effect_size: Option<f64>,
    pub least_current_effect_size: Option<f64>,
    /// RMS misfit beyond the noise floor before the change, N (and A):
    /// a channel already at its floor has nothing for a change to explain.
    pub force_misfit: f64,
    pub current_misfit: Option<f64>,
    /// The largest rise of a time block's cost, and which block (0-based).
    pub worst_block_rise: f64,
    pub worst_block: usize,
    /// The rise a block's cost may take from noise alone.
    pub block_noise: f64,
}

/// What the rule needs besides the two fits.
#[derive(Clone, Copy, Debug)]
pub struct Setting {
    /// Parameters the change adds.
    pub added: usize,
    /// Scored residual rows, and the parameters fitted after the change.
    pub rows: usize,
    pub fitted: usize,
    /// Correlation time of the residual, rows (≥ 1).
    pub correlation_time: f64,
    pub force: Floor,
    pub current: Floor,
}

impl Evidence {
    pub fn between(before: &Fitted, after: &Fitted, s: &Setting) -> Self {
        let c0 = before.cost;
        let c1 = after.cost.min(c0);
        let gain = c0 - c1;
        let dof = (s.rows as f64 - s.fitted as f64).max(1.0);
        let s2 = (2.0 * c1 / dof).max(1e-300);
        let share = |a: f64, b: f64| if a > 0.0 { (a - b) / a } else { 0.0 };
        let excess = (c0 - 0.5 * s.rows as f64).max(gain);
        let rms_change = |a: f64, b: f64| (a - b).max(0.0).sqrt();
        let (worst_block, worst_block_rise) = (before.blocks.iter().zip(&after.blocks))
            .map(|(a, b)| b - a)
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        let per_block = s.rows as f64 / before.blocks.len().max(1) as f64;
        Self {
            worst_block,
            worst_block_rise,
            block_noise: 3.0 * (0.5 * per_block * s.correlation_time.max(1.0)).sqrt(),
            gain,
            explained_fraction: share(c0, c1),
            excess_fraction: if excess > 0.0 { gain / excess } else { 0.0 },
            held_out_fraction: share(before.held_out, after.held_out),
            chi2: 2.0 * gain / (s2 * s.correlation_time.max(1.0)),
            chi2_threshold: chi2_threshold(s.added),
            effect_size: rms_change(before.force_mse, after.force_mse),
            least_effect_size: s.force.least_change(),
            current_effect_size: before
                .current_mse
                .zip(after.current_mse)
                .map(|(a, b)| rms_change(a, b)),
            least_current_effect_size: before.current_mse.map(|_| s.current.least_change()),
            force_misfit: rms_change(before.force_mse, s.force.sigma.powi(2)),
            current_misfit: before
                .current_mse
                .map(|m| rms_change(m, s.current.sigma.powi(2))),
        }
    }

    /// Whether a channel resolves the change: it moves the prediction by
    /// more than the floor's uncertainty, and the channel's misfit before
    /// it was beyond the floor by as much (a change that takes a channel
    /// below its floor fits the noise).
    fn told(&self) -> bool {
        let resolves = |effect: f64, misfit: f64, least: f64| effect >= least && misfit >= least;
        let current = (self.current_effect_size.zip(self.current_misfit))
            .zip(self.least_current_effect_size)
            .is_some_and(|((e, m), least)| resolves(e, m, least));
        resolves(self.effect_size, self.force_misfit, self.least_effect_size) || current
    }

    /// Why the change is not a finding, if it is not.
    pub fn refusal(&self) -> Option<String> {
        let (chi2, threshold) = (self.chi2, self.chi2_threshold);
        if chi2 <= threshold {
            Some(format!("χ² {chi2:.1} ≤ {threshold:.1} at p = 0.001"))
        } else if !self.told() && self.effect_size >= self.least_effect_size {
            Some(format!(
                "the model before it is already at the noise floor (misfit beyond the noise {:.3} N RMS, less than the {:.3} N the floor's uncertainty resolves): it would fit the noise",
                self.force_misfit, self.least_effect_size
            ))
        } else if !self.told() {
            Some(format!(
                "it changes the force by {:.3} N RMS, less than the {:.3} N the noise floor's uncertainty resolves",
                self.effect_size, self.least_effect_size
            ))
        } else if self.held_out_fraction < MIN_HELD_OUT_RATIO * self.explained_fraction {
            Some(format!(
                "on held-out time blocks it removes {:.2} % of the cost against {:.2} % in-sample: it does not predict",
                100.0 * self.held_out_fraction,
                100.0 * self.explained_fraction
            ))
        } else if self.excess_fraction < MIN_EXCESS_SHARE {
            Some(format!(
                "it removes {:.1} % of the misfit beyond the noise, less than the {:.0} % that would make it the explanation",
                100.0 * self.excess_fraction,
                100.0 * MIN_EXCESS_SHARE
            ))
        } else if self.worst_block_rise > self.block_noise.max(0.1 * self.gain) {
            Some(format!(
                "it makes time block {} of 10 worse (its cost rises by {:.0}, {:.0} % of what the change removes overall): it stands in for something that changes over time",
                self.worst_block + 1,
                self.worst_block_rise,
                100.0 * self.worst_block_rise / self.gain.max(1e-300)
            ))
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setting() -> Setting {
        Setting {
            added: 1,
            rows: 10_000,
            fitted: 1,
            correlation_time: 1.0,
            force: Floor {
                sigma: 1.0,
                std_error: 0.01,
                replay: 0.0,
            },
            current: Floor::default(),
        }
    }

    fn fitted(cost: f64, held_out: f64, mse: f64) -> Fitted {
        Fitted {
            cost,
            blocks: vec![0.1 * cost; 10],
            held_out,
            force_mse: mse,
            current_mse: None,
        }
    }

    /// Unit noise, and the residuals of two fits whose predictions differ
    /// by `delta` in a slow sine; the first fit is the truth.
    fn two_fits(delta: f64) -> (Vec<f64>, Vec<f64>) {
        use rand_chacha::ChaCha8Rng;
        use rand_chacha::rand_core::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let truth: Vec<f64> = (0..10_000)
            .map(|_| StandardNormal.sample(&mut rng))
            .collect();
        let other = (truth.iter().enumerate())
            .map(|(k, n)| n - delta * (k as f64 * 0.01).sin())
            .collect();
        (truth, other)
    }

    #[test]
    fn two_fits_alike_are_not_told_apart_and_a_clearly_better_one_is() {
        // ½·√Σδ² standard errors: δ = 0.02 gives 0.7, δ = 0.2 gives 7.
        let (a, b) = two_fits(0.02);
        assert!(advantage(&a, &b, 1.0).abs() < Z_THRESHOLD);
        let (a, b) = two_fits(0.2);
        let z = advantage(&a, &b, 1.0);
        assert!(z > Z_THRESHOLD, "{z}");
        assert!(advantage(&b, &a, 1.0) < -Z_THRESHOLD);
        // The same on a residual correlated over 10 rows tells √10 less.
        assert!((advantage(&a, &b, 10.0) * 10f64.sqrt() - z).abs() < 1e-9);
    }

    #[test]
    fn a_change_that_removes_the_misfit_is_a_finding() {
        // RMSE 1.44 N on 1 N of noise, brought to the noise (the viscosity of issue 19).
        let before = fitted(0.5 * 10_000.0 * 2.07, 0.5 * 10_000.0 * 2.07, 2.07);
        let after = fitted(0.5 * 10_000.0, 0.5 * 10_000.0 * 1.01, 1.0);
        let e = Evidence::between(&before, &after, &setting());
        assert!(e.refusal().is_none(), "{e:?}");
        assert!((e.effect_size - 1.034).abs() < 0.01, "{e:?}");
        assert!(e.excess_fraction > 0.99);
    }

    #[test]
    fn a_sliver_of_a_foreign_misfit_or_an_overfit_is_not() {
        // 10 % of a misfit of 9σ² removed: significant, but not its explanation.
        let before = fitted(0.5 * 10_000.0 * 10.0, 0.5 * 10_000.0 * 10.0, 10.0);
        let after = fitted(0.5 * 10_000.0 * 9.1, 0.5 * 10_000.0 * 9.1, 9.1);
        let e = Evidence::between(&before, &after, &setting());
        assert!(
            e.refusal().unwrap().contains("misfit beyond the noise"),
            "{e:?}"
        );
        // In-sample only.
        let after = fitted(0.5 * 10_000.0 * 1.0, 0.5 * 10_000.0 * 9.5, 1.0);
        let e = Evidence::between(&before, &after, &setting());
        assert!(e.refusal().unwrap().contains("does not predict"), "{e:?}");
        // Better late, worse early: a constant standing in for a drift.
        let mut before = fitted(0.5 * 10_000.0 * 4.0, 0.5 * 10_000.0 * 4.0, 4.0);
        before.blocks = (0..10)
            .map(|b| 0.1 * before.cost * 0.2 * b as f64)
            .collect();
        let mut after = fitted(0.5 * 10_000.0 * 2.0, 0.5 * 10_000.0 * 2.0, 2.0);
        after.blocks[0] = before.blocks[0] + 0.3 * (before.cost - after.cost);
        let e = Evidence::between(&before, &after, &setting());
        assert!(e.refusal().unwrap().contains("changes over time"), "{e:?}");
        // Too small to tell on the floor's uncertainty (0.2 N here).
        let before = fitted(5000.0 + 60.0, 5060.0, 1.012);
        let after = fitted(5000.0, 5000.0, 1.0);
        let e = Evidence::between(&before, &after, &setting());
        assert!(e.refusal().unwrap().contains("resolves"), "{e:?}");
    }

    #[test]
    fn a_change_below_the_floor_of_a_model_already_at_it_is_not() {
        // At the floor within its uncertainty (misfit 0.06 N against the 0.2 N
        // it resolves), a change taking 0.21 N RMS off fits the noise: the
        // pedal mass refitted beside the coil of a learned-map record.
        let before = fitted(0.5 * 10_000.0 * 1.004, 0.5 * 10_000.0 * 1.004, 1.004);
        let after = fitted(0.5 * 10_000.0 * 0.96, 0.5 * 10_000.0 * 0.96, 0.96);
        let e = Evidence::between(&before, &after, &setting());
        assert!(e.effect_size > e.least_effect_size, "{e:?}");
        assert!(
            e.refusal().unwrap().contains("already at the noise floor"),
            "{e:?}"
        );
    }
}
