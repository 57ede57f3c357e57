//! The rigs a record can come from, each a [`ModelUnderTest`] in its own
//! file, and the one place a rig is looked up by name (`--rig`).
//!
//! A new rig is one file here that defines `pub const RIG: RigEntry` and
//! implements [`ModelUnderTest`], plus its module name in the list below.

use std::path::Path;

use super::data::Measurement;
use super::error::{MeasurementError, Result};
use super::model::ModelUnderTest;

/// The options a rig's model is built from, as the command line gives them
/// (each rig refuses the ones of other rigs).
#[derive(Clone, Copy, Debug, Default)]
pub struct RigOptions<'a> {
    /// A parameter file to start from (`--params`).
    pub params: Option<&'a Path>,
    /// Pedal: the controller mode the rig ran (`--controller`).
    pub controller: Option<&'a str>,
    /// Damper: the command's unit (`--command-unit`).
    pub command_unit: Option<&'a str>,
}

/// Makes a rig's model from the options; `record`, once read, may complete
/// it from its metadata.
pub type Build = fn(&RigOptions, Option<&Measurement>) -> Result<Box<dyn ModelUnderTest>>;

/// A rig of this build: its name, and how the model options make its model.
pub struct RigEntry {
    /// `--rig NAME`.
    pub name: &'static str,
    /// One line for listings.
    pub description: &'static str,
    pub build: Build,
}

/// Declares each rig's module and lists it, in one line per rig.
macro_rules! rigs {
    ($($module:ident),+ $(,)?) => {
        $(pub mod $module;)+

        /// Every rig of this build, the default first.
        pub const RIGS: &[&RigEntry] = &[$(&$module::RIG),+];
    };
}

rigs! {
    pedal,
    damper,
}

/// The rig called `name`.
pub fn by_name(name: &str) -> Result<&'static RigEntry> {
    RIGS.iter()
        .copied()
        .find(|r| r.name == name.trim())
        .ok_or_else(|| MeasurementError::UnknownRig {
            name: name.to_string(),
            known: names().join(", "),
        })
}

/// The rigs' names, for `--rig`'s possible values.
pub fn names() -> Vec<&'static str> {
    RIGS.iter().map(|r| r.name).collect()
}
