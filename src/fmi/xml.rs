//! `modelDescription.xml` and `documentation/index.html` of every FMU of
//! this library, written from a model's variables as [`Declared`] rows (the
//! pedal's from its variable table, the bench's and the driver's from
//! theirs). The GUID is a hash of the rest of the document, so any change to
//! the variables changes it, and the library knows the GUID of the XML it
//! was built with. `build.rs` packs exactly these texts, read from the
//! freshly built library.

use std::fmt::Write;

use super::variables::{
    Causality, OutputValue, Type, UNITS, UnitDef, Var, Variability, table, unit_named,
};
use crate::controller::ControllerMode;
use crate::params::SystemParams;
use crate::params::registry::{self, Kind};

/// Log categories the FMU declares (and `fmi2SetDebugLogging` accepts).
pub const LOG_CATEGORIES: [(&str, &str); 6] = [
    ("logStatusWarning", "calls answered fmi2Warning"),
    ("logStatusDiscard", "calls answered fmi2Discard"),
    (
        "logStatusError",
        "calls answered fmi2Error: bad arguments, wrong call sequence",
    ),
    ("logStatusFatal", "calls answered fmi2Fatal"),
    (
        "logCalls",
        "every FMI function call with its arguments (verbose)",
    ),
    (
        "logEvents",
        "what the model did on its own: an input clamped to its range (the call answers fmi2OK), rtzrc-learned-map falling back to RTZRC on an absent or implausible force reading, and back",
    ),
];

/// Where the FMU carries the physics reference the descriptions cite.
pub const PHYSICS_REFERENCE: &str = "documentation/model.md";

/// A text of the repository as the FMU shows it: `docs/model.md` is the
/// FMU's own copy (build.rs packs it), which an FMU user has and a
/// repository path is not.
pub fn in_fmu(text: &str) -> String {
    text.replace("docs/model.md", PHYSICS_REFERENCE)
}

/// 64-bit FNV-1a.
pub fn fnv1a64(seed: u64, bytes: &[u8]) -> u64 {
    let mut h = seed;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const GUID_PLACEHOLDER: &str = "@GUID@";

/// The GUID of a model description written with `GUID_PLACEHOLDER`.
fn guid_of(document: &str) -> String {
    let a = fnv1a64(0xcbf2_9ce4_8422_2325, document.as_bytes());
    let b = fnv1a64(0x6c62_272e_07bb_0142, document.as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

pub fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Parameter => "parameter",
    }
}

pub fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// Start value as the XML writes it; `None` for outputs (FMI 2.0 forbids
/// a start value with initial = calculated).
fn start(v: &Var) -> Option<String> {
    match v {
        Var::Input => Some("0".into()),
        Var::Output(_) => None,
        Var::ParameterFile => Some(String::new()),
        Var::Param(p) => Some(match p.kind {
            Kind::Real { default, .. } => format!("{default}"),
            Kind::Switch { default } => default.to_string(),
            Kind::Mode { default } => default.code().to_string(),
            Kind::Seed { default, .. } => default.to_string(),
        }),
    }
}

/// The type element of one variable, e.g. `<Real unit="m" .../>`.
fn type_element(v: &Var) -> String {
    let start_attr = start(v)
        .map(|s| format!(" start=\"{}\"", escape(&s)))
        .unwrap_or_default();
    match v.fmi_type() {
        Type::Real => {
            let (min, max) = v.real_range().expect("Real variables have a range");
            real_element(unit_of(v), display_unit(v), &start_attr, min, max)
        }
        Type::Integer => {
            let (min, max) = v.integer_range().expect("Integer variables have a range");
            format!("<Integer{start_attr} min=\"{min}\" max=\"{max}\"/>")
        }
        Type::Boolean => format!("<Boolean{start_attr}/>"),
        Type::String => format!("<String{start_attr}/>"),
    }
}

/// A Real variable's type element: its unit's `SimpleType`, the unit, the
/// display unit, the start attribute (if any) and the range.
pub fn real_element(
    unit: &str,
    display: Option<&str>,
    start_attr: &str,
    min: f64,
    max: f64,
) -> String {
    let quantity = unit_named(unit).map_or("", |u| u.quantity);
    let display = display
        .map(|d| format!(" displayUnit=\"{d}\""))
        .unwrap_or_default();
    format!(
        "<Real declaredType=\"{quantity}\" unit=\"{unit}\"{display}{start_attr} min=\"{min}\" max=\"{max}\"/>"
    )
}

/// The unit of a Real variable of the pedal ("" for other types).
fn unit_of(v: &Var) -> &'static str {
    match v {
        Var::Param(p) => p.unit(),
        Var::Output(o) => match o.value {
            OutputValue::Real { unit, .. } => unit,
            OutputValue::Boolean(_) => "",
        },
        Var::Input => "m",
        Var::ParameterFile => "",
    }
}

/// The display unit of a Real variable of the pedal (None for other types).
fn display_unit(v: &Var) -> Option<&'static str> {
    match v {
        Var::Param(p) => match p.kind {
            Kind::Real { display_unit, .. } => display_unit,
            _ => None,
        },
        Var::Output(o) => match o.value {
            OutputValue::Real { unit, .. } => registry::display_unit(unit),
            OutputValue::Boolean(_) => None,
        },
        Var::Input => Some("mm"),
        Var::ParameterFile => None,
    }
}

/// What the model description says of a model besides its variables.
pub struct Header {
    pub name: &'static str,
    /// A few words for the documentation page's title.
    pub title: &'static str,
    pub description: &'static str,
    /// Where the variables are declared (for `generationTool`).
    pub source: &'static str,
    /// `(startTime, stopTime, stepSize)`.
    pub default_experiment: (f64, f64, f64),
}

/// One variable as the model description and the documentation page show it.
pub struct Declared {
    pub name: String,
    pub description: String,
    pub causality: Causality,
    pub variability: Variability,
    pub fmi_type: Type,
    /// The type element, e.g. `<Real unit="m" .../>`.
    pub type_element: String,
    /// Depends on the inputs at the same instant (outputs only).
    pub feedthrough: bool,
    /// For the documentation page and the unit definitions: unit, display
    /// unit, start and range as shown.
    pub unit: String,
    pub display_unit: Option<&'static str>,
    pub shown_start: String,
    pub shown_range: String,
}

/// The pedal's variables as declared rows.
pub fn pedal_declared() -> Vec<Declared> {
    let defaults = SystemParams::default();
    table()
        .iter()
        .map(|v| {
            let shown_start = match v {
                Var::Output(_) => "(calculated)".to_string(),
                Var::Param(p) if matches!(p.kind, Kind::Mode { .. }) => {
                    let mode = defaults.controller.mode;
                    format!("{} ({})", mode.code(), mode.name())
                }
                Var::ParameterFile => "\"\"".into(),
                _ => start(v).unwrap_or_default(),
            };
            let shown_range = match v.fmi_type() {
                Type::Real => v
                    .real_range()
                    .map(|(lo, hi)| format!("{lo} … {hi}"))
                    .unwrap_or_default(),
                Type::Integer => v
                    .integer_range()
                    .map(|(lo, hi)| format!("{lo} … {hi}"))
                    .unwrap_or_default(),
                Type::Boolean | Type::String => String::new(),
            };
            Declared {
                name: v.name().to_string(),
                description: in_fmu(v.description()),
                causality: v.causality(),
                variability: v.variability(),
                fmi_type: v.fmi_type(),
                type_element: type_element(v),
                feedthrough: v.feedthrough(),
                unit: unit_of(v).to_string(),
                display_unit: display_unit(v),
                shown_start,
                shown_range,
            }
        })
        .collect()
}

/// The units the Real variables of `vars` have, in the order of [`UNITS`].
fn units_used(vars: &[Declared]) -> Vec<&'static UnitDef> {
    let used = |u: &UnitDef| {
        vars.iter()
            .any(|v| v.fmi_type == Type::Real && v.unit == u.name)
    };
    UNITS.iter().filter(|u| used(u)).collect()
}

/// A complete `modelDescription.xml` and its GUID.
pub fn write_model_description(h: &Header, version: &str, vars: &[Declared]) -> (String, String) {
    let mut x = String::new();
    header(&mut x, h, version);
    unit_and_type_definitions(&mut x, vars);
    log_categories(&mut x, h);
    x.push_str("  <ModelVariables>\n");
    for (k, v) in vars.iter().enumerate() {
        let _ = write!(
            x,
            "    <!-- index {} -->\n    <ScalarVariable\n      name=\"{}\"\n      valueReference=\"{k}\"\n      description=\"{}\"\n      causality=\"{}\"\n      variability=\"{}\">\n      {}\n    </ScalarVariable>\n",
            k + 1,
            escape(&v.name),
            escape(&v.description),
            causality_name(v.causality),
            variability_name(v.variability),
            v.type_element
        );
    }
    x.push_str("  </ModelVariables>\n");
    model_structure(&mut x, vars);
    x.push_str("</fmiModelDescription>\n");
    let guid = guid_of(&x);
    (x.replacen(GUID_PLACEHOLDER, &guid, 1), guid)
}

/// The time limits every model enforces, which FMI 2.0 has no attribute for
/// (`component.rs`: `MAX_TIME`, `TIME_RESOLUTION`).
pub const TIME_LIMITS: &str = "Times (startTime, stopTime, the FMU's time) lie within +-1e9 s; times closer than 1e-9 x max(1 s, |t|) are one instant: a step is at least that long, currentCommunicationPoint matches the FMU's time within it, and a step that ends within it past stopTime ends at stopTime";

/// The root element's attributes and the capabilities.
fn header(x: &mut String, h: &Header, version: &str) {
    let (name, source) = (h.name, h.source);
    let description = format!("{}. {TIME_LIMITS}.", h.description);
    let _ = write!(
        x,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription\n  fmiVersion=\"2.0\"\n  modelName=\"{name}\"\n  guid=\"{GUID_PLACEHOLDER}\"\n  description=\"{}\"\n  author=\"mrpedal developers\"\n  version=\"{version}\"\n  license=\"MIT\"\n  generationTool=\"mrpedal {version} (build.rs from {source})\"\n  variableNamingConvention=\"flat\"\n  numberOfEventIndicators=\"0\">\n",
        escape(&description)
    );
    let _ = write!(
        x,
        "  <CoSimulation\n    modelIdentifier=\"{name}\"\n    needsExecutionTool=\"false\"\n    canHandleVariableCommunicationStepSize=\"true\"\n    canInterpolateInputs=\"false\"\n    maxOutputDerivativeOrder=\"0\"\n    canRunAsynchronuously=\"false\"\n    canBeInstantiatedOnlyOncePerProcess=\"false\"\n    canNotUseMemoryManagementFunctions=\"true\"\n    canGetAndSetFMUstate=\"true\"\n    canSerializeFMUstate=\"true\"\n    providesDirectionalDerivative=\"false\"/>\n"
    );
}

/// The units the variables use, each with the display units some variable
/// shows it in, and one `SimpleType` per unit carrying its quantity.
fn unit_and_type_definitions(x: &mut String, vars: &[Declared]) {
    let units = units_used(vars);
    x.push_str("  <UnitDefinitions>\n");
    for u in &units {
        let base = u.base_unit_attributes();
        let _ = write!(
            x,
            "    <Unit name=\"{}\">\n      <BaseUnit{base}/>\n",
            escape(u.name)
        );
        let shown = |d: &str| {
            vars.iter()
                .any(|v| v.unit == u.name && v.display_unit == Some(d))
        };
        for (name, factor) in u.display.iter().filter(|(d, _)| shown(d)) {
            let _ = writeln!(
                x,
                "      <DisplayUnit name=\"{}\" factor=\"{factor}\"/>",
                escape(name)
            );
        }
        x.push_str("    </Unit>\n");
    }
    x.push_str("  </UnitDefinitions>\n  <TypeDefinitions>\n");
    for u in &units {
        let relative = if u.relative() {
            " relativeQuantity=\"true\""
        } else {
            ""
        };
        let _ = writeln!(
            x,
            "    <SimpleType name=\"{q}\">\n      <Real quantity=\"{q}\" unit=\"{}\"{relative}/>\n    </SimpleType>",
            escape(u.name),
            q = u.quantity
        );
    }
    x.push_str("  </TypeDefinitions>\n");
}

/// `LogCategories` and `DefaultExperiment`.
fn log_categories(x: &mut String, h: &Header) {
    x.push_str("  <LogCategories>\n");
    for (name, description) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            "    <Category name=\"{name}\" description=\"{}\"/>",
            escape(description)
        );
    }
    let (start, stop, step) = h.default_experiment;
    let _ = writeln!(
        x,
        "  </LogCategories>\n  <DefaultExperiment startTime=\"{start}\" stopTime=\"{stop}\" stepSize=\"{step}\"/>"
    );
}

/// `ModelStructure`: 1-based indices into `ModelVariables`.
fn model_structure(x: &mut String, vars: &[Declared]) {
    let indices = |keep: &dyn Fn(&Declared) -> bool| -> Vec<usize> {
        (0..vars.len())
            .filter(|&k| keep(&vars[k]))
            .map(|k| k + 1)
            .collect()
    };
    let list = |items: &[usize]| {
        items
            .iter()
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    let inputs = indices(&|v| v.causality == Causality::Input);
    let knowns = indices(&|v| v.causality != Causality::Output);
    let outputs = indices(&|v| v.causality == Causality::Output);
    x.push_str("  <ModelStructure>\n    <Outputs>\n");
    for &k in &outputs {
        if vars[k - 1].feedthrough && !inputs.is_empty() {
            let kinds = vec!["dependent"; inputs.len()].join(" ");
            let _ = writeln!(
                x,
                "      <Unknown index=\"{k}\" dependencies=\"{}\" dependenciesKind=\"{kinds}\"/>",
                list(&inputs)
            );
        } else {
            let _ = writeln!(x, "      <Unknown index=\"{k}\" dependencies=\"\"/>");
        }
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for &k in &outputs {
        let feedthrough = vars[k - 1].feedthrough;
        let deps: Vec<usize> = knowns
            .iter()
            .copied()
            .filter(|&i| feedthrough || vars[i - 1].causality != Causality::Input)
            .collect();
        let _ = writeln!(
            x,
            "      <Unknown index=\"{k}\" dependencies=\"{}\"/>",
            list(&deps)
        );
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n");
}

/// `documentation/index.html`: the template of `fmu/documentation/` with the
/// version, the GUID, the controller modes and the variable table filled in.
pub fn documentation(version: &str, guid: &str) -> String {
    let modes: String = ControllerMode::ALL
        .map(|m| {
            format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                m.code(),
                m.name(),
                escape(&in_fmu(m.description()))
            )
        })
        .concat();
    include_str!("../../fmu/documentation/index.html")
        .replace("@VERSION@", version)
        .replace("@GUID@", guid)
        .replace("@MODES@", &modes)
        .replace("@VARIABLES@", &variable_rows(&pedal_declared()))
}

/// The rows of a documentation page's variable table.
pub fn variable_rows(vars: &[Declared]) -> String {
    let mut rows = String::new();
    for (vr, v) in vars.iter().enumerate() {
        let _ = writeln!(
            rows,
            "<tr><td>{vr}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            v.name,
            causality_name(v.causality),
            variability_name(v.variability),
            v.fmi_type,
            v.unit,
            v.shown_start,
            v.shown_range,
            escape(&v.description)
        );
    }
    rows
}
