//! The generic FMI layer: what a model of this library provides
//! ([`FmuModel`]: its variables' getters and setters, its step, its state),
//! the instance around any model ([`Instance`]: state machine, experiment
//! times, FMU state handles and their serialization), and the object-safe
//! [`Component`] that `api.rs` dispatches to, whichever model the GUID
//! passed to `fmi2Instantiate` chose.

use std::collections::BTreeMap;
use std::ffi::CStr;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::host::{Answer, Category, Host, Machine, Refusal, refuse};
use super::types::*;
use super::xml::fnv1a64;
use crate::params::shown;
use crate::system::MAX_TIME;

/// A fresh handle for an instance or an FMU state: never 0, never reused.
pub(super) fn new_handle() -> usize {
    static NEXT: AtomicUsize = AtomicUsize::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed) << 4
}

/// One model behind an FMU: the variables' values and the physics' step.
/// Calls reach it only in the states `states.rs` allows; the host tells
/// which state the instance is in and takes the log messages.
pub trait FmuModel: 'static {
    /// Everything an FMU state holds, the instance's state machine included.
    type Snapshot: Clone + Serialize + DeserializeOwned;

    /// The GUID of this model's description (serialized states carry its hash).
    fn guid() -> &'static str;
    /// `startTime` and `stopTime` of `fmi2SetupExperiment`, already checked to be representable.
    fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>);
    fn enter_initialization_mode(&mut self) {}
    /// The parameters set so far take effect.
    fn exit_initialization_mode(&mut self) -> Result<(), Refusal>;
    /// Back to the state after instantiation.
    fn reset(&mut self);
    fn get_real(&mut self, host: &mut Host, vrs: &[fmi2ValueReference], out: &mut [f64]) -> Answer;
    fn get_integer(&mut self, host: &mut Host, vrs: &[u32], out: &mut [i32]) -> Answer;
    fn get_boolean(&mut self, host: &mut Host, vrs: &[u32], out: &mut [bool]) -> Answer;
    fn get_string(&mut self, host: &mut Host, vrs: &[u32], out: &mut [fmi2String]) -> Answer;
    fn set_real(&mut self, host: &mut Host, vrs: &[u32], values: &[f64]) -> Answer;
    fn set_integer(&mut self, host: &mut Host, vrs: &[u32], values: &[i32]) -> Answer;
    fn set_boolean(&mut self, host: &mut Host, vrs: &[u32], values: &[bool]) -> Answer;
    fn set_string(&mut self, host: &mut Host, vrs: &[u32], values: &[Option<&CStr>]) -> Answer;
    /// One communication step from `t` (the master's `currentCommunicationPoint`).
    fn do_step(&mut self, t: f64, h: f64) -> Answer;
    /// What has ended once nothing is left to simulate (`fmi2Terminated`).
    fn ended(&self) -> Option<&'static str> {
        None
    }
    /// Hands what the model did on its own during a step to the logger.
    fn drain_events(&mut self, _host: &mut Host) {}
    fn time(&self) -> f64;
    fn snapshot(&self, machine: Machine) -> Self::Snapshot;
    /// Restores a snapshot and says which state the instance is in then.
    fn restore(&mut self, snapshot: &Self::Snapshot) -> Machine;
    /// A decoded snapshot is input like any other: the checks every other way in makes.
    fn check(snapshot: &Self::Snapshot) -> Result<(), String>;
}

/// One FMU instance of model `M`.
pub struct Instance<M: FmuModel> {
    pub host: Host,
    pub model: M,
    /// The FMU states this instance handed out and has not freed, by handle
    /// (boxed: a snapshot is kilobytes, which the map's nodes would move).
    states: BTreeMap<usize, Box<Stored<M::Snapshot>>>,
}

impl<M: FmuModel> Instance<M> {
    pub fn new(host: Host, model: M) -> Self {
        Self {
            host,
            model,
            states: BTreeMap::new(),
        }
    }

    fn owned(
        &mut self,
        function: &str,
        handle: usize,
    ) -> Result<&mut Box<Stored<M::Snapshot>>, Refusal> {
        self.states.get_mut(&handle).ok_or_else(|| {
            Refusal(format!(
                "{function}: FMUstate {handle:#x} was not created by this instance (or was freed)"
            ))
        })
    }

    /// Stores `snapshot` under a new handle, or over the existing state `into` of this instance.
    fn store(
        &mut self,
        function: &str,
        into: Option<usize>,
        snapshot: M::Snapshot,
    ) -> Result<usize, Refusal> {
        match into {
            None => {
                let handle = new_handle();
                self.states.insert(handle, Box::new(Stored::new(snapshot)));
                Ok(handle)
            }
            Some(handle) => {
                **self.owned(function, handle)? = Stored::new(snapshot);
                Ok(handle)
            }
        }
    }
}

/// A saved FMU state and, once asked for, its serialized form.
pub struct Stored<S> {
    snapshot: S,
    bytes: std::sync::OnceLock<Vec<u8>>,
}

impl<S> Stored<S> {
    fn new(snapshot: S) -> Self {
        Self {
            snapshot,
            bytes: std::sync::OnceLock::new(),
        }
    }
}

/// Times closer than this fraction of `max(1 s, |t|)` are one instant: the
/// tolerance of `currentCommunicationPoint` against the FMU's time (a
/// master's summed steps drift), the shortest step, and how far a step may
/// end past `stopTime` (fmpy's `isclose` lets a step end that far past it).
pub const TIME_RESOLUTION: f64 = 1e-9;

/// The resolution at time `t`, s.
pub fn resolution_at(t: f64) -> f64 {
    TIME_RESOLUTION * t.abs().max(1.0)
}

/// Checks shared by every model's `fmi2DoStep`: the step is positive and
/// resolved, the master's time is the model's, and the step ends by
/// `stopTime`. Returns the step to take: one that ends within the
/// resolution past `stopTime` ends at `stopTime`, so time never passes it.
pub fn check_step_times(now: f64, t: f64, h: f64, stop: Option<f64>) -> Result<f64, Refusal> {
    if !(h.is_finite() && h > 0.0) {
        return refuse(format!(
            "fmi2DoStep: communicationStepSize = {} s must be finite and > 0",
            shown(h)
        ));
    }
    if now + h > MAX_TIME {
        return refuse(format!(
            "fmi2DoStep: a step of {} s from {} s ends beyond the {} s the model's clock represents",
            shown(h),
            shown(now),
            shown(MAX_TIME)
        ));
    }
    if h < resolution_at(now) {
        return refuse(format!(
            "fmi2DoStep: communicationStepSize = {} s is below the time resolution at t = {} s \
             ({TIME_RESOLUTION:e} x max(1 s, |t|) = {} s); use a longer step",
            shown(h),
            shown(now),
            shown(resolution_at(now))
        ));
    }
    if !(t.is_finite() && (t - now).abs() <= resolution_at(now)) {
        return refuse(format!(
            "fmi2DoStep: currentCommunicationPoint = {} does not match the FMU's time {}",
            shown(t),
            shown(now)
        ));
    }
    match stop {
        Some(stop) if now + h > stop + resolution_at(stop) || stop - now < resolution_at(now) => {
            refuse(format!(
                "fmi2DoStep: the step would end at {} s, past the stopTime {} s of fmi2SetupExperiment",
                shown(now + h),
                shown(stop)
            ))
        }
        Some(stop) if now + h > stop => Ok(stop - now),
        _ => Ok(h),
    }
}

/// The one policy for an input outside its declared range, in every model:
/// the value is clamped to the range and the call answers fmi2OK (a driver
/// that overshoots the stroke a little is no error, and OMSimulator aborts
/// on an fmi2Warning from fmi2SetReal). The clamp is logged with the same
/// status, fmi2OK, under `logEvents`, once per excursion: `clamped` says
/// whether the previous value was clamped too.
pub fn clamp_input(
    host: &mut Host,
    name: &str,
    value: f64,
    (min, max): (f64, f64),
    clamped: &mut bool,
) -> f64 {
    let within = value.clamp(min, max);
    let outside = within != value;
    if outside && !*clamped && host.logs(Category::Events) {
        let text = format!(
            "fmi2SetReal: input `{name}` = {} is outside its range [{}, {}], clamped to {}; \
             further values are clamped without a message until the input is back in range",
            shown(value),
            shown(min),
            shown(max),
            shown(within)
        );
        host.log(fmi2OK, Category::Events, &text);
    }
    *clamped = outside;
    within
}

/// What `api.rs` calls on an instance, whatever its model.
pub trait Component {
    fn host(&mut self) -> &mut Host;
    fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>)
    -> Answer;
    fn enter_initialization_mode(&mut self) -> Answer;
    fn exit_initialization_mode(&mut self) -> Answer;
    fn terminate(&mut self) -> Answer;
    fn reset(&mut self) -> Answer;
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Answer;
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Answer;
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Answer;
    fn get_string(&mut self, vrs: &[u32], out: &mut [fmi2String]) -> Answer;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Answer;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Answer;
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Answer;
    fn set_string(&mut self, vrs: &[u32], values: &[Option<&CStr>]) -> Answer;
    fn do_step(&mut self, t: f64, h: f64) -> Answer;
    fn time(&self) -> f64;
    /// `fmi2GetBooleanStatus(fmi2Terminated)`: the model wants the run to end.
    fn terminated(&self) -> bool;
    /// `fmi2GetFMUstate`: the present state under a new handle (`into` = None) or over `into`.
    fn save_state(&mut self, function: &str, into: Option<usize>) -> Result<usize, Refusal>;
    fn restore_state(&mut self, function: &str, handle: usize) -> Answer;
    fn free_state(&mut self, function: &str, handle: usize) -> Answer;
    /// The state's serialized bytes, made once per state: a master asks the
    /// size, then the bytes.
    fn serialized_state(&mut self, function: &str, handle: usize) -> Result<&[u8], Refusal>;
    fn deserialize_state(
        &mut self,
        function: &str,
        bytes: &[u8],
        into: Option<usize>,
    ) -> Result<usize, Refusal>;
}

impl<M: FmuModel> Component for Instance<M> {
    fn host(&mut self) -> &mut Host {
        &mut self.host
    }

    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Answer {
        check_experiment(tolerance, start, stop)?;
        self.model.setup_experiment(start, stop);
        Ok(fmi2OK)
    }

    fn enter_initialization_mode(&mut self) -> Answer {
        self.model.enter_initialization_mode();
        self.host.machine = Machine::InitializationMode;
        Ok(fmi2OK)
    }

    fn exit_initialization_mode(&mut self) -> Answer {
        self.model
            .exit_initialization_mode()
            .map_err(|Refusal(m)| Refusal(format!("fmi2ExitInitializationMode: {m}")))?;
        self.host.machine = Machine::StepComplete;
        Ok(fmi2OK)
    }

    fn terminate(&mut self) -> Answer {
        self.host.machine = Machine::Terminated;
        Ok(fmi2OK)
    }

    fn reset(&mut self) -> Answer {
        self.model.reset();
        self.host.machine = Machine::Instantiated;
        Ok(fmi2OK)
    }

    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Answer {
        self.model.get_real(&mut self.host, vrs, out)
    }
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Answer {
        self.model.get_integer(&mut self.host, vrs, out)
    }
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Answer {
        self.model.get_boolean(&mut self.host, vrs, out)
    }
    fn get_string(&mut self, vrs: &[u32], out: &mut [fmi2String]) -> Answer {
        self.model.get_string(&mut self.host, vrs, out)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Answer {
        self.model.set_real(&mut self.host, vrs, values)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Answer {
        self.model.set_integer(&mut self.host, vrs, values)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Answer {
        self.model.set_boolean(&mut self.host, vrs, values)
    }
    fn set_string(&mut self, vrs: &[u32], values: &[Option<&CStr>]) -> Answer {
        self.model.set_string(&mut self.host, vrs, values)
    }

    /// A model that has ended answers fmi2Discard with fmi2Terminated true,
    /// as FMI 2.0 asks a slave that wants the run to end (section 4.2.3).
    fn do_step(&mut self, t: f64, h: f64) -> Answer {
        if let Some(what) = self.model.ended() {
            let message = format!(
                "fmi2DoStep: {what} (t = {} s): nothing is left to simulate; fmi2Terminated is true, end the run",
                shown(self.model.time())
            );
            self.host.log(fmi2Discard, Category::Discard, &message);
            self.host.machine = Machine::StepFailed;
            return Ok(fmi2Discard);
        }
        let status = self.model.do_step(t, h)?;
        self.model.drain_events(&mut self.host);
        Ok(status)
    }

    fn time(&self) -> f64 {
        self.model.time()
    }

    fn terminated(&self) -> bool {
        self.model.ended().is_some()
    }

    fn save_state(&mut self, function: &str, into: Option<usize>) -> Result<usize, Refusal> {
        let snapshot = self.model.snapshot(self.host.machine);
        self.store(function, into, snapshot)
    }

    fn restore_state(&mut self, function: &str, handle: usize) -> Answer {
        self.owned(function, handle)?;
        let stored = &self.states[&handle];
        self.host.machine = self.model.restore(&stored.snapshot);
        Ok(fmi2OK)
    }

    fn free_state(&mut self, function: &str, handle: usize) -> Answer {
        self.owned(function, handle)?;
        self.states.remove(&handle);
        Ok(fmi2OK)
    }

    fn serialized_state(&mut self, function: &str, handle: usize) -> Result<&[u8], Refusal> {
        let stored = self.owned(function, handle)?;
        Ok(stored
            .bytes
            .get_or_init(|| serialize::<M>(&stored.snapshot)))
    }

    fn deserialize_state(
        &mut self,
        function: &str,
        bytes: &[u8],
        into: Option<usize>,
    ) -> Result<usize, Refusal> {
        let snapshot = deserialize::<M>(bytes).map_err(|e| Refusal(format!("{function}: {e}")))?;
        self.store(function, into, snapshot)
    }
}

/// The arguments of `fmi2SetupExperiment`, the same for every model.
fn check_experiment(tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<(), Refusal> {
    let representable = |t: f64| t.is_finite() && t.abs() <= MAX_TIME;
    if !representable(start) {
        return refuse(format!(
            "fmi2SetupExperiment: startTime = {} s is outside the ±{} s the model represents",
            shown(start),
            shown(MAX_TIME)
        ));
    }
    if let Some(tol) = tolerance
        && !(tol.is_finite() && tol > 0.0)
    {
        return refuse(format!(
            "fmi2SetupExperiment: tolerance = {} must be finite and > 0",
            shown(tol)
        ));
    }
    if let Some(stop) = stop
        && !(representable(stop) && stop >= start)
    {
        return refuse(format!(
            "fmi2SetupExperiment: stopTime = {} s must be >= startTime = {} s and within ±{} s",
            shown(stop),
            shown(start),
            shown(MAX_TIME)
        ));
    }
    Ok(())
}

/// Serialized FMU state: magic, format version, GUID hash, payload length,
/// payload checksum, payload (bincode of the model's snapshot; floats bit-exact).
pub const STATE_MAGIC: &[u8; 8] = b"MRPEDAL\x01";
pub const STATE_FORMAT_VERSION: u32 = 3;
const HEADER: usize = 8 + 4 + 8 + 8 + 8;

/// The payload's checksum, eight bytes at a time: it only catches accidents
/// (the content is validated anyway), and FNV-1a byte by byte took 4 µs of
/// a 3 kB state's round trip.
pub fn checksum(payload: &[u8]) -> u64 {
    let mut words = payload.chunks_exact(8);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ payload.len() as u64;
    for w in &mut words {
        let w = u64::from_le_bytes(w.try_into().expect("8 bytes"));
        h = (h ^ w).wrapping_mul(0x0000_0100_0000_01b3).rotate_left(29);
    }
    fnv1a64(h, words.remainder())
}

fn guid_hash<M: FmuModel>() -> u64 {
    fnv1a64(0xcbf2_9ce4_8422_2325, M::guid().as_bytes())
}

pub fn serialize<M: FmuModel>(s: &M::Snapshot) -> Vec<u8> {
    // The payload is encoded in place behind the header, which is filled in
    // after: no second buffer, no copy (a pedal state is about 3 kB).
    let mut out = Vec::with_capacity(4096);
    out.extend_from_slice(STATE_MAGIC);
    out.extend_from_slice(&STATE_FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&guid_hash::<M>().to_le_bytes());
    out.resize(HEADER, 0);
    bincode::serde::encode_into_std_write(s, &mut out, bincode::config::standard())
        .expect("a snapshot always serializes");
    let len = (out.len() - HEADER) as u64;
    let sum = checksum(&out[HEADER..]);
    out[20..28].copy_from_slice(&len.to_le_bytes());
    out[28..36].copy_from_slice(&sum.to_le_bytes());
    out
}

pub fn deserialize<M: FmuModel>(bytes: &[u8]) -> Result<M::Snapshot, String> {
    if bytes.len() < HEADER || &bytes[..8] != STATE_MAGIC {
        return Err(format!(
            "not a serialized state of this FMU ({} bytes, no MRPEDAL header)",
            bytes.len()
        ));
    }
    let word = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != STATE_FORMAT_VERSION {
        return Err(format!(
            "serialized state format version {version}, this FMU reads {STATE_FORMAT_VERSION}"
        ));
    }
    if word(12) != guid_hash::<M>() {
        return Err("serialized state comes from an FMU with another GUID".into());
    }
    let len = word(20);
    if len != (bytes.len() - HEADER) as u64 {
        return Err(format!(
            "serialized state size mismatch: header says {len} payload bytes, got {}",
            bytes.len() - HEADER
        ));
    }
    let payload = &bytes[HEADER..];
    if word(28) != checksum(payload) {
        return Err("serialized state checksum mismatch (corrupted bytes)".into());
    }
    let (snapshot, used): (M::Snapshot, usize) =
        bincode::serde::decode_from_slice(payload, bincode::config::standard())
            .map_err(|e| format!("serialized state does not decode: {e}"))?;
    if used != payload.len() {
        return Err("serialized state has trailing bytes".into());
    }
    // A checksum only catches accidents: the content is input like any other.
    M::check(&snapshot)
        .map_err(|e| format!("serialized state is not one this FMU can be in: {e}"))?;
    Ok(snapshot)
}
