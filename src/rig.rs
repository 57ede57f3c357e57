//! The virtual rig: what real sensors and a real pedal add to a measurement
//! (force and current sensor noise, friction fluctuating around its mean),
//! drawn from a seeded generator so runs are reproducible.
//!
//! Encoder quantization belongs to the controller's sensing
//! ([`crate::controller::Controller::encoder`]) and is always present.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::params::{RigNoise, limits};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rig {
    pub noise: RigNoise,
    rng: ChaCha8Rng,
    /// Relative deviation of the friction force from its mean (Ornstein–Uhlenbeck).
    friction_deviation: f64,
}

impl Rig {
    pub fn new(noise: RigNoise) -> Self {
        Self {
            noise,
            rng: ChaCha8Rng::seed_from_u64(noise.seed),
            friction_deviation: 0.0,
        }
    }

    /// Take new noise levels; a new seed restarts the generator.
    pub fn set_noise(&mut self, noise: RigNoise) {
        if noise.seed != self.noise.seed {
            self.rng = ChaCha8Rng::seed_from_u64(noise.seed);
        }
        self.noise = noise;
    }

    fn gaussian(&mut self, sigma: f64) -> f64 {
        if sigma > 0.0 {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            sigma * z
        } else {
            0.0
        }
    }

    /// What the force sensor reads for a true force, N: through its gain and offset.
    /// A sensor saturates at its full scale, [`limits::FORCE`].
    pub fn force_reading(&mut self, force: f64) -> f64 {
        let reading = self.noise.force_gain * force
            + self.noise.force_offset
            + self.gaussian(self.noise.force_noise);
        reading.clamp(-limits::FORCE, limits::FORCE)
    }

    /// What the current sensor reads for a true current, A (its offset
    /// included), saturating at its full scale [`limits::CURRENT`]: noise of
    /// 30 A and more would otherwise read beyond it.
    pub fn current_reading(&mut self, current: f64) -> f64 {
        let reading = current + self.noise.current_offset + self.gaussian(self.noise.current_noise);
        reading.clamp(-limits::CURRENT, limits::CURRENT)
    }

    /// Advances the friction fluctuation by `dt` (exact OU update) and
    /// returns the friction multiplier, never below 0.
    pub fn friction_scale(&mut self, dt: f64) -> f64 {
        let sigma = self.noise.friction_fluctuation;
        if sigma > 0.0 && dt > 0.0 {
            let decay = (-dt / self.noise.friction_correlation_time).exp();
            let spread = sigma * (1.0 - decay * decay).sqrt();
            self.friction_deviation = self.friction_deviation * decay + self.gaussian(spread);
        } else if sigma == 0.0 {
            self.friction_deviation = 0.0;
        }
        (1.0 + self.friction_deviation).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_noise_and_off_means_exact() {
        let mut a = Rig::new(RigNoise::typical());
        let mut b = Rig::new(RigNoise::typical());
        for _ in 0..100 {
            assert_eq!(a.force_reading(10.0), b.force_reading(10.0));
        }
        let mut off = Rig::new(RigNoise::off());
        assert_eq!(off.force_reading(10.0), 10.0);
        assert_eq!(off.friction_scale(0.001), 1.0);
    }

    #[test]
    fn noise_has_the_stated_standard_deviation() {
        let mut rig = Rig::new(RigNoise::typical());
        let n = 20_000;
        let var: f64 = (0..n).map(|_| rig.force_reading(0.0).powi(2)).sum::<f64>() / n as f64;
        assert!((var.sqrt() - 1.0).abs() < 0.03);
        let scales: Vec<f64> = (0..n).map(|_| rig.friction_scale(0.001)).collect();
        let mean = scales.iter().sum::<f64>() / n as f64;
        let sd = (scales.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!((sd - 0.05).abs() < 0.02, "{sd}");
    }
}
