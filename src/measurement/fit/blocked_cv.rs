//! Blocked cross-validation, linearised at the optimum: the error of a fit
//! on contiguous time blocks it did not see.

use nalgebra::{DMatrix, DVector};

use super::Linearisation;
use super::residual::cost;

/// Number of contiguous time blocks of the blocked cross-validation.
pub const CV_BLOCKS: usize = 10;

/// The block of each residual row: force rows, then current rows at the same samples.
fn block_of(row: usize, samples: usize) -> usize {
    let k = if row < samples { row } else { row - samples };
    (k * CV_BLOCKS / samples.max(1)).min(CV_BLOCKS - 1)
}

/// The weighted cost ½Σr² of each contiguous time block (force and current rows of its samples).
pub fn block_costs(r: &[f64], samples: usize) -> Vec<f64> {
    let mut out = vec![0.0; CV_BLOCKS];
    for (i, ri) in r.iter().enumerate() {
        out[block_of(i, samples)] += 0.5 * ri * ri;
    }
    out
}

/// Leave-one-block-out cost, linearised: block b is predicted by
/// θ̂ + Δ_b with Δ_b = −(JᵀJ − J_bᵀJ_b)⁻¹·(Jᵀr − J_bᵀr_b), the Gauss–Newton
/// step from the optimum to the fit without the block. Held columns stay put.
pub fn blocked_cv_cost(lin: &Linearisation, samples: usize) -> f64 {
    let free: Vec<usize> = (0..lin.jacobian.ncols())
        .filter(|&k| !lin.held[k])
        .collect();
    let r = &lin.residual;
    if free.is_empty() || samples < 2 * CV_BLOCKS {
        return cost(r);
    }
    let p = free.len();
    let mut a_block = vec![DMatrix::<f64>::zeros(p, p); CV_BLOCKS];
    let mut g_block = vec![DVector::<f64>::zeros(p); CV_BLOCKS];
    let mut row = DVector::<f64>::zeros(p);
    for (i, ri) in r.iter().enumerate() {
        for (c, &k) in free.iter().enumerate() {
            row[c] = lin.jacobian[(i, k)];
        }
        let b = block_of(i, samples);
        a_block[b].ger(1.0, &row, &row, 1.0);
        g_block[b].axpy(*ri, &row, 1.0);
    }
    let a_all: DMatrix<f64> = a_block.iter().fold(DMatrix::zeros(p, p), |acc, a| acc + a);
    let g_all: DVector<f64> = g_block.iter().fold(DVector::zeros(p), |acc, g| acc + g);
    let steps: Vec<DVector<f64>> = (0..CV_BLOCKS)
        .map(|b| {
            let a = &a_all - &a_block[b];
            let g = &g_all - &g_block[b];
            // A parameter only this block excites stays where the full fit put it.
            let tol = 1e-12 * a.diagonal().max().max(1e-300);
            a.svd(true, true)
                .solve(&(-g), tol)
                .unwrap_or_else(|_| DVector::zeros(p))
        })
        .collect();
    let mut total = 0.0;
    for (i, ri) in r.iter().enumerate() {
        let step = &steps[block_of(i, samples)];
        let predicted: f64 = free
            .iter()
            .enumerate()
            .map(|(c, &k)| lin.jacobian[(i, k)] * step[c])
            .sum();
        total += 0.5 * (ri + predicted).powi(2);
    }
    total
}
