//! Test helpers: an FMU instance driven through the exported C functions,
//! with a logger that records every message.
#![allow(dead_code)]

use std::ffi::{CStr, CString, c_char, c_void};
use std::sync::Mutex;

use mrpedal::fmi::api::*;
use mrpedal::fmi::types::*;

/// Messages an instance sent: (status, category, text).
#[derive(Default)]
pub struct Log {
    pub messages: Mutex<Vec<(i32, String, String)>>,
}

impl Log {
    pub fn count(&self) -> usize {
        self.messages.lock().unwrap().len()
    }
    pub fn last(&self) -> String {
        self.messages
            .lock()
            .unwrap()
            .last()
            .map(|m| m.2.clone())
            .unwrap_or_default()
    }
}

/// The FMU calls the logger as `(env, name, status, category, "%s", text)`:
/// with six integer-class arguments a non-variadic function receives exactly
/// these on the x86_64 and aarch64 Linux calling conventions (stable Rust
/// cannot define a variadic function).
unsafe extern "C" fn record(
    env: *mut c_void,
    _name: *const c_char,
    status: i32,
    category: *const c_char,
    format: *const c_char,
    text: *const c_char,
) {
    let log = unsafe { &*(env as *const Log) };
    let text = unsafe { CStr::from_ptr(text) }
        .to_string_lossy()
        .into_owned();
    let format = unsafe { CStr::from_ptr(format) }.to_string_lossy();
    assert_eq!(format, "%s");
    let category = unsafe { CStr::from_ptr(category) }
        .to_string_lossy()
        .into_owned();
    log.messages.lock().unwrap().push((status, category, text));
}

pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    type Six = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        i32,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    type Variadic =
        unsafe extern "C" fn(*mut c_void, *const c_char, i32, *const c_char, *const c_char, ...);
    let logger: Six = record;
    fmi2CallbackFunctions {
        // SAFETY: see `record`.
        logger: Some(unsafe { std::mem::transmute::<Six, Variadic>(logger) }),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    }
}

pub fn vr(name: &str) -> u32 {
    mrpedal::fmi::value_reference(name).unwrap_or_else(|| panic!("no variable {name}"))
}

pub fn guid() -> CString {
    CString::new(mrpedal::fmi::guid()).unwrap()
}

/// A co-simulation instance of the library's model `identifier`
/// (modelIdentifier), logging on, with the log it writes to.
pub fn instantiate_model(identifier: &str) -> (fmi2Component, Box<Log>) {
    let model = mrpedal::fmi::model_named(identifier).expect("a model of this library");
    let log = Box::<Log>::default();
    let cb = callbacks(&log);
    let guid = CString::new((model.guid)()).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            c"m".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            fmi2False,
            fmi2True,
        )
    };
    assert!(!c.is_null(), "{identifier}: {}", log.last());
    (c, log)
}

pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<Log>,
    pub time: f64,
}

impl Fmu {
    pub fn instantiate(logging_on: bool) -> Self {
        let log = Box::<Log>::default();
        let cb = callbacks(&log);
        let c = unsafe {
            fmi2Instantiate(
                c"pedal".as_ptr(),
                fmi2CoSimulation,
                guid().as_ptr(),
                std::ptr::null(),
                &cb,
                fmi2False,
                logging_on as i32,
            )
        };
        assert!(!c.is_null(), "instantiate: {}", log.last());
        Self { c, log, time: 0.0 }
    }

    /// Instantiated, experiment at 0, initialized.
    pub fn ready() -> Self {
        let mut f = Self::instantiate(false);
        f.init();
        f
    }

    pub fn init(&mut self) {
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(self.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2OK
            );
            assert_eq!(fmi2EnterInitializationMode(self.c), fmi2OK);
            assert_eq!(
                fmi2ExitInitializationMode(self.c),
                fmi2OK,
                "{}",
                self.log.last()
            );
        }
        self.time = 0.0;
    }

    pub fn set_real(&mut self, name: &str, value: f64) -> i32 {
        unsafe { fmi2SetReal(self.c, &vr(name), 1, &value) }
    }

    pub fn get_real(&mut self, name: &str) -> f64 {
        let mut v = f64::NAN;
        let s = unsafe { fmi2GetReal(self.c, &vr(name), 1, &mut v) };
        assert_eq!(s, fmi2OK, "get {name}: {}", self.log.last());
        v
    }

    pub fn get_reals(&mut self, vrs: &[u32]) -> Vec<f64> {
        let mut v = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        assert_eq!(s, fmi2OK, "{}", self.log.last());
        v
    }

    pub fn get_bool(&mut self, name: &str) -> bool {
        let mut v = 0;
        let s = unsafe { fmi2GetBoolean(self.c, &vr(name), 1, &mut v) };
        assert_eq!(s, fmi2OK, "{}", self.log.last());
        v != 0
    }

    pub fn set_integer(&mut self, name: &str, value: i32) -> i32 {
        unsafe { fmi2SetInteger(self.c, &vr(name), 1, &value) }
    }

    pub fn set_bool(&mut self, name: &str, value: bool) -> i32 {
        let v = value as i32;
        unsafe { fmi2SetBoolean(self.c, &vr(name), 1, &v) }
    }

    pub fn step(&mut self, h: f64) -> i32 {
        let s = unsafe { fmi2DoStep(self.c, self.time, h, fmi2True) };
        if s == fmi2OK {
            self.time += h;
        }
        s
    }

    pub fn get_state(&mut self) -> fmi2FMUstate {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, &mut state) }, fmi2OK);
        state
    }

    pub fn set_state(&mut self, state: fmi2FMUstate, time: f64) {
        assert_eq!(unsafe { fmi2SetFMUstate(self.c, state) }, fmi2OK);
        self.time = time;
    }

    pub fn serialize(&mut self, state: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(self.c, state, &mut size) },
            fmi2OK
        );
        let mut bytes = vec![0u8; size];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(self.c, state, bytes.as_mut_ptr() as *mut i8, size) },
            fmi2OK
        );
        bytes
    }

    pub fn deserialize(&mut self, bytes: &[u8]) -> (i32, fmi2FMUstate) {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        let s = unsafe {
            fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const i8, bytes.len(), &mut state)
        };
        (s, state)
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// The outputs compared between runs.
pub const OUTPUTS: [&str; 6] = [
    "pedal_force",
    "coil_current",
    "pwm_duty",
    "reference_force",
    "pedal_velocity_estimate",
    "brake_demand",
];

pub fn output_vrs() -> Vec<u32> {
    OUTPUTS.iter().map(|n| vr(n)).collect()
}
