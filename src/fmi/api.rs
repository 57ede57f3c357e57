//! The exported FMI 2.0 functions (`fmi2Functions.h`), Co-Simulation and
//! the Model Exchange ones (which answer fmi2Error with a log message).
//!
//! Every entry point:
//! - accepts a component only if it is a live instance of this library:
//!   components and FMU states are opaque handles from a counter, never
//!   reused while the process lives, so NULL, foreign, freed or stale
//!   handles answer fmi2Error instead of reaching another instance;
//! - checks the state table (`states.rs`), then pointers and array sizes
//!   before building slices;
//! - runs inside `catch_unwind`: no panic crosses the C boundary; a panic
//!   puts the instance into the error state and is logged through the
//!   master's logger, never printed on the host's stderr.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use std::ffi::CStr;
use std::os::raw::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};

pub use super::boundary::live_instances;
use super::boundary::{
    catch_in_call, live, panic_text, quiet_panics_inside_calls, register, slice, slice_mut,
    unregister,
};
use super::component::Component;
use super::host::{Answer, Category, Host, Logger, Machine, Refusal};
use super::states::Function;
use super::trace::{array, boolean, debug, status_kind, string};
use super::types::*;

/// Runs `f` on the live instance `c` if the state table allows `function`
/// in its present state: refusals and panics are logged and put the
/// instance into the error state (a refused set leaves it as it was).
/// `args` formats the call's arguments for `logCalls`, only while it is on.
fn with_instance(
    c: fmi2Component,
    function: Function,
    args: impl FnOnce() -> String,
    f: impl FnOnce(&mut dyn Component) -> Answer,
) -> fmi2Status {
    let Some(p) = live(c as usize) else {
        return fmi2Error;
    };
    let result = catch_in_call(|| {
        // SAFETY: `c` is a live instance created by fmi2Instantiate; FMI
        // forbids using one instance from two threads at once.
        let inst = unsafe { &mut *p };
        let host = inst.host();
        if host.logs(Category::Calls) {
            let call = format!("{}({})", function.name(), args());
            host.log(fmi2OK, Category::Calls, &call);
        }
        match function.refusal(host.machine) {
            Some(message) => Err(Refusal(message)),
            None => f(inst),
        }
    });
    // SAFETY: as above; the closure's borrow has ended.
    let inst = unsafe { &mut *p };
    let (outcome, keeps_state) = match result {
        Ok(Ok(status)) => return status,
        Ok(Err(Refusal(message))) if function.refusal_keeps_state() => {
            (format!("{message}; nothing was set"), true)
        }
        Ok(Err(Refusal(message))) => (message, false),
        Err(payload) => (
            format!(
                "{}: internal error ({}); the instance is in the error state",
                function.name(),
                panic_text(payload.as_ref())
            ),
            false,
        ),
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let host = inst.host();
        if !keeps_state {
            host.machine = Machine::Error;
        }
        host.log(fmi2Error, Category::Error, &outcome);
    }));
    fmi2Error
}

fn null(function: &str, what: &str) -> Refusal {
    Refusal(format!("{function}: `{what}` is NULL (or misaligned)"))
}

unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a CStr> {
    if p.is_null() {
        None
    } else {
        // SAFETY: a NUL-terminated string from the master.
        Some(unsafe { CStr::from_ptr(p) })
    }
}

// ---------------------------------------------------------------- packaging

/// What `build.rs` packs, asked of the freshly built library so the
/// archives cannot disagree with it: for model `k` (0, 1, ... until NULL)
/// `what` = 0 its modelIdentifier, 1 its `modelDescription.xml`, 2 its
/// `documentation/index.html`; `k` = -1 with `what` = 0 the SSP's
/// `SystemStructure.ssd`. Strings owned by the library.
#[unsafe(no_mangle)]
pub extern "C" fn mrpedal_fmu_text(
    k: std::os::raw::c_int,
    what: std::os::raw::c_int,
) -> *const c_char {
    static TEXTS: std::sync::LazyLock<Vec<[std::ffi::CString; 3]>> =
        std::sync::LazyLock::new(|| {
            let text = |s: String| std::ffi::CString::new(s).unwrap_or_default();
            super::MODELS
                .iter()
                .map(|m| {
                    [
                        text(m.identifier.into()),
                        text((m.model_description)().into()),
                        text((m.documentation)()),
                    ]
                })
                .collect()
        });
    static SSD: std::sync::LazyLock<std::ffi::CString> = std::sync::LazyLock::new(|| {
        std::ffi::CString::new(super::ssp::system_structure()).unwrap_or_default()
    });
    let found = match (usize::try_from(k), usize::try_from(what)) {
        (Ok(k), Ok(what)) => TEXTS.get(k).and_then(|texts| texts.get(what)),
        _ if k == -1 && what == 0 => Some(&*SSD),
        _ => None,
    };
    found.map_or(std::ptr::null(), |text| text.as_ptr())
}

// ---------------------------------------------------------------- common

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2SetDebugLogging,
        || unsafe {
            format!(
                "loggingOn={}, categories={}",
                boolean(loggingOn),
                array(categories, nCategories, |p| string(p))
            )
        },
        |inst| {
            let inst = inst.host();
            let list = unsafe { slice(categories, nCategories) }
                .ok_or_else(|| null("fmi2SetDebugLogging", "categories"))?;
            let mut names = Vec::with_capacity(list.len());
            for &p in list {
                let name = unsafe { c_str(p) }
                    .ok_or_else(|| null("fmi2SetDebugLogging", "categories[k]"))?;
                names.push(name.to_str().unwrap_or("<not UTF-8>"));
            }
            inst.set_debug_logging(loggingOn != fmi2False, &names)
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    quiet_panics_inside_calls();
    let result = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() || !functions.is_aligned() {
            return std::ptr::null_mut();
        }
        // SAFETY: checked non-null; the master's callback structure.
        let callbacks = unsafe { *functions };
        let name = unsafe { c_str(instanceName) };
        let logger = Logger {
            callback: callbacks.logger,
            environment: callbacks.componentEnvironment,
        };
        let resources = unsafe { c_str(fmuResourceLocation) }.and_then(|s| s.to_str().ok());
        let mut host = Host::new(name.unwrap_or(c""), logger, loggingOn != fmi2False);
        let guid = unsafe { c_str(fmuGUID) };
        let model = guid.and_then(|g| super::model_by_guid(g.to_bytes()));
        let refusal = if name.is_none() {
            Some("fmi2Instantiate: instanceName is NULL".to_string())
        } else if fmuType != fmi2CoSimulation {
            Some(format!(
                "fmi2Instantiate: fmuType = {fmuType}: {} is a Co-Simulation FMU only (fmi2CoSimulation = 1)",
                model.map_or("this FMU", |m| m.identifier)
            ))
        } else {
            match (guid, model) {
                (None, _) => Some("fmi2Instantiate: fmuGUID is NULL".to_string()),
                (Some(g), None) => Some(format!(
                    "fmi2Instantiate: wrong GUID {:?}; this binary is {}",
                    g.to_string_lossy(),
                    super::MODELS
                        .iter()
                        .map(|m| format!("{} {}", m.identifier, (m.guid)()))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
                (Some(_), Some(_)) => None,
            }
        };
        let Some(model) = model.filter(|_| refusal.is_none()) else {
            host.log(fmi2Error, Category::Error, refusal.as_deref().unwrap_or(""));
            return std::ptr::null_mut();
        };
        register((model.instantiate)(host, resources)) as fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if let Some(mut inst) = unregister(c as usize) {
            let host = inst.host();
            if host.logs(Category::Calls) {
                host.log(fmi2OK, Category::Calls, "fmi2FreeInstance()");
            }
        }
    }));
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2SetupExperiment,
        || {
            format!(
                "toleranceDefined={}, tolerance={tolerance:?}, startTime={startTime:?}, stopTimeDefined={}, stopTime={stopTime:?}",
                boolean(toleranceDefined),
                boolean(stopTimeDefined)
            )
        },
        |inst| {
            inst.setup_experiment(
                (toleranceDefined != fmi2False).then_some(tolerance),
                startTime,
                (stopTimeDefined != fmi2False).then_some(stopTime),
            )
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2EnterInitializationMode,
        String::new,
        |inst| inst.enter_initialization_mode(),
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2ExitInitializationMode,
        String::new,
        |inst| inst.exit_initialization_mode(),
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with_instance(c, Function::fmi2Terminate, String::new, |inst| {
        inst.terminate()
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with_instance(c, Function::fmi2Reset, String::new, |inst| inst.reset())
}

// ---------------------------------------------------------------- get / set

/// A typed get: `vr` and `value` checked, then `get` on the instance.
///
/// # Safety
/// As for the FMI call: `nvr` elements at `vr` and at `value`.
unsafe fn get_values<T>(
    c: fmi2Component,
    function: Function,
    (vr, nvr, value): (*const fmi2ValueReference, usize, *mut T),
    get: impl FnOnce(&mut dyn Component, &[fmi2ValueReference], &mut [T]) -> Answer,
) -> fmi2Status {
    with_instance(
        c,
        function,
        || unsafe { format!("vr={}", array(vr, nvr, debug)) },
        |inst| {
            let vrs = unsafe { slice(vr, nvr) }.ok_or_else(|| null(function.name(), "vr"))?;
            let out =
                unsafe { slice_mut(value, nvr) }.ok_or_else(|| null(function.name(), "value"))?;
            get(inst, vrs, out)
        },
    )
}

/// A typed set: `vr` and `value` checked (each value shown by `show`
/// under `logCalls`), then `set` on the instance.
///
/// # Safety
/// As for the FMI call: `nvr` elements at `vr` and at `value`.
unsafe fn set_values<T: Copy>(
    c: fmi2Component,
    function: Function,
    (vr, nvr, value): (*const fmi2ValueReference, usize, *const T),
    show: impl Fn(T) -> String,
    set: impl FnOnce(&mut dyn Component, &[fmi2ValueReference], &[T]) -> Answer,
) -> fmi2Status {
    with_instance(
        c,
        function,
        || unsafe {
            format!(
                "vr={}, value={}",
                array(vr, nvr, debug),
                array(value, nvr, show)
            )
        },
        |inst| {
            let vrs = unsafe { slice(vr, nvr) }.ok_or_else(|| null(function.name(), "vr"))?;
            let values =
                unsafe { slice(value, nvr) }.ok_or_else(|| null(function.name(), "value"))?;
            set(inst, vrs, values)
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    let call = (vr, nvr, value);
    unsafe { get_values(c, Function::fmi2GetReal, call, |i, v, o| i.get_real(v, o)) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let call = (vr, nvr, value);
    unsafe {
        get_values(c, Function::fmi2GetInteger, call, |i, v, o| {
            i.get_integer(v, o)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let call = (vr, nvr, value);
    let get = |inst: &mut dyn Component, vrs: &[fmi2ValueReference], out: &mut [fmi2Boolean]| {
        let mut read = vec![false; vrs.len()];
        let status = inst.get_boolean(vrs, &mut read)?;
        for (o, b) in out.iter_mut().zip(read) {
            *o = if b { fmi2True } else { fmi2False };
        }
        Ok(status)
    };
    unsafe { get_values(c, Function::fmi2GetBoolean, call, get) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let call = (vr, nvr, value);
    unsafe {
        get_values(c, Function::fmi2GetString, call, |i, v, o| {
            i.get_string(v, o)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    let call = (vr, nvr, value);
    unsafe {
        set_values(c, Function::fmi2SetReal, call, debug, |i, v, x| {
            i.set_real(v, x)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let call = (vr, nvr, value);
    unsafe {
        set_values(c, Function::fmi2SetInteger, call, debug, |i, v, x| {
            i.set_integer(v, x)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let call = (vr, nvr, value);
    let set = |inst: &mut dyn Component, vrs: &[fmi2ValueReference], values: &[fmi2Boolean]| {
        // fmi2Boolean has two values (FMI 2.0 §2.1.2); anything else is
        // a master's bug, not a true.
        if let Some((k, b)) =
            (values.iter().enumerate()).find(|(_, b)| **b != fmi2True && **b != fmi2False)
        {
            return Err(Refusal(format!(
                "fmi2SetBoolean: value[{k}] = {b} is neither fmi2True (1) nor fmi2False (0)"
            )));
        }
        let values: Vec<bool> = values.iter().map(|&b| b == fmi2True).collect();
        inst.set_boolean(vrs, &values)
    };
    unsafe { set_values(c, Function::fmi2SetBoolean, call, boolean, set) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let call = (vr, nvr, value);
    let show = |p| unsafe { string(p) };
    let set = |inst: &mut dyn Component, vrs: &[fmi2ValueReference], values: &[fmi2String]| {
        let values: Vec<Option<&CStr>> = values.iter().map(|&p| unsafe { c_str(p) }).collect();
        inst.set_string(vrs, &values)
    };
    unsafe { set_values(c, Function::fmi2SetString, call, show, set) }
}

// ---------------------------------------------------------------- FMU state

/// The handle of an FMU state the master passes (NULL refused).
fn handle_of(function: &str, state: fmi2FMUstate) -> Result<usize, Refusal> {
    if state.is_null() {
        return Err(null(function, "FMUstate"));
    }
    Ok(state as usize)
}

/// Stores the state `save` makes under the master's `*state`: a new handle
/// if it is NULL, else over the existing state of this instance.
fn store_state(
    function: &str,
    state: *mut fmi2FMUstate,
    save: impl FnOnce(Option<usize>) -> Result<usize, Refusal>,
) -> Answer {
    if state.is_null() || !state.is_aligned() {
        return Err(null(function, "FMUstate"));
    }
    // SAFETY: checked non-null and aligned: the master's fmi2FMUstate variable.
    let existing = unsafe { *state };
    let handle = save((!existing.is_null()).then_some(existing as usize))?;
    unsafe { *state = handle as fmi2FMUstate };
    Ok(fmi2OK)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    with_instance(c, Function::fmi2GetFMUstate, String::new, |inst| {
        store_state("fmi2GetFMUstate", FMUstate, |into| {
            inst.save_state("fmi2GetFMUstate", into)
        })
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2SetFMUstate,
        || format!("FMUstate={FMUstate:?}"),
        |inst| inst.restore_state("fmi2SetFMUstate", handle_of("fmi2SetFMUstate", FMUstate)?),
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    with_instance(c, Function::fmi2FreeFMUstate, String::new, |inst| {
        if FMUstate.is_null() {
            return Ok(fmi2OK);
        }
        if !FMUstate.is_aligned() {
            return Err(null("fmi2FreeFMUstate", "FMUstate"));
        }
        // SAFETY: checked non-null and aligned.
        let state = unsafe { *FMUstate };
        if state.is_null() {
            return Ok(fmi2OK);
        }
        inst.free_state("fmi2FreeFMUstate", state as usize)?;
        unsafe { *FMUstate = std::ptr::null_mut() };
        Ok(fmi2OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2SerializedFMUstateSize,
        || format!("FMUstate={FMUstate:?}"),
        |inst| {
            let function = "fmi2SerializedFMUstateSize";
            let bytes = inst.serialized_state(function, handle_of(function, FMUstate)?)?;
            if size.is_null() || !size.is_aligned() {
                return Err(null(function, "size"));
            }
            // SAFETY: `size` checked non-null and aligned.
            unsafe { *size = bytes.len() };
            Ok(fmi2OK)
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2SerializeFMUstate,
        || format!("FMUstate={FMUstate:?}, size={size}"),
        |inst| {
            let function = "fmi2SerializeFMUstate";
            let bytes = inst.serialized_state(function, handle_of(function, FMUstate)?)?;
            if size < bytes.len() {
                return Err(Refusal(format!(
                    "fmi2SerializeFMUstate: buffer of {size} bytes, the state needs {} (see fmi2SerializedFMUstateSize)",
                    bytes.len()
                )));
            }
            let out = unsafe { slice_mut(serializedState as *mut u8, bytes.len()) }
                .ok_or_else(|| null(function, "serializedState"))?;
            out.copy_from_slice(bytes);
            Ok(fmi2OK)
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2DeSerializeFMUstate,
        || format!("size={size}"),
        |inst| {
            let function = "fmi2DeSerializeFMUstate";
            let bytes = unsafe { slice(serializedState as *const u8, size) }
                .ok_or_else(|| null(function, "serializedState"))?;
            store_state(function, FMUstate, |into| {
                inst.deserialize_state(function, bytes, into)
            })
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2GetDirectionalDerivative,
        || format!("nUnknown={_nUnknown}, nKnown={_nKnown}"),
        |_| {
            Err(Refusal(
                "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative=false)"
                    .into(),
            ))
        },
    )
}

// ---------------------------------------------------------------- co-simulation

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2SetRealInputDerivatives,
        || format!("nvr={_nvr}"),
        |_| {
            Err(Refusal(
                "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)".into(),
            ))
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2GetRealOutputDerivatives,
        || format!("nvr={_nvr}"),
        |_| {
            Err(Refusal(
                "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)".into(),
            ))
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2DoStep,
        || {
            format!(
                "currentCommunicationPoint={currentCommunicationPoint:?}, communicationStepSize={communicationStepSize:?}"
            )
        },
        |inst| inst.do_step(currentCommunicationPoint, communicationStepSize),
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // Never allowed: fmi2DoStep never returns fmi2Pending, so no step is in progress.
    with_instance(c, Function::fmi2CancelStep, String::new, |_| unreachable!())
}

fn status_query<T>(
    inst: &mut dyn Component,
    function: &str,
    value: *mut T,
    kind: fmi2StatusKind,
    answer: Option<T>,
) -> Answer {
    if value.is_null() || !value.is_aligned() {
        return Err(null(function, "value"));
    }
    match answer {
        Some(v) => {
            // SAFETY: checked non-null and aligned.
            unsafe { *value = v };
            Ok(fmi2OK)
        }
        None => {
            inst.host().log(
                fmi2Discard,
                Category::Discard,
                &format!("{function}: status kind {kind} is not available from this FMU"),
            );
            Ok(fmi2Discard)
        }
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2GetStatus,
        || format!("s={}", status_kind(s)),
        |inst| {
            let answer = (s == fmi2DoStepStatus).then_some(fmi2OK);
            status_query(inst, "fmi2GetStatus", value, s, answer)
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2GetRealStatus,
        || format!("s={}", status_kind(s)),
        |inst| {
            let answer = (s == fmi2LastSuccessfulTime).then_some(inst.time());
            status_query(inst, "fmi2GetRealStatus", value, s, answer)
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2GetIntegerStatus,
        || format!("s={}", status_kind(s)),
        |inst| status_query(inst, "fmi2GetIntegerStatus", value, s, None),
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2GetBooleanStatus,
        || format!("s={}", status_kind(s)),
        |inst| {
            let terminated = if inst.terminated() {
                fmi2True
            } else {
                fmi2False
            };
            let answer = (s == fmi2Terminated).then_some(terminated);
            status_query(inst, "fmi2GetBooleanStatus", value, s, answer)
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    with_instance(
        c,
        Function::fmi2GetStringStatus,
        || format!("s={}", status_kind(s)),
        |inst| status_query(inst, "fmi2GetStringStatus", value, s, None),
    )
}

// ---------------------------------------------------------------- model exchange

macro_rules! model_exchange_only {
    ($fname:ident ( $($arg:ident : $t:ty),* )) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $fname(c: fmi2Component, $($arg: $t),*) -> fmi2Status {
            $(let _ = $arg;)*
            // The state table allows Model Exchange functions in no state.
            let args = || {
                let parts: &[String] = &[$(format!("{}={:?}", stringify!($arg), $arg)),*];
                parts.join(", ")
            };
            with_instance(c, Function::$fname, args, |_| unreachable!())
        }
    };
}

model_exchange_only!(fmi2EnterEventMode());
model_exchange_only!(fmi2NewDiscreteStates(eventInfo: *mut fmi2EventInfo));
model_exchange_only!(fmi2EnterContinuousTimeMode());
model_exchange_only!(fmi2CompletedIntegratorStep(
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean
));
model_exchange_only!(fmi2SetTime(time: fmi2Real));
model_exchange_only!(fmi2SetContinuousStates(x: *const fmi2Real, nx: usize));
model_exchange_only!(fmi2GetDerivatives(derivatives: *mut fmi2Real, nx: usize));
model_exchange_only!(fmi2GetEventIndicators(eventIndicators: *mut fmi2Real, ni: usize));
model_exchange_only!(fmi2GetContinuousStates(x: *mut fmi2Real, nx: usize));
model_exchange_only!(fmi2GetNominalsOfContinuousStates(x_nominal: *mut fmi2Real, nx: usize));
