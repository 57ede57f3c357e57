//! The foot–pedal contact that carries the inertial force (docs/model.md §9).
//!
//! The pedal's mass `m` follows the imposed displacement `s` through a
//! spring–damper contact (stiffness `k`, damping `c`). With the contact
//! compression `δ = s − s_m` (`s_m` the mass's position) the inertial force
//! on the foot is `m·s̈_m = k·δ + c·δ̇`, and `m·δ̈ + c·δ̇ + k·δ = m·s̈`. Over
//! one sample interval the input's acceleration `a` is constant, so
//! `δ − m·a/k` obeys the free oscillator and this module gives its exact
//! solution: `[δ − m·a/k, δ̇] ← Φ(dt)·[δ − m·a/k, δ̇]`, `Φ = exp(A·dt)`,
//! `A = [[0, 1], [−k/m, −c/m]]`.

use serde::{Deserialize, Serialize};

/// `exp(A·dt)` of the damped oscillator `m·δ̈ + c·δ̇ + k·δ = 0`, row major.
///
/// Closed form for every damping (under-, near-critically and overdamped);
/// the overdamped branch uses the eigenvalues so that a very light mass (a
/// very fast pole) neither overflows nor loses the slow pole to cancellation.
pub fn propagator(mass: f64, stiffness: f64, damping: f64, dt: f64) -> [[f64; 2]; 2] {
    let w2 = stiffness / mass;
    let mu = -0.5 * damping / mass; // half the trace of A
    let d2 = mu * mu - w2; // discriminant: > 0 overdamped, < 0 underdamped
    if d2 > 0.0 && d2 * dt * dt > 1e-6 {
        let d = d2.sqrt();
        let fast = mu - d;
        let slow = w2 / fast; // = mu + d, without the cancellation
        let (es, ef) = ((slow * dt).exp(), (fast * dt).exp());
        // exp(A t) = (e^{λs t}(A − λf) − e^{λf t}(A − λs)) / (λs − λf)
        let g = 1.0 / (slow - fast);
        let a = |lambda: f64| [[-lambda, 1.0], [-w2, 2.0 * mu - lambda]];
        let (ps, pf) = (a(fast), a(slow));
        let mut m = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                m[i][j] = g * (es * ps[i][j] - ef * pf[i][j]);
            }
        }
        return m;
    }
    // exp(A t) = e^{μt}·(C·I + S·(A − μI)), C = cosh(δt) or cos, S = sinh(δt)/δ or sin/δ.
    let x = d2 * dt * dt;
    let (c, s) = if x.abs() <= 1e-6 {
        // Near critical damping: the series of cosh and sinh/δ.
        (1.0 + 0.5 * x, dt * (1.0 + x / 6.0))
    } else {
        let w = (-d2).sqrt();
        ((w * dt).cos(), (w * dt).sin() / w)
    };
    let e = (mu * dt).exp();
    [[e * (c - s * mu), e * s], [-e * s * w2, e * (c + s * mu)]]
}

/// The propagator of the last interval: steps repeat, the exponentials need not.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CachedPropagator {
    /// `[mass, stiffness, damping, dt]` it was computed for.
    key: [f64; 4],
    matrix: [[f64; 2]; 2],
}

impl Default for CachedPropagator {
    /// `exp(A·0) = I` for any contact: a valid entry that compares equal (no NaN key).
    fn default() -> Self {
        Self {
            key: [0.0; 4],
            matrix: [[1.0, 0.0], [0.0, 1.0]],
        }
    }
}

impl CachedPropagator {
    pub fn get(&mut self, mass: f64, stiffness: f64, damping: f64, dt: f64) -> [[f64; 2]; 2] {
        let key = [mass, stiffness, damping, dt];
        if key != self.key {
            self.key = key;
            self.matrix = propagator(mass, stiffness, damping, dt);
        }
        self.matrix
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// RK4 on the oscillator, many substeps.
    fn fine(mass: f64, k: f64, c: f64, dt: f64, x: [f64; 2]) -> [f64; 2] {
        let n = 200_000;
        let h = dt / n as f64;
        let f = |x: [f64; 2]| [x[1], -(k * x[0] + c * x[1]) / mass];
        let mut x = x;
        for _ in 0..n {
            let k1 = f(x);
            let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]]);
            let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]]);
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        x
    }

    #[test]
    fn exact_for_every_damping_regime() {
        let x0 = [1e-4, 0.05];
        // Underdamped (the defaults, both clutch states), critical, overdamped.
        for (mass, k, c) in [
            (0.55, 3.0e4, 81.0),
            (0.22, 3.0e4, 81.0),
            (0.55, 3.0e4, 2.0 * (3.0e4f64 * 0.55).sqrt()),
            (0.55, 3.0e4, 900.0),
        ] {
            for dt in [1e-4, 1e-3, 7e-3] {
                let p = propagator(mass, k, c, dt);
                let exact = [
                    p[0][0] * x0[0] + p[0][1] * x0[1],
                    p[1][0] * x0[0] + p[1][1] * x0[1],
                ];
                let reference = fine(mass, k, c, dt, x0);
                assert!(
                    (exact[0] - reference[0]).abs() < 1e-12,
                    "{mass} {k} {c} {dt}"
                );
                assert!(
                    (exact[1] - reference[1]).abs() < 1e-9,
                    "{mass} {k} {c} {dt}"
                );
            }
        }
    }

    #[test]
    fn a_very_light_mass_stays_finite_and_relaxes() {
        let p = propagator(1e-9, 3.0e4, 81.0, 1e-3);
        assert!(p.iter().flatten().all(|v| v.is_finite()), "{p:?}");
        // Slow pole −k/c: δ relaxes with c/k = 2.7 ms, δ̇ is slaved to it.
        assert!((p[0][0] - (-1e-3 * 3.0e4 / 81.0f64).exp()).abs() < 1e-6);
    }
}
