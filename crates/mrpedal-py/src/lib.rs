//! `mrpedal._native`: the Python side of the batch engine (`mrpedal::batch`)
//! and of a native run. The package `python/mrpedal` wraps it (NumPy arrays,
//! `Case`, Dask, the FMU route); this file only converts between Python
//! objects and the core's types, so a case means the same here, in
//! `mrpedal sweep` and in the FMU.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use mrpedal::batch::{self, Case};
use mrpedal::controller::{Bpcc, ControllerMode};
use mrpedal::effects::Effect;
use mrpedal::measurement::data::{self, Measurement};
use mrpedal::params::registry::{self, ParamValue};
use mrpedal::sim::{self, Figures};
use mrpedal::vehicle::VehicleKind;

/// The keys a case dict may have.
const KEYS: [&str; 7] = [
    "scenario",
    "controller",
    "params",
    "effects",
    "step",
    "seed",
    "vehicle",
];

fn value_error(reason: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(reason.to_string())
}

/// A case from its dict, every name checked as the command line checks it.
fn case_from(dict: &Bound<'_, PyDict>) -> Result<Case, String> {
    let get = |key: &str| dict.get_item(key).ok().flatten().filter(|v| !v.is_none());
    let text = |key: &str| -> Result<Option<String>, String> {
        get(key)
            .map(|v| {
                v.extract::<String>()
                    .map_err(|_| format!("`{key}` must be a string"))
            })
            .transpose()
    };
    for key in dict.keys() {
        let key: String = key
            .extract()
            .map_err(|_| "case keys are strings".to_string())?;
        if !KEYS.contains(&key.as_str()) {
            return Err(format!(
                "unknown key `{key}`; a case has {}",
                KEYS.join(", ")
            ));
        }
    }
    let scenario = text("scenario")?.ok_or("a case needs a `scenario`")?;
    let mut case = Case::new(&scenario);
    if let Some(name) = text("controller")? {
        case.controller = ControllerMode::parse(&name)?;
    }
    if let Some(name) = text("vehicle")? {
        case.vehicle = VehicleKind::parse(&name)?;
    }
    if let Some(effects) = get("effects") {
        let names: Vec<String> = effects
            .extract()
            .map_err(|_| "`effects` must be a list of effect names".to_string())?;
        case.effects = Some(Effect::parse_list(&names.join(","))?);
    }
    if let Some(step) = get("step") {
        case.step = step
            .extract()
            .map_err(|_| "`step` must be a number".to_string())?;
    }
    if let Some(seed) = get("seed") {
        case.seed = seed
            .extract()
            .map_err(|_| "`seed` must be a non-negative integer".to_string())?;
    }
    if let Some(params) = get("params") {
        let params = params
            .cast::<PyDict>()
            .map_err(|_| "`params` must be a dict of parameter names to values".to_string())?;
        for (name, value) in params.iter() {
            let name: String = name.extract().map_err(|_| "parameter names are strings")?;
            case.params.push(param(&name, &value)?);
        }
    }
    Ok(case)
}

/// A parameter's value from Python: a float, an int, a bool or a mode's name.
fn param(
    name: &str,
    value: &Bound<'_, PyAny>,
) -> Result<(&'static registry::Param, ParamValue), String> {
    // bool first: Python's True is an int too.
    if let Ok(on) = value.extract::<bool>() {
        return batch::param_from_json(name, &serde_json::Value::from(on));
    }
    if let Ok(n) = value.extract::<u64>() {
        let param = registry::lookup(name)?;
        return match param.kind {
            registry::Kind::Seed { .. } => Ok((param, ParamValue::Seed(n))),
            _ => batch::param_from_number(name, n as f64),
        };
    }
    if let Ok(x) = value.extract::<f64>() {
        return batch::param_from_number(name, x);
    }
    if let Ok(word) = value.extract::<String>() {
        return batch::param_from_json(name, &serde_json::Value::from(word));
    }
    let shown = value.repr().map(|r| r.to_string()).unwrap_or_default();
    batch::param_from_json(name, &serde_json::Value::from(shown))
}

/// The cases of a list of dicts, prepared; the error names the case.
fn runs_from(cases: &Bound<'_, PyList>) -> PyResult<Vec<batch::Run>> {
    let mut out = Vec::with_capacity(cases.len());
    for (index, item) in cases.iter().enumerate() {
        let run = (item.cast::<PyDict>())
            .map_err(|_| "a case is a dict (or an mrpedal.Case)".to_string())
            .and_then(|dict| case_from(dict))
            .and_then(|case| case.prepare())
            .map_err(|reason| value_error(batch::CaseError { index, reason }))?;
        out.push(run);
    }
    Ok(out)
}

/// A row of figures as a dict (`braking_time` None without a vehicle).
fn figures_dict<'py>(py: Python<'py>, figures: &Figures) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (name, value) in Figures::NAMES.iter().zip(figures.values()) {
        dict.set_item(name, value)?;
    }
    Ok(dict)
}

/// Checks a case dict; raises ValueError with the command line's message.
#[pyfunction]
fn check(case: &Bound<'_, PyDict>) -> PyResult<()> {
    case_from(case)
        .and_then(|c| c.prepare())
        .map(|_| ())
        .map_err(value_error)
}

/// The figures of every case, in input order, on `workers` threads (None:
/// one per core), with the GIL released while they run.
#[pyfunction]
#[pyo3(signature = (cases, workers=None))]
fn evaluate<'py>(
    py: Python<'py>,
    cases: &Bound<'py, PyList>,
    workers: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let runs = runs_from(cases)?;
    let rows = py.detach(|| batch::evaluate_all(&runs, workers));
    let list = PyList::empty(py);
    for figures in &rows {
        list.append(figures_dict(py, figures)?)?;
    }
    Ok(list)
}

/// One run recorded: `(columns, figures)`, each column the little-endian
/// f64 bytes of the samples, under the names `mrpedal simulate` writes.
#[pyfunction]
fn simulate<'py>(
    py: Python<'py>,
    case: &Bound<'py, PyDict>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let run = case_from(case)
        .and_then(|c| c.prepare())
        .map_err(value_error)?;
    let recording = py
        .detach(|| sim::run(&run.scenario, &run.options))
        .map_err(value_error)?;
    let columns = PyDict::new(py);
    let put = |name: &str, values: &mut dyn Iterator<Item = f64>| -> PyResult<()> {
        let bytes: Vec<u8> = values.flat_map(f64::to_le_bytes).collect();
        columns.set_item(name, PyBytes::new(py, &bytes))
    };
    // The CSV's columns, from the one place that defines them.
    let record = Measurement::from_recording(&recording);
    put("time", &mut record.time.iter().copied())?;
    for name in data::recording_order() {
        if let Some(values) = record.channels.get(name) {
            put(name, &mut values.iter().copied())?;
        }
    }
    // What the force is scored against: the run's BPCC at each sample.
    let bpcc = Bpcc::new(run.options.params.controller.bpcc);
    put(
        "bpcc_force",
        &mut (recording.samples.iter()).map(|s| bpcc.force(s.outputs.pedal_displacement)),
    )?;
    put(
        "control_update",
        &mut (recording.samples.iter()).map(|s| f64::from(u8::from(s.control_update))),
    )?;
    let figures = figures_dict(py, &recording.figures(&run.options.params))?;
    Ok((columns, figures))
}

/// Every parameter: name, unit, default, range (None for a switch, a mode
/// or the seed), tunable, description; in the FMU's order.
#[pyfunction]
fn parameters(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for p in registry::registry() {
        let entry = PyDict::new(py);
        entry.set_item("name", &p.name)?;
        entry.set_item("unit", p.unit())?;
        entry.set_item("default", value_object(py, p.default_value())?)?;
        entry.set_item("range", p.range())?;
        entry.set_item("tunable", p.tunable)?;
        entry.set_item("description", &p.description)?;
        list.append(entry)?;
    }
    Ok(list)
}

fn value_object(py: Python<'_>, value: ParamValue) -> PyResult<Bound<'_, PyAny>> {
    Ok(match value {
        ParamValue::Real(x) => x.into_pyobject(py)?.into_any(),
        ParamValue::Switch(on) => on.into_pyobject(py)?.to_owned().into_any(),
        ParamValue::Mode(mode) => mode.name().into_pyobject(py)?.into_any(),
        ParamValue::Seed(seed) => seed.into_pyobject(py)?.into_any(),
    })
}

/// The paper's robustness cases: `[(name, {parameter: value})]`, each the
/// parameters its change of the truth moves from the defaults.
#[pyfunction]
fn robustness_cases(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for (name, params) in mrpedal::experiments::robustness_params() {
        let dict = PyDict::new(py);
        for (param, value) in params {
            dict.set_item(param, value_object(py, value)?)?;
        }
        list.append((name, dict))?;
    }
    Ok(list)
}

/// The PID gains of the paper's grid search (`mrpedal paper`): `(kp, ki, kd)`.
#[pyfunction]
fn tuned_pid(py: Python<'_>) -> (f64, f64, f64) {
    let pid = py.detach(|| mrpedal::experiments::tuned_pid(&Default::default()));
    (pid.kp, pid.ki, pid.kd)
}

/// The scenario, controller, effect and vehicle names, for help and checks.
#[pyfunction]
fn catalogues() -> (
    Vec<&'static str>,
    Vec<&'static str>,
    Vec<&'static str>,
    Vec<&'static str>,
) {
    (
        mrpedal::scenario::names(),
        ControllerMode::ALL.map(|m| m.name()).to_vec(),
        Effect::ALL.map(|e| e.name()).to_vec(),
        VehicleKind::CODES.map(|(_, name, _)| name).to_vec(),
    )
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(parameters, m)?)?;
    m.add_function(wrap_pyfunction!(robustness_cases, m)?)?;
    m.add_function(wrap_pyfunction!(tuned_pid, m)?)?;
    m.add_function(wrap_pyfunction!(catalogues, m)?)?;
    m.add("FIGURES", Figures::NAMES.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
