//! The FMI 2.0 Co-Simulation FMU `MRBrakePedal` around [`crate::system::PedalSystem`].
//!
//! - `variables.rs`: the table of variables, the single source of
//!   `modelDescription.xml` (written by `xml.rs`, packed by `build.rs`);
//! - `access.rs`: where each variable lives in `SystemParams`/`Outputs`;
//! - `instance.rs`: the state machine and argument checks of one instance;
//! - `api.rs`: the exported `fmi2*` C functions (registry of live instances,
//!   null checks, `catch_unwind`).
//!
//! Refused calls answer `fmi2Error`, log the reason through the master's
//! logger and put the instance into the error state, from which
//! `fmi2Reset`, `fmi2SetFMUstate` or `fmi2DeSerializeFMUstate` recover.

pub mod access;
pub mod api;
pub mod instance;
pub mod types;

use std::sync::OnceLock;

/// The variable table and the model-description writer (shared with `build.rs`).
#[allow(clippy::too_many_arguments)]
pub mod description {
    include!("variables.rs");
    include!("xml.rs");
}

pub use description::{Var, VarInfo};

/// The variables in value-reference order.
pub fn table() -> &'static [VarInfo] {
    static TABLE: OnceLock<Vec<VarInfo>> = OnceLock::new();
    TABLE.get_or_init(description::variables)
}

fn generated() -> &'static (String, String) {
    static XML: OnceLock<(String, String)> = OnceLock::new();
    XML.get_or_init(|| description::model_description(env!("CARGO_PKG_VERSION")))
}

/// `modelDescription.xml` as this build generates it.
pub fn model_description_xml() -> &'static str {
    &generated().0
}

/// The GUID of this build's model description.
pub fn guid() -> &'static str {
    &generated().1
}

/// Value reference of a variable by name.
pub fn value_reference(name: &str) -> Option<u32> {
    table()
        .iter()
        .position(|v| v.name == name)
        .map(|k| k as u32)
}
