//! Independent pieces of work (candidates, Jacobian columns, cross-correlations)
//! on rayon's one pool: nested maps share the cores instead of each spawning
//! its own threads, so a long candidate's columns use the core a finished
//! one left. Results come back in the order of the items.

use std::panic::{AssertUnwindSafe, catch_unwind};

use rayon::prelude::*;

use super::error::{MeasurementError, Result};

/// `f` over `items` in parallel; a panic in one item is that item's error
/// (`Panicked(what)`), not the end of the process.
pub fn map<T: Sync, R: Send>(
    items: &[T],
    what: &'static str,
    f: impl Fn(&T) -> Result<R> + Sync,
) -> Vec<Result<R>> {
    items
        .par_iter()
        .map(|x| {
            catch_unwind(AssertUnwindSafe(|| f(x))).unwrap_or(Err(MeasurementError::Panicked(what)))
        })
        .collect()
}
