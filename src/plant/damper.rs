//! Disk MR damper torque (Eq. 3–4) and the flux density curve `B(I)`.

use crate::params::{Damper, Kinematics};

/// Field-induced shear stress of SG-MRF2035 from Eq. 4, Pa (the paper's fit is in kPa).
///
/// Clamped at ≥ 0 (the polynomial is slightly negative near B = 0) and with
/// `B` held at `limit`, where Eq. 4's fit ends and its polynomial turns up.
pub fn yield_stress(flux_density: f64, limit: f64) -> f64 {
    let b = flux_density.clamp(0.0, limit);
    let kpa = -0.84034 + b * (57.88768 + b * (126.059485 + b * (-216.76608 + b * 85.27012)));
    kpa.max(0.0) * 1000.0
}

/// Mean flux density in the working gap for an (effective) coil current, T.
///
/// `B(I) = B_sat·tanh((a·I + b·I²)/B_sat)`: smooth, monotone for I ≥ 0,
/// about 0.35 T/A over 0.2–1.1 A, saturating at `B_sat`.
pub fn flux_density(damper: &Damper, current: f64) -> f64 {
    let i = current.max(0.0);
    let linear = damper.flux_linear * i + damper.flux_quadratic * i * i;
    damper.flux_saturation * (linear / damper.flux_saturation).tanh()
}

/// Geometric factor of the viscous torque, `π·(R2⁴ − R1⁴)/h`, m³ (Eq. 3, second term).
pub fn viscous_torque_factor(damper: &Damper) -> f64 {
    std::f64::consts::PI * (damper.outer_radius.powi(4) - damper.inner_radius.powi(4)) / damper.gap
}

/// Fully developed yield force at the pedal for an effective current, N (Eq. 1, 3, 4).
pub fn yield_force(damper: &Damper, kinematics: &Kinematics, effective_current: f64) -> f64 {
    let tau = yield_stress(
        flux_density(damper, effective_current),
        damper.flux_eq4_limit,
    );
    kinematics.force_per_torque() * damper.yield_torque_factor() * tau
}

/// Viscous force at the pedal for a pedal velocity while engaged, N (Eq. 1, 2, 3).
pub fn viscous_force(
    damper: &Damper,
    kinematics: &Kinematics,
    viscosity: f64,
    pedal_velocity: f64,
) -> f64 {
    let omega = kinematics.force_per_torque() * pedal_velocity; // Eq. 2: ω = i·v/r
    kinematics.force_per_torque() * viscosity * omega * viscous_torque_factor(damper)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_yield_force_bound_holds_for_every_current() {
        let (d, k) = (Damper::default(), Kinematics::default());
        let bound = d.yield_force_bound(&k);
        for step in 0..=200 {
            let current = step as f64 * 0.05;
            assert!(yield_force(&d, &k, current) <= bound, "{current} A");
        }
    }

    #[test]
    fn paper_torque_at_044_tesla_and_127_rpm() {
        // Section 2.2: T ≈ 22.9 N·m at B = 0.44 T, 127 rpm.
        let d = Damper::default();
        let k = Kinematics::default();
        let omega = 127.0 * std::f64::consts::PI / 30.0;
        let t = d.yield_torque_factor() * yield_stress(0.44, 1.0)
            + 0.24 * omega * viscous_torque_factor(&d);
        assert!((t - 22.9).abs() < 0.15, "T = {t}");
        // Viscous about 2.5 N at the pedal at 0.5 m/s (docs/model.md §9).
        let fv = viscous_force(&d, &k, 0.24, 0.5);
        assert!((fv - 2.46).abs() < 0.05, "viscous {fv}");
    }

    #[test]
    fn flux_density_is_monotone_and_near_035_tesla_per_amp() {
        let d = Damper::default();
        let mut last = -1.0;
        for k in 0..=300 {
            let b = flux_density(&d, k as f64 * 0.01);
            assert!(b > last);
            last = b;
        }
        let slope = (flux_density(&d, 1.1) - flux_density(&d, 0.2)) / 0.9;
        assert!((0.3..0.4).contains(&slope), "{slope}");
    }
}
