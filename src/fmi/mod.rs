//! The library's FMI 2.0 Co-Simulation FMUs, one binary for all three:
//! `MRBrakePedal` around [`crate::system::PedalSystem`], `MRBrakeBench`
//! around [`crate::vehicle::Vehicle`] and `MRBrakeDriver` around
//! [`crate::scenario`]; `fmi2Instantiate` picks the model by the GUID the
//! master passes, so the same shared library serves under each FMU's
//! `modelIdentifier`. `PedalOnBench.ssp` couples them.
//!
//! - `component.rs`: what a model provides ([`component::FmuModel`]) and the
//!   instance around any model (state machine, FMU states, serialization);
//! - `host.rs`: the master's side of an instance (name, logger, state);
//! - `models/`: the three models, `pedal.rs` (with its header),
//!   `bench.rs` and `driver.rs`;
//! - `variables.rs`: the FMI variable types, and the pedal's variables,
//!   derived from the parameter registry and the system's outputs;
//! - `table_model.rs`: what models whose variables are a short table (the
//!   bench and the driver) have in common;
//! - `xml.rs`: `modelDescription.xml` and the documentation pages;
//!   `ssp.rs`: the SSP's `SystemStructure.ssd`;
//! - `states.rs`: which FMI function is allowed in which state, as one table;
//! - `api.rs`: the exported `fmi2*` C functions (null checks,
//!   `catch_unwind`) and the packaging hook `build.rs` calls; `boundary.rs`
//!   the registry of live instances and the master's arrays;
//!   `trace.rs` how `logCalls` shows a call's arguments.
//!
//! Refused calls answer `fmi2Error`, log the reason through the master's
//! logger and put the instance into the error state, from which
//! `fmi2Reset`, `fmi2SetFMUstate` or `fmi2DeSerializeFMUstate` recover; a
//! refused `fmi2Set*` changed nothing and leaves the instance as it was.
//! A model that has ended (the bench at standstill) answers the next
//! `fmi2DoStep` with `fmi2Discard` and `fmi2Terminated` true.

pub mod api;
mod boundary;
pub mod component;
pub mod finite;
pub mod host;
pub mod models;
pub mod ssp;
pub mod states;
pub mod table_model;
pub mod trace;
pub mod types;
pub mod variables;
pub mod xml;

use std::sync::LazyLock;

pub use variables::{Var, table, value_reference};

use component::{Component, Instance};
use host::Host;
use models::{bench, driver, pedal};
use table_model::Tabled;

static GENERATED: LazyLock<(String, String)> =
    LazyLock::new(|| pedal::model_description(env!("CARGO_PKG_VERSION")));

/// `modelDescription.xml` of the pedal as this build generates it.
pub fn model_description_xml() -> &'static str {
    &GENERATED.0
}

/// The GUID of this build's pedal model description.
pub fn guid() -> &'static str {
    &GENERATED.1
}

/// The pedal's `documentation/index.html` as this build generates it.
pub fn documentation_html() -> String {
    xml::documentation(env!("CARGO_PKG_VERSION"), guid())
}

/// One FMU this binary serves.
pub struct Model {
    pub identifier: &'static str,
    pub model_description: fn() -> &'static str,
    pub guid: fn() -> &'static str,
    pub documentation: fn() -> String,
    /// A new instance; the resources location is a `file:` URI.
    pub instantiate: fn(Host, Option<&str>) -> Box<dyn Component>,
}

pub static MODELS: [Model; 3] = [
    Model {
        identifier: pedal::MODEL_NAME,
        model_description: model_description_xml,
        guid,
        documentation: documentation_html,
        instantiate: |host, resources| Box::new(Instance::new(host, pedal::Pedal::new(resources))),
    },
    Model {
        identifier: bench::HEADER.name,
        model_description: bench::model_description_xml,
        guid: bench::guid,
        documentation: bench::documentation_html,
        instantiate: |host, _| Box::new(Instance::new(host, Tabled::<bench::Bench>::default())),
    },
    Model {
        identifier: driver::HEADER.name,
        model_description: driver::model_description_xml,
        guid: driver::guid,
        documentation: driver::documentation_html,
        instantiate: |host, _| Box::new(Instance::new(host, Tabled::<driver::Driver>::default())),
    },
];

/// The model whose model description has this GUID.
pub fn model_by_guid(guid: &[u8]) -> Option<&'static Model> {
    MODELS.iter().find(|m| (m.guid)().as_bytes() == guid)
}

/// The model with this `modelIdentifier`.
pub fn model_named(identifier: &str) -> Option<&'static Model> {
    MODELS.iter().find(|m| m.identifier == identifier)
}
