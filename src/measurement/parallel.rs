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

/// `a` and `b` in parallel (rayon's `join`); a panic in either is its error.
pub fn join<A: Send, B: Send>(
    what: &'static str,
    a: impl FnOnce() -> Result<A> + Send,
    b: impl FnOnce() -> Result<B> + Send,
) -> (Result<A>, Result<B>) {
    rayon::join(
        || catch_unwind(AssertUnwindSafe(a)).unwrap_or(Err(MeasurementError::Panicked(what))),
        || catch_unwind(AssertUnwindSafe(b)).unwrap_or(Err(MeasurementError::Panicked(what))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_is_the_error_of_its_item_and_the_others_finish() {
        let out = map(&[1, 2, 3], "testing", |&k| {
            if k == 2 {
                panic!("item {k}");
            }
            Ok(10 * k)
        });
        assert!(matches!(out[0], Ok(10)));
        assert!(matches!(out[1], Err(MeasurementError::Panicked("testing"))));
        assert!(matches!(out[2], Ok(30)));
        let (a, b) = join("testing", || Ok(1), || -> Result<i32> { panic!("beside") });
        assert!(matches!(a, Ok(1)));
        assert!(matches!(b, Err(MeasurementError::Panicked("testing"))));
    }
}
