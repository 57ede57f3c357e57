//! What the `logCalls` category writes: each FMI call with its arguments,
//! e.g. `fmi2SetReal(vr=[3], value=[0.05])`. Arrays are read only through
//! the checks the call itself makes (a NULL or misaligned pointer shows as
//! `NULL`), and only while the category is on: a call that is not traced
//! formats nothing.

use std::ffi::CStr;
use std::fmt::Debug;

use super::types::*;

/// Elements of an array shown; the rest are counted.
const SHOWN: usize = 16;

/// `[a, b, …]` of the `n` elements at `p`, each shown by `show`.
///
/// # Safety
/// As for the call: the master promises `n` readable elements at `p`.
pub unsafe fn array<T: Copy>(p: *const T, n: usize, show: impl Fn(T) -> String) -> String {
    let Some(items) = (unsafe { super::boundary::slice(p, n) }) else {
        return "NULL".into();
    };
    let mut parts: Vec<String> = items.iter().take(SHOWN).map(|&x| show(x)).collect();
    if n > SHOWN {
        parts.push(format!("… {n} in all"));
    }
    format!("[{}]", parts.join(", "))
}

/// Value references, integers and reals as Rust writes them (`0.05`, `1e-5`).
pub fn debug<T: Debug>(x: T) -> String {
    format!("{x:?}")
}

pub fn boolean(b: fmi2Boolean) -> String {
    (b != fmi2False).to_string()
}

/// A C string in quotes, or `NULL`.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string from the master.
pub unsafe fn string(p: fmi2String) -> String {
    if p.is_null() {
        "NULL".into()
    } else {
        // SAFETY: as promised by the caller.
        format!("{:?}", unsafe { CStr::from_ptr(p) }.to_string_lossy())
    }
}

/// The name of an `fmi2StatusKind`.
pub fn status_kind(kind: fmi2StatusKind) -> String {
    [
        (fmi2DoStepStatus, "fmi2DoStepStatus"),
        (fmi2PendingStatus, "fmi2PendingStatus"),
        (fmi2LastSuccessfulTime, "fmi2LastSuccessfulTime"),
        (fmi2Terminated, "fmi2Terminated"),
    ]
    .iter()
    .find(|(k, _)| *k == kind)
    .map_or_else(|| kind.to_string(), |(_, name)| name.to_string())
}
