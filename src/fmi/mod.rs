//! The FMI 2.0 Co-Simulation FMU `MRBrakePedal` around [`crate::system::PedalSystem`].
//!
//! - `variables.rs`: the variables, derived from the parameter registry and
//!   the system's outputs, with their getters and setters;
//! - `xml.rs`: `modelDescription.xml` and the documentation page from them;
//! - `states.rs`: which FMI function is allowed in which state, as one table;
//! - `instance.rs`: the argument checks of one instance;
//! - `api.rs`: the exported `fmi2*` C functions (registry of live instances,
//!   null checks, `catch_unwind`) and the packaging hooks `build.rs` calls.
//!
//! Refused calls answer `fmi2Error`, log the reason through the master's
//! logger and put the instance into the error state, from which
//! `fmi2Reset`, `fmi2SetFMUstate` or `fmi2DeSerializeFMUstate` recover.

pub mod api;
pub mod instance;
pub mod states;
pub mod types;
pub mod variables;
pub mod xml;

use std::sync::LazyLock;

pub use variables::{Var, table, value_reference};

static GENERATED: LazyLock<(String, String)> =
    LazyLock::new(|| xml::model_description(env!("CARGO_PKG_VERSION")));

/// `modelDescription.xml` as this build generates it.
pub fn model_description_xml() -> &'static str {
    &GENERATED.0
}

/// The GUID of this build's model description.
pub fn guid() -> &'static str {
    &GENERATED.1
}

/// `documentation/index.html` as this build generates it.
pub fn documentation_html() -> String {
    xml::documentation(env!("CARGO_PKG_VERSION"), guid())
}
