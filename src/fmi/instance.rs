//! One FMU instance: the FMI 2.0 Co-Simulation state machine and argument
//! checks around one [`PedalSystem`]. Safe Rust; the C boundary is `api.rs`.

use std::collections::BTreeSet;
use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::access::{self, Mismatch};
use super::description::{Causality, Kind, LOG_CATEGORIES, Var, VarInfo, Variability};
use super::types::*;
use super::{guid, table};
use crate::params::{ParameterFile, SystemParams};
use crate::system::{Outputs, PedalSystem};

/// The FMI 2.0 Co-Simulation states this FMU has (it never is in stepInProgress).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Machine {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    /// A call returned fmi2Error: only reading, fmi2Reset, fmi2SetFMUstate,
    /// fmi2DeSerializeFMUstate and fmi2FreeInstance are accepted.
    Error,
}

/// Log category indices (positions in `LOG_CATEGORIES`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Warning = 0,
    Discard = 1,
    Error = 2,
    Fatal = 3,
    Calls = 4,
}

/// Displacement changes smaller than this are floating-point noise, m.
pub const INPUT_JITTER: f64 = 1e-12;

/// A refused call: fmi2Error with this message.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal(pub String);

pub type Answer = Result<fmi2Status, Refusal>;

fn refuse<T>(message: impl Into<String>) -> Result<T, Refusal> {
    Err(Refusal(message.into()))
}

/// Everything an FMU state holds: the whole instance but its logger and name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub machine: Machine,
    pub params: SystemParams,
    pub input: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub system: PedalSystem,
    pub dirty: bool,
    pub parameter_file: String,
}

pub struct Logger {
    pub callback: fmi2CallbackLogger,
    pub environment: fmi2ComponentEnvironment,
}

pub struct Instance {
    pub name: CString,
    logger: Logger,
    logging_on: bool,
    categories: [bool; LOG_CATEGORIES.len()],
    resource_dir: Option<PathBuf>,
    pub(crate) machine: Machine,
    params: SystemParams,
    input: f64,
    start_time: f64,
    stop_time: Option<f64>,
    system: PedalSystem,
    /// Parameters changed since the system was last built (before the run).
    dirty: bool,
    parameter_file: CString,
    outputs: Option<Outputs>,
    /// The FMU states this instance handed out and has not freed (addresses of `Box<Snapshot>`).
    pub(crate) states: BTreeSet<usize>,
    /// Messages logged so far (counted for the tests of "every refusal is logged").
    pub logged: u64,
}

/// `file:` URI of the resources folder to a path.
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri
        .strip_prefix("file://")
        .or_else(|| uri.strip_prefix("file:"))?;
    // file://host/path is not supported; file:///path and file:/path are.
    let rest = rest.strip_prefix("localhost").unwrap_or(rest);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        if bytes[k] == b'%' && k + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[k + 1..k + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            k += 3;
        } else {
            out.push(bytes[k]);
            k += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

impl Instance {
    pub fn new(
        name: &CStr,
        logger: Logger,
        logging_on: bool,
        resource_location: Option<&str>,
    ) -> Self {
        let params = SystemParams::default();
        Self {
            name: name.to_owned(),
            logger,
            logging_on,
            // Logging on at instantiation: every category but the call trace.
            categories: std::array::from_fn(|k| k != Category::Calls as usize),
            resource_dir: resource_location.and_then(resource_path),
            machine: Machine::Instantiated,
            params,
            input: 0.0,
            start_time: 0.0,
            stop_time: None,
            system: PedalSystem::new(params, 0.0).expect("default parameters are valid"),
            dirty: false,
            parameter_file: CString::default(),
            outputs: None,
            states: BTreeSet::new(),
            logged: 0,
        }
    }

    /// Sends a message to the master's logger. Errors and fatal errors always
    /// go out (fmi2Error means "look at the log"); warnings, discards and the
    /// call trace only while logging is on and their category is enabled.
    pub fn log(&mut self, status: fmi2Status, category: Category, message: &str) {
        let always = matches!(category, Category::Error | Category::Fatal);
        if !(always || self.logging_on && self.categories[category as usize]) {
            return;
        }
        self.logged += 1;
        let Some(callback) = self.logger.callback else {
            return;
        };
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let category = CString::new(LOG_CATEGORIES[category as usize].0).unwrap_or_default();
        // SAFETY: the master's logger, called as the standard says, with a
        // fixed "%s" format so the text is never interpreted.
        unsafe {
            callback(
                self.logger.environment,
                self.name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            );
        }
    }

    pub fn logs_calls(&self) -> bool {
        self.logging_on && self.categories[Category::Calls as usize]
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Answer {
        let mut enabled = [categories.is_empty(); LOG_CATEGORIES.len()];
        for name in categories {
            match LOG_CATEGORIES.iter().position(|(c, _)| c == name) {
                Some(k) => enabled[k] = true,
                None => {
                    return refuse(format!(
                        "fmi2SetDebugLogging: unknown log category `{name}`; the categories are {}",
                        LOG_CATEGORIES.map(|(c, _)| c).join(", ")
                    ));
                }
            }
        }
        self.logging_on = on;
        self.categories = enabled;
        Ok(fmi2OK)
    }

    fn expect(&self, function: &str, allowed: &[Machine]) -> Result<(), Refusal> {
        if allowed.contains(&self.machine) {
            Ok(())
        } else {
            refuse(format!(
                "{function} is not allowed in state {:?} (allowed in {:?})",
                self.machine, allowed
            ))
        }
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Answer {
        self.expect("fmi2SetupExperiment", &[Machine::Instantiated])?;
        if !start_time.is_finite() {
            return refuse(format!(
                "fmi2SetupExperiment: startTime = {start_time} is not finite"
            ));
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return refuse(format!(
                "fmi2SetupExperiment: tolerance = {tol} must be finite and > 0"
            ));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return refuse(format!(
                "fmi2SetupExperiment: stopTime = {stop} must be finite and >= startTime = {start_time}"
            ));
        }
        self.start_time = start_time;
        self.stop_time = stop_time;
        self.dirty = true;
        Ok(fmi2OK)
    }

    /// Rebuilds the system from the parameters before the run if they changed.
    fn build(&mut self) -> Result<(), Refusal> {
        if !self.dirty {
            return Ok(());
        }
        let mut system = self.system.clone();
        system
            .set_initial_params(self.params, self.start_time)
            .map_err(|e| Refusal(format!("invalid parameters: {e}")))?;
        system.set_pedal_displacement(self.input);
        self.system = system;
        self.outputs = None;
        self.dirty = false;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Answer {
        self.expect("fmi2EnterInitializationMode", &[Machine::Instantiated])?;
        self.dirty = true;
        self.machine = Machine::InitializationMode;
        Ok(fmi2OK)
    }

    pub fn exit_initialization_mode(&mut self) -> Answer {
        self.expect("fmi2ExitInitializationMode", &[Machine::InitializationMode])?;
        self.build()
            .map_err(|Refusal(m)| Refusal(format!("fmi2ExitInitializationMode: {m}")))?;
        self.machine = Machine::StepComplete;
        Ok(fmi2OK)
    }

    pub fn terminate(&mut self) -> Answer {
        self.expect("fmi2Terminate", &[Machine::StepComplete])?;
        self.machine = Machine::Terminated;
        Ok(fmi2OK)
    }

    /// Back to the state after instantiation: default parameters, time 0.
    pub fn reset(&mut self) -> Answer {
        let params = SystemParams::default();
        self.params = params;
        self.input = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.system = PedalSystem::new(params, 0.0).expect("default parameters are valid");
        self.dirty = false;
        self.parameter_file = CString::default();
        self.outputs = None;
        self.machine = Machine::Instantiated;
        Ok(fmi2OK)
    }

    fn info(function: &str, vr: fmi2ValueReference) -> Result<&'static VarInfo, Refusal> {
        table().get(vr as usize).ok_or_else(|| {
            Refusal(format!(
                "{function}: unknown value reference {vr} (the FMU has 0..{})",
                table().len() - 1
            ))
        })
    }

    fn wrong_type(function: &str, info: &VarInfo) -> Refusal {
        let kind = match info.kind {
            Kind::Real { .. } => "Real",
            Kind::Integer { .. } => "Integer",
            Kind::Boolean { .. } => "Boolean",
            Kind::Enumeration { .. } => "Enumeration (use fmi2GetInteger/fmi2SetInteger)",
            Kind::String { .. } => "String",
        };
        Refusal(format!(
            "{function}: variable `{}` (value reference {}) is of type {kind}",
            info.name,
            table().iter().position(|v| v == info).unwrap_or(0)
        ))
    }

    const READABLE: [Machine; 5] = [
        Machine::Instantiated,
        Machine::InitializationMode,
        Machine::StepComplete,
        Machine::Terminated,
        Machine::Error,
    ];

    /// The outputs at the present instant (settled, cached until the next change).
    fn current_outputs(&mut self) -> Result<Outputs, Refusal> {
        if let Some(o) = self.outputs {
            return Ok(o);
        }
        if matches!(
            self.machine,
            Machine::Instantiated | Machine::InitializationMode
        ) {
            self.build()?;
        }
        let o = if self.machine == Machine::Error {
            self.system.peek_outputs()
        } else {
            self.system.outputs()
        };
        self.outputs = Some(o);
        Ok(o)
    }

    pub fn get_real(&mut self, vrs: &[fmi2ValueReference], values: &mut [f64]) -> Answer {
        self.expect("fmi2GetReal", &Self::READABLE)?;
        let mut outputs = None;
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            let info = Self::info("fmi2GetReal", *vr)?;
            if info.causality == Causality::Output && outputs.is_none() {
                outputs = Some(self.current_outputs()?);
            }
            let o = outputs.unwrap_or_default();
            *value = access::get_real(info.var, &self.params, &o, self.input)
                .map_err(|Mismatch::WrongType| Self::wrong_type("fmi2GetReal", info))?;
        }
        Ok(fmi2OK)
    }

    pub fn get_integer(&mut self, vrs: &[fmi2ValueReference], values: &mut [i32]) -> Answer {
        self.expect("fmi2GetInteger", &Self::READABLE)?;
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            let info = Self::info("fmi2GetInteger", *vr)?;
            *value = access::get_integer(info.var, &self.params)
                .map_err(|_| Self::wrong_type("fmi2GetInteger", info))?;
        }
        Ok(fmi2OK)
    }

    pub fn get_boolean(&mut self, vrs: &[fmi2ValueReference], values: &mut [bool]) -> Answer {
        self.expect("fmi2GetBoolean", &Self::READABLE)?;
        let mut outputs = None;
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            let info = Self::info("fmi2GetBoolean", *vr)?;
            if info.causality == Causality::Output && outputs.is_none() {
                outputs = Some(self.current_outputs()?);
            }
            *value = access::get_boolean(info.var, &self.params, &outputs.unwrap_or_default())
                .map_err(|_| Self::wrong_type("fmi2GetBoolean", info))?;
        }
        Ok(fmi2OK)
    }

    /// The string values (pointers stay valid until the next call that changes them).
    pub fn get_string(&mut self, vrs: &[fmi2ValueReference], values: &mut [fmi2String]) -> Answer {
        self.expect("fmi2GetString", &Self::READABLE)?;
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            let info = Self::info("fmi2GetString", *vr)?;
            match info.var {
                Var::ParameterFile => *value = self.parameter_file.as_ptr(),
                _ => return Err(Self::wrong_type("fmi2GetString", info)),
            }
        }
        Ok(fmi2OK)
    }

    /// May `info` be set now? The input always (before terminate); fixed parameters
    /// before the end of initialization; tunable ones also between steps.
    fn check_settable(&self, function: &str, info: &VarInfo) -> Result<(), Refusal> {
        self.expect(
            function,
            &[
                Machine::Instantiated,
                Machine::InitializationMode,
                Machine::StepComplete,
            ],
        )?;
        let ok = match (info.causality, info.variability) {
            (Causality::Input, _) => true,
            (Causality::Output, _) => {
                return refuse(format!(
                    "{function}: `{}` is an output and cannot be set",
                    info.name
                ));
            }
            (Causality::Parameter, Variability::Tunable) => true,
            (Causality::Parameter, _) => self.machine != Machine::StepComplete,
        };
        if ok {
            Ok(())
        } else {
            refuse(format!(
                "{function}: `{}` is a fixed parameter and can only be set before fmi2ExitInitializationMode",
                info.name
            ))
        }
    }

    /// Applies a change of parameters: before the run it is kept for the
    /// build; during the run it goes to the system at once (all or nothing).
    fn apply_params(&mut self, function: &str, params: SystemParams) -> Result<(), Refusal> {
        if self.machine == Machine::StepComplete {
            self.system
                .set_params(params)
                .map_err(|e| Refusal(format!("{function}: {e}")))?;
        } else {
            self.dirty = true;
        }
        self.params = params;
        self.outputs = None;
        Ok(())
    }

    pub fn set_real(&mut self, vrs: &[fmi2ValueReference], values: &[f64]) -> Answer {
        let mut params = self.params;
        let mut input = None;
        for (vr, &value) in vrs.iter().zip(values) {
            let info = Self::info("fmi2SetReal", *vr)?;
            self.check_settable("fmi2SetReal", info)?;
            let Kind::Real { min, max, .. } = info.kind else {
                return Err(Self::wrong_type("fmi2SetReal", info));
            };
            if !value.is_finite() {
                return refuse(format!(
                    "fmi2SetReal: `{}` = {value} is not a finite number",
                    info.name
                ));
            }
            if info.causality == Causality::Input {
                input = Some(value);
                continue;
            }
            if !(min..=max).contains(&value) {
                return refuse(format!(
                    "fmi2SetReal: `{}` = {value} is outside its range [{min}, {max}]",
                    info.name
                ));
            }
            access::set_real_param(info.var, &mut params, value)
                .map_err(|_| Self::wrong_type("fmi2SetReal", info))?;
        }
        if params != self.params {
            self.apply_params("fmi2SetReal", params)?;
        }
        let mut status = fmi2OK;
        if let Some(s) = input {
            let max = self.params.plant.kinematics.max_displacement;
            // Interpolating masters produce floating-point jitter (0.1 becomes
            // 0.09999999999999999) on a held pedal; the core would read that as
            // a release and disengage the clutch. Changes below 1 pm (far below
            // the encoder's resolution) are no motion.
            let s = if (s - self.input).abs() < INPUT_JITTER {
                self.input
            } else {
                s
            };
            let clamped = s.clamp(0.0, max);
            if clamped != s {
                status = fmi2Warning;
                self.log(
                    fmi2Warning,
                    Category::Warning,
                    &format!(
                        "fmi2SetReal: pedal_displacement = {s} m is outside [0, {max}] m, clamped to {clamped}"
                    ),
                );
            }
            self.input = clamped;
            if matches!(
                self.machine,
                Machine::Instantiated | Machine::InitializationMode
            ) {
                self.dirty = true;
            } else {
                self.system.set_pedal_displacement(clamped);
            }
            self.outputs = None;
        }
        Ok(status)
    }

    pub fn set_integer(&mut self, vrs: &[fmi2ValueReference], values: &[i32]) -> Answer {
        let mut params = self.params;
        for (vr, &value) in vrs.iter().zip(values) {
            let info = Self::info("fmi2SetInteger", *vr)?;
            self.check_settable("fmi2SetInteger", info)?;
            match access::set_integer(info.var, &mut params, value) {
                Ok(true) => {}
                Ok(false) => {
                    return refuse(format!(
                        "fmi2SetInteger: `{}` = {value} is outside its range",
                        info.name
                    ));
                }
                Err(_) => return Err(Self::wrong_type("fmi2SetInteger", info)),
            }
        }
        if params != self.params {
            self.apply_params("fmi2SetInteger", params)?;
        }
        Ok(fmi2OK)
    }

    pub fn set_boolean(&mut self, vrs: &[fmi2ValueReference], values: &[bool]) -> Answer {
        let mut params = self.params;
        for (vr, &value) in vrs.iter().zip(values) {
            let info = Self::info("fmi2SetBoolean", *vr)?;
            self.check_settable("fmi2SetBoolean", info)?;
            access::set_boolean(info.var, &mut params, value)
                .map_err(|_| Self::wrong_type("fmi2SetBoolean", info))?;
        }
        if params != self.params {
            self.apply_params("fmi2SetBoolean", params)?;
        }
        Ok(fmi2OK)
    }

    pub fn set_string(&mut self, vrs: &[fmi2ValueReference], values: &[Option<&CStr>]) -> Answer {
        for (vr, value) in vrs.iter().zip(values) {
            let info = Self::info("fmi2SetString", *vr)?;
            self.check_settable("fmi2SetString", info)?;
            let Some(value) = value else {
                return refuse(format!("fmi2SetString: value for `{}` is NULL", info.name));
            };
            match info.var {
                Var::ParameterFile => self.load_parameter_file(value)?,
                _ => return Err(Self::wrong_type("fmi2SetString", info)),
            }
        }
        Ok(fmi2OK)
    }

    fn load_parameter_file(&mut self, value: &CStr) -> Result<(), Refusal> {
        let text = value
            .to_str()
            .map_err(|_| Refusal("fmi2SetString: parameter_file is not UTF-8".into()))?;
        if !text.is_empty() {
            let path = Path::new(text);
            let candidates: Vec<PathBuf> = if path.is_absolute() {
                vec![path.to_path_buf()]
            } else {
                self.resource_dir
                    .iter()
                    .map(|d| d.join(path))
                    .chain(std::iter::once(path.to_path_buf()))
                    .collect()
            };
            let found = candidates.iter().find(|p| p.is_file()).ok_or_else(|| {
                Refusal(format!(
                    "fmi2SetString: parameter_file `{text}` not found (looked at {candidates:?})"
                ))
            })?;
            let params = ParameterFile::load(found)
                .map_err(|e| Refusal(format!("fmi2SetString: parameter_file: {e}")))?;
            self.apply_params("fmi2SetString", params)?;
        }
        self.parameter_file = value.to_owned();
        Ok(())
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Answer {
        self.expect("fmi2DoStep", &[Machine::StepComplete])?;
        if !(h.is_finite() && h > 0.0) {
            return refuse(format!(
                "fmi2DoStep: communicationStepSize = {h} must be finite and > 0"
            ));
        }
        let now = self.system.time();
        if !(t.is_finite() && (t - now).abs() <= 1e-9 * now.abs().max(1.0)) {
            return refuse(format!(
                "fmi2DoStep: currentCommunicationPoint = {t} does not match the FMU's time {now}"
            ));
        }
        self.system.do_step(h);
        self.outputs = None;
        Ok(fmi2OK)
    }

    pub fn time(&self) -> f64 {
        self.system.time()
    }

    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            machine: self.machine,
            params: self.params,
            input: self.input,
            start_time: self.start_time,
            stop_time: self.stop_time,
            system: self.system.clone(),
            dirty: self.dirty,
            parameter_file: self.parameter_file.to_string_lossy().into_owned(),
        }
    }

    pub fn restore(&mut self, s: &Snapshot) {
        self.machine = s.machine;
        self.params = s.params;
        self.input = s.input;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.system = s.system.clone();
        self.dirty = s.dirty;
        self.parameter_file = CString::new(s.parameter_file.replace('\0', "")).unwrap_or_default();
        self.outputs = None;
    }
}

/// Serialized FMU state: magic, format version, GUID hash, payload length,
/// payload checksum, payload (bincode of [`Snapshot`]; floats bit-exact).
pub const STATE_MAGIC: &[u8; 8] = b"MRPEDAL\x01";
pub const STATE_FORMAT_VERSION: u32 = 1;
const HEADER: usize = 8 + 4 + 8 + 8 + 8;

fn guid_hash() -> u64 {
    super::description::fnv1a64(0xcbf2_9ce4_8422_2325, guid().as_bytes())
}

pub fn serialize(s: &Snapshot) -> Vec<u8> {
    let payload = bincode::serde::encode_to_vec(s, bincode::config::standard())
        .expect("a snapshot always serializes");
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(STATE_MAGIC);
    out.extend_from_slice(&STATE_FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&guid_hash().to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&super::description::fnv1a64(1, &payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

pub fn deserialize(bytes: &[u8]) -> Result<Snapshot, String> {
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
    if word(12) != guid_hash() {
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
    if word(28) != super::description::fnv1a64(1, payload) {
        return Err("serialized state checksum mismatch (corrupted bytes)".into());
    }
    let (snapshot, used): (Snapshot, usize) =
        bincode::serde::decode_from_slice(payload, bincode::config::standard())
            .map_err(|e| format!("serialized state does not decode: {e}"))?;
    if used != payload.len() {
        return Err("serialized state has trailing bytes".into());
    }
    Ok(snapshot)
}
