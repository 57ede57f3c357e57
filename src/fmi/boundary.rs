//! What crosses the C boundary: the registry of live instances, whose
//! handles are what a master holds as an `fmi2Component` (FMU states take
//! their handles from the same counter, `component.rs`), the arrays a
//! master passes, and the panics that must not cross it.

use std::cell::Cell;
use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Once, RwLock};

use super::component::{Component, new_handle};

/// An instance owned by the registry (created by `Box::into_raw`).
struct Owned(*mut dyn Component);
// SAFETY: FMI forbids using one instance from two threads at once; the
// registry only hands the pointer to the thread that calls with its handle.
unsafe impl Send for Owned {}
unsafe impl Sync for Owned {}

static LIVE: RwLock<BTreeMap<usize, Owned>> = RwLock::new(BTreeMap::new());

/// How many instances were freed so far: a thread's last lookup stays valid
/// while this is unchanged (handles are never reused).
static FREED: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// The last instance this thread reached: (handle, `FREED` then, pointer).
    /// A master calls one instance many times in a row; the lock is then skipped.
    static LAST: Cell<Option<(usize, usize, *mut dyn Component)>> = const { Cell::new(None) };
}

/// The live instance of `handle`, if it is one.
pub(super) fn live(handle: usize) -> Option<*mut dyn Component> {
    let freed = FREED.load(Ordering::SeqCst);
    if let Some((h, f, p)) = LAST.get()
        && h == handle
        && f == freed
    {
        return Some(p);
    }
    let p = LIVE
        .read()
        .unwrap_or_else(|e| e.into_inner())
        .get(&handle)
        .map(|owned| owned.0)?;
    LAST.set(Some((handle, freed, p)));
    Some(p)
}

/// Number of live instances (for the tests: nothing leaks).
pub fn live_instances() -> usize {
    LIVE.read().unwrap_or_else(|e| e.into_inner()).len()
}

/// Registers a new instance: its handle, what the master gets as its `fmi2Component`.
pub(super) fn register(instance: Box<dyn Component>) -> usize {
    let handle = new_handle();
    LIVE.write()
        .unwrap_or_else(|e| e.into_inner())
        .insert(handle, Owned(Box::into_raw(instance)));
    handle
}

/// Takes the instance of `handle` off the registry, to be dropped.
pub(super) fn unregister(handle: usize) -> Option<Box<dyn Component>> {
    let removed = LIVE
        .write()
        .unwrap_or_else(|e| e.into_inner())
        .remove(&handle)?;
    // Every thread's cached lookup of it is stale from here on.
    FREED.fetch_add(1, Ordering::SeqCst);
    // SAFETY: created by Box::into_raw in `register`, now unregistered.
    Some(unsafe { Box::from_raw(removed.0) })
}

thread_local! {
    /// Inside an FMI call: a panic is reported through the master's logger.
    static IN_CALL: Cell<bool> = const { Cell::new(false) };
}

/// Keeps panic messages raised inside an FMI call off the host's stderr
/// (`with_instance` logs them); any other panic of the host prints as before.
pub(super) fn quiet_panics_inside_calls() {
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_CALL.get() {
                previous(info);
            }
        }));
    });
}

pub(super) fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// `f` inside an FMI call: a panic is caught, its message kept off stderr.
pub(super) fn catch_in_call<R>(f: impl FnOnce() -> R) -> std::thread::Result<R> {
    IN_CALL.set(true);
    let result = catch_unwind(AssertUnwindSafe(f));
    IN_CALL.set(false);
    result
}

/// A slice from a C array; `n == 0` is always fine, else the pointer must be non-null and aligned.
pub(super) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() || !p.is_aligned() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return None;
    }
    // SAFETY: the master promises `n` readable elements at `p` (FMI 2.0).
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

pub(super) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() || !p.is_aligned() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return None;
    }
    // SAFETY: the master promises `n` writable elements at `p` (FMI 2.0).
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}
