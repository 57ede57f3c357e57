//! The pedal's model behind `MRBrakePedal`, with its header: the argument checks around one
//! [`PedalSystem`] and the FMI semantics of each call (which variables may
//! be set when, what a state holds), as an [`FmuModel`]. Which call is
//! allowed in which state is `states.rs`'s table, checked before a call gets
//! here; the instance around the model is `component.rs`'s. Safe Rust; the C
//! boundary is `api.rs`.

use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::fmi::component::{self, FmuModel};
use crate::fmi::finite::non_finite_field;
use crate::fmi::host::refuse;
pub use crate::fmi::host::{Answer, Category, Host, Logger, Machine, Refusal};
use crate::fmi::types::*;
use crate::fmi::variables::{
    Causality, INPUT_NAME, MAX_PEDAL_SPEED, Var, Variability, fixed_after_initialization,
    output_out_of_range, table,
};
use crate::fmi::xml::{Header, pedal_declared, write_model_description};
use crate::params::{ParameterFile, SystemParams, registry, shown};
use crate::system::{MAX_TIME, Outputs, PedalSystem};

pub const MODEL_NAME: &str = "MRBrakePedal";
pub const PEDAL_HEADER: Header = Header {
    name: MODEL_NAME,
    title: "MR-damper brake pedal simulator",
    description: MODEL_DESCRIPTION,
    source: "src/fmi/variables.rs",
    default_experiment: DEFAULT_EXPERIMENT,
};
const MODEL_DESCRIPTION: &str = "Magnetorheological-damper brake pedal simulator for brake-by-wire cars (Wang et al.): pedal, gears, overrunning clutch, disk MR damper, PWM-driven coil, sensors and the RTZRC controller with its comparison modes. A step spans at most 10^6 control updates (n x pwm_period)";
const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 10.0, 0.001);

/// The pedal's complete `modelDescription.xml` and its GUID; `version` is the crate version.
pub fn model_description(version: &str) -> (String, String) {
    write_model_description(&PEDAL_HEADER, version, &pedal_declared())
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
    pub explicit: Vec<bool>,
}

/// The pedal's side of an instance: parameters, input and the system.
pub struct Pedal {
    resource_dir: Option<PathBuf>,
    params: SystemParams,
    input: f64,
    /// The last input was outside the stroke (its warning is logged).
    input_clamped: bool,
    start_time: f64,
    stop_time: Option<f64>,
    system: PedalSystem,
    /// Parameters changed since the system was last built (before the run).
    dirty: bool,
    parameter_file: CString,
    /// Which registry parameters a master set by name (fmi2Set*): they win
    /// over a `parameter_file`, whichever comes first.
    explicit: Vec<bool>,
    outputs: Option<Outputs>,
}

/// The largest parameter file read, bytes: every parameter with a comment
/// takes about 5 kB, and a bound keeps one fmi2SetString short.
pub const MAX_PARAMETER_FILE: u64 = 1 << 20;

/// The parameters of the file at `path`, read only up to [`MAX_PARAMETER_FILE`].
fn read_parameter_file(path: &Path) -> Result<SystemParams, Refusal> {
    use std::io::Read;
    let failed = |e: &dyn std::fmt::Display| {
        Refusal(format!(
            "fmi2SetString: parameter_file `{}`: {e}",
            path.display()
        ))
    };
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_PARAMETER_FILE + 1).read_to_string(&mut text))
        .map_err(|e| failed(&e))?;
    if text.len() as u64 > MAX_PARAMETER_FILE {
        return Err(failed(&format_args!(
            "larger than {MAX_PARAMETER_FILE} bytes, the most a parameter file has \
             (all parameters take about 5 kB); is it the right file?"
        )));
    }
    let name = path.display().to_string();
    ParameterFile::parse(&text, &name)
        .map(|file| file.body.parameters)
        .map_err(|e| Refusal(format!("fmi2SetString: parameter_file: {e}")))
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

impl Pedal {
    pub fn new(resource_location: Option<&str>) -> Self {
        let params = SystemParams::default();
        Self {
            resource_dir: resource_location.and_then(resource_path),
            params,
            input: 0.0,
            input_clamped: false,
            start_time: 0.0,
            stop_time: None,
            system: PedalSystem::new(params, 0.0).expect("default parameters are valid"),
            dirty: false,
            parameter_file: CString::default(),
            explicit: vec![false; registry::registry().len()],
            outputs: None,
        }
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

    fn info(function: &str, vr: fmi2ValueReference) -> Result<&'static Var, Refusal> {
        table().get(vr as usize).ok_or_else(|| {
            Refusal(format!(
                "{function}: unknown value reference {vr} (the FMU has 0..{})",
                table().len() - 1
            ))
        })
    }

    fn wrong_type(function: &str, vr: fmi2ValueReference, var: &Var) -> Refusal {
        Refusal(format!(
            "{function}: variable `{}` (value reference {vr}) is of type {:?}",
            var.name(),
            var.fmi_type()
        ))
    }

    /// The outputs at the present instant (settled, cached until the next change).
    fn current_outputs(&mut self, machine: Machine) -> Result<Outputs, Refusal> {
        if let Some(o) = self.outputs {
            return Ok(o);
        }
        if machine == Machine::InitializationMode {
            self.build()?;
        }
        let o = if machine == Machine::Error {
            self.system.peek_outputs()
        } else {
            self.system.outputs()
        };
        // Never answer fmi2OK with a value the model description rules out.
        if let Some(why) = unanswerable(&o) {
            return refuse(why);
        }
        self.outputs = Some(o);
        Ok(o)
    }

    /// The outputs if any of `vrs` is an output (computed once per call).
    fn outputs_for(
        &mut self,
        machine: Machine,
        vrs: &[fmi2ValueReference],
    ) -> Result<Outputs, Refusal> {
        let any_output = vrs.iter().any(|&vr| {
            table()
                .get(vr as usize)
                .is_some_and(|v| v.causality() == Causality::Output)
        });
        if any_output {
            self.current_outputs(machine)
        } else {
            Ok(Outputs::default())
        }
    }

    /// May `var` be set now? The input always (before terminate); fixed
    /// parameters before the end of initialization; tunable ones also between steps.
    fn check_settable(machine: Machine, function: &str, var: &Var) -> Result<(), Refusal> {
        let ok = match (var.causality(), var.variability()) {
            (Causality::Input, _) => true,
            (Causality::Output, _) => {
                return refuse(format!(
                    "{function}: `{}` is an output and cannot be set",
                    var.name()
                ));
            }
            (Causality::Parameter, Variability::Tunable) => true,
            (Causality::Parameter, _) => machine != Machine::StepComplete,
        };
        if ok {
            Ok(())
        } else {
            refuse(fixed_after_initialization(function, var.name()))
        }
    }

    /// Applies a change of parameters: before the run it is kept for the
    /// build; during the run it goes to the system at once (all or nothing).
    fn apply_params(
        &mut self,
        machine: Machine,
        function: &str,
        params: SystemParams,
    ) -> Result<(), Refusal> {
        if machine == Machine::StepComplete {
            self.system
                .set_params(params)
                .map_err(|e| Refusal(format!("{function}: {e}")))?;
        } else {
            params
                .validate()
                .map_err(|e| Refusal(format!("{function}: {e}")))?;
            self.dirty = true;
        }
        self.params = params;
        self.outputs = None;
        Ok(())
    }

    /// Applies parameters a master set by value reference and remembers them
    /// as set explicitly.
    fn apply_explicit(
        &mut self,
        machine: Machine,
        function: &str,
        params: SystemParams,
        vrs: &[fmi2ValueReference],
    ) -> Result<(), Refusal> {
        if params != self.params {
            self.apply_params(machine, function, params)?;
        }
        for &vr in vrs {
            if let Some(Var::Param(p)) = table().get(vr as usize) {
                self.explicit[p.index] = true;
            }
        }
        Ok(())
    }

    /// The pedal displacement from now on, clamped to the stroke (the one
    /// input policy of every model, `component::clamp_input`).
    fn set_input(&mut self, host: &mut Host, s: f64) -> fmi2Status {
        let stroke = (0.0, self.params.plant.kinematics.max_displacement);
        let clamped = component::clamp_input(host, INPUT_NAME, s, stroke, &mut self.input_clamped);
        self.input = clamped;
        if matches!(
            host.machine,
            Machine::Instantiated | Machine::InitializationMode
        ) {
            self.dirty = true;
        } else {
            self.system.set_pedal_displacement(clamped);
        }
        self.outputs = None;
        fmi2OK
    }

    fn load_parameter_file(&mut self, machine: Machine, value: &CStr) -> Result<(), Refusal> {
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
            let mut params = read_parameter_file(found)?;
            for p in registry::registry()
                .iter()
                .filter(|p| self.explicit[p.index])
            {
                p.copy(&self.params, &mut params);
            }
            self.apply_params(machine, "fmi2SetString", params)?;
        }
        self.parameter_file = value.to_owned();
        Ok(())
    }
}

impl FmuModel for Pedal {
    type Snapshot = Snapshot;

    fn guid() -> &'static str {
        crate::fmi::guid()
    }

    fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) {
        self.start_time = start_time;
        self.stop_time = stop_time;
        self.dirty = true;
    }

    fn enter_initialization_mode(&mut self) {
        self.dirty = true;
    }

    fn exit_initialization_mode(&mut self) -> Result<(), Refusal> {
        self.build()
    }

    /// Back to the state after instantiation: default parameters, time 0.
    fn reset(&mut self) {
        *self = Self {
            resource_dir: self.resource_dir.take(),
            ..Self::new(None)
        };
    }

    fn get_real(
        &mut self,
        host: &mut Host,
        vrs: &[fmi2ValueReference],
        values: &mut [f64],
    ) -> Answer {
        let o = self.outputs_for(host.machine, vrs)?;
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            let var = Self::info("fmi2GetReal", vr)?;
            *value = var
                .get_real(&self.params, &o, self.input)
                .ok_or_else(|| Self::wrong_type("fmi2GetReal", vr, var))?;
        }
        Ok(fmi2OK)
    }

    fn get_integer(&mut self, _: &mut Host, vrs: &[u32], values: &mut [i32]) -> Answer {
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            let var = Self::info("fmi2GetInteger", vr)?;
            *value = var
                .get_integer(&self.params)
                .ok_or_else(|| Self::wrong_type("fmi2GetInteger", vr, var))?;
        }
        Ok(fmi2OK)
    }

    fn get_boolean(
        &mut self,
        host: &mut Host,
        vrs: &[fmi2ValueReference],
        values: &mut [bool],
    ) -> Answer {
        let o = self.outputs_for(host.machine, vrs)?;
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            let var = Self::info("fmi2GetBoolean", vr)?;
            *value = var
                .get_boolean(&self.params, &o)
                .ok_or_else(|| Self::wrong_type("fmi2GetBoolean", vr, var))?;
        }
        Ok(fmi2OK)
    }

    /// The string values (pointers stay valid until the next call that changes them).
    fn get_string(&mut self, _: &mut Host, vrs: &[u32], values: &mut [fmi2String]) -> Answer {
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            let var = Self::info("fmi2GetString", vr)?;
            match var {
                Var::ParameterFile => *value = self.parameter_file.as_ptr(),
                _ => return Err(Self::wrong_type("fmi2GetString", vr, var)),
            }
        }
        Ok(fmi2OK)
    }

    fn set_real(&mut self, host: &mut Host, vrs: &[u32], values: &[f64]) -> Answer {
        // The parameters are copied only if a parameter is set: setting the
        // input alone, as every step does, touches the input only.
        let mut params: Option<SystemParams> = None;
        let mut input = None;
        for (&vr, &value) in vrs.iter().zip(values) {
            let var = Self::info("fmi2SetReal", vr)?;
            Self::check_settable(host.machine, "fmi2SetReal", var)?;
            let Some((min, max)) = var.real_range() else {
                return Err(Self::wrong_type("fmi2SetReal", vr, var));
            };
            if !value.is_finite() {
                return refuse(format!(
                    "fmi2SetReal: `{}` = {} is not a finite number",
                    var.name(),
                    shown(value)
                ));
            }
            match var {
                Var::Input => input = Some(value),
                Var::Param(param) if (min..=max).contains(&value) => {
                    param.set(params.get_or_insert(self.params), value);
                }
                _ => {
                    return refuse(format!(
                        "fmi2SetReal: `{}` = {} is outside its range [{}, {}]",
                        var.name(),
                        shown(value),
                        shown(min),
                        shown(max)
                    ));
                }
            }
        }
        if let Some(params) = params {
            self.apply_explicit(host.machine, "fmi2SetReal", params, vrs)?;
        }
        Ok(match input {
            Some(s) => self.set_input(host, s),
            None => fmi2OK,
        })
    }

    fn set_integer(&mut self, host: &mut Host, vrs: &[u32], values: &[i32]) -> Answer {
        let mut params = self.params;
        for (&vr, &value) in vrs.iter().zip(values) {
            let var = Self::info("fmi2SetInteger", vr)?;
            Self::check_settable(host.machine, "fmi2SetInteger", var)?;
            match var.set_integer(&mut params, value) {
                Some(true) => {}
                Some(false) => {
                    return refuse(format!(
                        "fmi2SetInteger: `{}` = {}",
                        var.name(),
                        var.integer_refusal(value)
                    ));
                }
                None => return Err(Self::wrong_type("fmi2SetInteger", vr, var)),
            }
        }
        self.apply_explicit(host.machine, "fmi2SetInteger", params, vrs)?;
        Ok(fmi2OK)
    }

    fn set_boolean(&mut self, host: &mut Host, vrs: &[u32], values: &[bool]) -> Answer {
        let mut params = self.params;
        for (&vr, &value) in vrs.iter().zip(values) {
            let var = Self::info("fmi2SetBoolean", vr)?;
            Self::check_settable(host.machine, "fmi2SetBoolean", var)?;
            var.set_boolean(&mut params, value)
                .ok_or_else(|| Self::wrong_type("fmi2SetBoolean", vr, var))?;
        }
        self.apply_explicit(host.machine, "fmi2SetBoolean", params, vrs)?;
        Ok(fmi2OK)
    }

    fn set_string(&mut self, host: &mut Host, vrs: &[u32], values: &[Option<&CStr>]) -> Answer {
        for (&vr, value) in vrs.iter().zip(values) {
            let var = Self::info("fmi2SetString", vr)?;
            Self::check_settable(host.machine, "fmi2SetString", var)?;
            let Some(value) = value else {
                return refuse(format!("fmi2SetString: value for `{}` is NULL", var.name()));
            };
            match var {
                Var::ParameterFile => self.load_parameter_file(host.machine, value)?,
                _ => return Err(Self::wrong_type("fmi2SetString", vr, var)),
            }
        }
        Ok(fmi2OK)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Answer {
        let now = self.system.time();
        let h = component::check_step_times(now, t, h, self.stop_time)?;
        self.system
            .check_step(h)
            .map_err(|e| Refusal(format!("fmi2DoStep: communicationStepSize: {e}")))?;
        // What the master could read now must be true before time moves on.
        self.current_outputs(Machine::StepComplete)?;
        self.system.do_step(h);
        self.outputs = None;
        Ok(fmi2OK)
    }

    /// The learned map's fallbacks to RTZRC and back, as the controller
    /// queued them during the step (category `logEvents`).
    fn drain_events(&mut self, host: &mut Host) {
        let t = self.system.time();
        let lost = self.system.take_controller_events(|event| {
            if host.logs(Category::Events) {
                let status = if event.status.is_fallback() {
                    fmi2Warning
                } else {
                    fmi2OK
                };
                let text = format!("rtzrc-learned-map, step to t = {} s: {event}", shown(t));
                host.log(status, Category::Events, &text);
            }
        });
        if lost > 0 && host.logs(Category::Events) {
            let text = format!(
                "rtzrc-learned-map: {lost} earlier events were overwritten before this step ended"
            );
            host.log(fmi2Warning, Category::Events, &text);
        }
    }

    fn time(&self) -> f64 {
        self.system.time()
    }

    fn snapshot(&self, machine: Machine) -> Snapshot {
        Snapshot {
            machine,
            params: self.params,
            input: self.input,
            start_time: self.start_time,
            stop_time: self.stop_time,
            system: self.system.clone(),
            dirty: self.dirty,
            parameter_file: self.parameter_file.to_string_lossy().into_owned(),
            explicit: self.explicit.clone(),
        }
    }

    fn restore(&mut self, s: &Snapshot) -> Machine {
        self.params = s.params;
        self.input = s.input;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.system = s.system.clone();
        self.dirty = s.dirty;
        self.parameter_file = CString::new(s.parameter_file.replace('\0', "")).unwrap_or_default();
        self.explicit = s.explicit.clone();
        self.outputs = None;
        s.machine
    }

    fn check(snapshot: &Snapshot) -> Result<(), String> {
        snapshot.check()
    }
}

/// Why the outputs `o` cannot be answered with fmi2OK: an output outside its
/// declared range, and what most likely made it so.
fn unanswerable(o: &Outputs) -> Option<String> {
    let (name, value, (min, max)) = output_out_of_range(o)?;
    // The input's speed first: a jump makes the forces leave their ranges too.
    let cause = if o.pedal_velocity.is_nan() || o.pedal_velocity.abs() > MAX_PEDAL_SPEED {
        format!(
            "the input moved at {} m/s since its previous sample, faster than the {} m/s a \
             pedal moves (pedal_velocity's range); use a longer step or a smoother input",
            shown(o.pedal_velocity),
            shown(MAX_PEDAL_SPEED)
        )
    } else {
        "the parameters and the input drive it there; check the parameters the output depends on"
            .to_string()
    };
    Some(format!(
        "output `{name}` = {} is outside its declared range [{}, {}] at t = {} s: {cause}",
        shown(value),
        shown(min),
        shown(max),
        shown(o.time),
    ))
}

/// A pedal state as `fmi2SerializeFMUstate` writes it (`component.rs`'s framing).
pub fn serialize(s: &Snapshot) -> Vec<u8> {
    component::serialize::<Pedal>(s)
}

pub fn deserialize(bytes: &[u8]) -> Result<Snapshot, String> {
    component::deserialize::<Pedal>(bytes)
}

impl Snapshot {
    /// The checks every other way into the instance makes, and that it is a
    /// state the instance reaches: every number finite, parameters in their
    /// ranges, a consistent system, consistent times, an input on the
    /// stroke, and outputs in their declared ranges (but in the error state,
    /// which a refused read leaves them outside of).
    fn check(&self) -> Result<(), String> {
        if let Some(field) = non_finite_field(self) {
            return Err(format!("`{field}` is not a finite number"));
        }
        self.params.validate().map_err(|e| e.to_string())?;
        if self.explicit.len() != registry::registry().len() {
            return Err("the explicitly-set flags do not match the parameters".into());
        }
        // The system's parameters are the instance's but before the run
        // (`dirty`), when they are rebuilt from the instance's.
        if self.dirty {
            self.system.check_state()?;
        } else if self.system.params() == &self.params {
            self.system.check_state_given_valid_params()?;
        } else {
            return Err("the system's parameters are not the instance's".into());
        }
        let stroke = self.params.plant.kinematics.max_displacement;
        if !(0.0..=stroke).contains(&self.input) {
            return Err(format!("input {} m is off the stroke", shown(self.input)));
        }
        self.check_times()?;
        if self.machine != Machine::Error
            && let Some(why) = unanswerable(&self.system.last_outputs())
        {
            return Err(why);
        }
        Ok(())
    }

    fn check_times(&self) -> Result<(), String> {
        let time_ok = |t: f64| t.abs() <= MAX_TIME;
        let stop_ok = self.stop_time.is_none_or(|stop| {
            time_ok(stop)
                && stop >= self.start_time
                && (self.dirty || self.system.time() <= stop + component::resolution_at(stop))
        });
        let start_ok = self.dirty || self.system.start_time() == self.start_time;
        if time_ok(self.start_time) && stop_ok && start_ok {
            Ok(())
        } else {
            Err("its start, stop and present times are inconsistent".into())
        }
    }
}
