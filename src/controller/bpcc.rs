//! Brake pedal characteristic curve (Fig. 6, docs/model.md §7): a tunable table,
//! interpolated with a monotone piecewise cubic (PCHIP, Fritsch–Carlson).
//!
//! The slopes are computed once when the table changes, never per sample.

use serde::{Deserialize, Serialize};

use crate::params::{BPCC_POINTS, BpccTable};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bpcc {
    table: BpccTable,
    slopes: [f64; BPCC_POINTS],
}

impl Bpcc {
    /// The table must have strictly increasing breakpoints (checked by `SystemParams::validate`).
    pub fn new(table: BpccTable) -> Self {
        Self {
            table,
            slopes: pchip_slopes(&table.displacement, &table.force),
        }
    }

    pub fn table(&self) -> &BpccTable {
        &self.table
    }

    /// Reference force at pedal displacement `s`, N; constant beyond the table's ends.
    pub fn force(&self, s: f64) -> f64 {
        let x = &self.table.displacement;
        let y = &self.table.force;
        // NaN included: the table's start, never an index before it.
        if s.is_nan() || s <= x[0] {
            return y[0];
        }
        if s >= x[BPCC_POINTS - 1] {
            return y[BPCC_POINTS - 1];
        }
        let k = x.partition_point(|&xk| xk <= s) - 1;
        let h = x[k + 1] - x[k];
        let t = (s - x[k]) / h;
        let (t2, t3) = (t * t, t * t * t);
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        h00 * y[k] + h10 * h * self.slopes[k] + h01 * y[k + 1] + h11 * h * self.slopes[k + 1]
    }
}

/// Fritsch–Carlson slopes: weighted harmonic means of the secants, zero at extrema.
fn pchip_slopes(x: &[f64; BPCC_POINTS], y: &[f64; BPCC_POINTS]) -> [f64; BPCC_POINTS] {
    let n = BPCC_POINTS;
    let mut h = [0.0; BPCC_POINTS];
    let mut delta = [0.0; BPCC_POINTS];
    for k in 0..n - 1 {
        h[k] = x[k + 1] - x[k];
        delta[k] = (y[k + 1] - y[k]) / h[k];
    }
    let mut d = [0.0; BPCC_POINTS];
    for k in 1..n - 1 {
        if delta[k - 1] * delta[k] > 0.0 {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k]);
        }
    }
    d[0] = end_slope(h[0], h[1], delta[0], delta[1]);
    d[n - 1] = end_slope(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    d
}

/// Three-point end slope, kept shape-preserving (as in SciPy's PchipInterpolator).
fn end_slope(h0: f64, h1: f64, m0: f64, m1: f64) -> f64 {
    let d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
    if d.signum() != m0.signum() {
        0.0
    } else if m0.signum() != m1.signum() && d.abs() > 3.0 * m0.abs() {
        3.0 * m0
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_the_table_and_is_monotone() {
        let table = BpccTable::default();
        let bpcc = Bpcc::new(table);
        for k in 0..BPCC_POINTS {
            assert!((bpcc.force(table.displacement[k]) - table.force[k]).abs() < 1e-9);
        }
        let mut last = f64::MIN;
        for k in 0..=1200 {
            let f = bpcc.force(k as f64 * 1e-4);
            assert!(f >= last - 1e-12, "not monotone at {k}");
            last = f;
        }
        assert_eq!(bpcc.force(-1.0), 10.0);
        assert_eq!(bpcc.force(1.0), 500.0);
    }

    #[test]
    fn agrees_with_scipy_pchip() {
        // scipy.interpolate.PchipInterpolator on the default table (mm → N).
        let bpcc = Bpcc::new(BpccTable::default());
        for (mm, expected) in [
            (5.0, 15.0),
            (30.0, 41.598_069_105_691_06),
            (65.0, 103.158_885_542_168_68),
            (115.0, 448.717_105_263_157_9),
            (118.0, 479.191_578_947_368_44),
        ] {
            let f = bpcc.force(mm * 1e-3);
            assert!((f - expected).abs() < 1e-9, "{mm} mm: {f} vs {expected}");
        }
    }
}
