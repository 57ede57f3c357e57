//! `SystemStructure.ssd` of `PedalOnBench.ssp` (SSP 1.0): the driver's
//! displacement into the pedal, the pedal's brake demand into the bench,
//! as `mrpedal paper` couples them natively (`crate::sim::run`), with
//! parameter values that make it the emergency braking run I of Fig. 16.
//! Connector names, types and units come from the three variable tables.

use std::fmt::Write;

use super::models::{bench, driver};
use super::table_model::{Kind, TableVar};
use super::xml::escape;
use crate::scenario::BRAKING_INITIAL_SPEED;

pub const SYSTEM_NAME: &str = "PedalOnBench";
/// The shipped run: the paper's emergency braking, run I (seed 1), 8 s.
const STOP_TIME: f64 = 8.0;
const EMERGENCY_RUN_I_SEED: i32 = 1;
/// The name of every component's parameter set: Ecos merges sets of one
/// name into one system-wide set, applied by `init(parameter_set=...)`;
/// libcosim applies them at load.
pub const PARAMETER_SET: &str = "emergency-I";

/// A connector of an SSD component: name, kind, SSC type element.
struct Connector {
    name: &'static str,
    kind: &'static str,
    ssc: String,
}

fn ssc_type(kind: &Kind) -> String {
    match kind {
        Kind::Real { unit, .. } => format!("<ssc:Real unit=\"{unit}\"/>"),
        Kind::Integer { .. } => "<ssc:Integer/>".into(),
        Kind::Boolean { .. } => "<ssc:Boolean/>".into(),
    }
}

fn connectors_of(vars: &[TableVar]) -> Vec<Connector> {
    use super::variables::Causality;
    vars.iter()
        .map(|v| Connector {
            name: v.name,
            kind: match v.causality {
                Causality::Input => "input",
                Causality::Output => "output",
                Causality::Parameter => "parameter",
            },
            ssc: ssc_type(&v.kind),
        })
        .collect()
}

/// The pedal's connectors the system uses: its input and the demand it emits.
fn pedal_connectors() -> Vec<Connector> {
    vec![
        Connector {
            name: super::variables::INPUT_NAME,
            kind: "input",
            ssc: "<ssc:Real unit=\"m\"/>".into(),
        },
        Connector {
            name: "brake_demand",
            kind: "output",
            ssc: "<ssc:Real unit=\"1\"/>".into(),
        },
        Connector {
            name: "controller_mode",
            kind: "parameter",
            ssc: "<ssc:Integer/>".into(),
        },
    ]
}

/// One `ssd:Component` with its connectors and inline parameter values.
fn component(
    x: &mut String,
    name: &str,
    fmu: &str,
    connectors: &[Connector],
    values: &[(&str, String)],
) {
    let _ = writeln!(
        x,
        "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{fmu}.fmu\">\n        <ssd:Connectors>"
    );
    for c in connectors {
        let _ = writeln!(
            x,
            "          <ssd:Connector name=\"{}\" kind=\"{}\">{}</ssd:Connector>",
            c.name, c.kind, c.ssc
        );
    }
    x.push_str("        </ssd:Connectors>\n");
    if !values.is_empty() {
        let _ = writeln!(
            x,
            "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n              <ssv:ParameterSet version=\"1.0\" name=\"{PARAMETER_SET}\">\n                <ssv:Parameters>"
        );
        for (parameter, value) in values {
            let _ = writeln!(
                x,
                "                  <ssv:Parameter name=\"{parameter}\">{value}</ssv:Parameter>"
            );
        }
        x.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
    }
    x.push_str("      </ssd:Component>\n");
}

/// The complete `SystemStructure.ssd`.
pub fn system_structure() -> String {
    let version = env!("CARGO_PKG_VERSION");
    let mut x = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssd:SystemStructureDescription\n  xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\"\n  xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\"\n  xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\"\n  version=\"1.0\"\n  name=\"{SYSTEM_NAME}\"\n  generationTool=\"mrpedal {version} (build.rs from src/fmi/ssp.rs)\">\n  <ssd:System name=\"{SYSTEM_NAME}\" description=\"{}\">\n    <ssd:Elements>\n",
        escape(
            "the paper's brake-by-wire chain: driver's foot -> MR-damper pedal simulator -> MR brake on the flywheel bench of Table 1; as shipped the emergency braking run I of Fig. 16 from 24 m/s"
        )
    );
    component(
        &mut x,
        "driver",
        driver::HEADER.name,
        &connectors_of(&driver::VARIABLES[..]),
        &[
            (
                "scenario",
                format!("<ssv:Integer value=\"{}\"/>", driver::EMERGENCY),
            ),
            (
                "seed",
                format!("<ssv:Integer value=\"{EMERGENCY_RUN_I_SEED}\"/>"),
            ),
        ],
    );
    component(
        &mut x,
        "pedal",
        super::models::pedal::MODEL_NAME,
        &pedal_connectors(),
        &[],
    );
    component(
        &mut x,
        "bench",
        bench::HEADER.name,
        &connectors_of(&bench::VARIABLES[..]),
        &[
            ("vehicle", "<ssv:Integer value=\"1\"/>".into()),
            (
                "initial_speed",
                format!("<ssv:Real value=\"{BRAKING_INITIAL_SPEED}\" unit=\"m/s\"/>"),
            ),
        ],
    );
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (from, from_connector, to, to_connector) in [
        (
            "driver",
            "pedal_displacement",
            "pedal",
            super::variables::INPUT_NAME,
        ),
        ("pedal", "brake_demand", "bench", "brake_demand"),
    ] {
        let _ = writeln!(
            x,
            "      <ssd:Connection startElement=\"{from}\" startConnector=\"{from_connector}\" endElement=\"{to}\" endConnector=\"{to_connector}\"/>"
        );
    }
    x.push_str("    </ssd:Connections>\n  </ssd:System>\n  <ssd:Units>\n");
    for unit in super::variables::units_named(&["m", "1", "m/s", "N.m", "rad/s"]) {
        let base = unit.base_unit_attributes();
        let _ = writeln!(
            x,
            "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{base}/></ssc:Unit>",
            escape(unit.name)
        );
    }
    let _ = writeln!(
        x,
        "  </ssd:Units>\n  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"{STOP_TIME}\"/>\n</ssd:SystemStructureDescription>"
    );
    x
}
