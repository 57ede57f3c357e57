//! The options of the measurement commands, as the command line parses
//! them (clap) and the library takes them: the model, the validation, the
//! outputs. Each rig gets the part it is built from ([`RigOptions`]).

use std::path::{Path, PathBuf};

use super::data;
use super::error::Result;
use super::fit;
use super::model::ModelUnderTest;
use super::rigs::{self, RigOptions};
use super::screen;
use crate::catalogue::possible_values;
use crate::controller::ControllerMode;

/// Model options shared by compare, diagnose, fit and calibrate.
#[derive(clap::Args, Clone, Debug)]
pub struct ModelOptions {
    /// The rig the record comes from.
    #[arg(long, default_value = rigs::RIGS[0].name,
          value_parser = clap::builder::PossibleValuesParser::new(rigs::names()))]
    pub rig: String,
    /// Damper rig: unit of the command, `A` (coil current) or `V` (driver voltage); default A.
    #[arg(long, value_name = "A|V")]
    pub command_unit: Option<String>,
    /// Physical effects the model has switched on, comma-separated (`none`, `all`); default:
    /// the rig's start. Sensor faults (`sensor_*`) named here are switched on too.
    #[arg(long)]
    pub effects: Option<String>,
    /// Pedal rig: controller mode the rig ran.
    #[arg(long, value_parser = possible_values::<ControllerMode>())]
    pub controller: Option<String>,
    /// Drive the plant with the measured command instead of the model's controller.
    #[arg(long)]
    pub open_loop: bool,
    /// Start from this parameter file (JSON, as `fit --out` writes it for the rig).
    #[arg(long, value_name = "FILE.json")]
    pub params: Option<PathBuf>,
    /// Column mapping `CANONICAL=NAME_IN_FILE`, e.g. `pedal_force=F` (repeatable).
    #[arg(long = "column", value_name = "NAME=COL")]
    pub columns: Vec<String>,
    /// Unit of a column in the file, e.g. `pedal_displacement=cm` (repeatable).
    #[arg(long = "unit", value_name = "NAME=UNIT")]
    pub units: Vec<String>,
    /// Start with the force-sensor offset (`sensor_force_offset`) switched on.
    #[arg(long)]
    pub offset: bool,
    /// Maximum Levenberg–Marquardt iterations per fit.
    #[arg(long, default_value_t = fit::MAX_ITERATIONS)]
    pub max_iterations: usize,
    /// Where the controller's updates fall on the record's clock, s past each
    /// PWM period (default: estimated from the record, closed loop).
    #[arg(long, value_name = "SECONDS")]
    pub control_phase: Option<f64>,
    /// Which current the model's controller reads at its updates, closed loop:
    /// its own (noise-free) or the record's (the rig's controller read the
    /// logged sensor); default: whichever fits the record better.
    #[arg(long, value_enum, value_name = "own|record")]
    pub feedback: Option<Feedback>,
}

/// The current the model's controller reads.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feedback {
    Own,
    Record,
}

impl ModelOptions {
    /// The part of the options a rig's model is built from.
    pub fn rig_options(&self) -> RigOptions<'_> {
        RigOptions {
            params: self.params.as_deref(),
            controller: self.controller.as_deref(),
            command_unit: self.command_unit.as_deref(),
        }
    }

    /// What the options say of the controller's timing.
    pub fn timing(&self) -> screen::Timing {
        screen::Timing {
            control_phase: self.control_phase,
            feedback_from_record: self.feedback.map(|f| f == Feedback::Record),
        }
    }
}

impl Default for ModelOptions {
    fn default() -> Self {
        Self {
            rig: rigs::RIGS[0].name.to_string(),
            command_unit: None,
            effects: None,
            controller: None,
            open_loop: false,
            params: None,
            columns: Vec::new(),
            units: Vec::new(),
            offset: false,
            max_iterations: fit::MAX_ITERATIONS,
            control_phase: None,
            feedback: None,
        }
    }
}

/// Where calibrate checks its result: another record, or the end of this one.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ValidationOptions {
    /// Held-out record to check the calibrated model on (nothing is fitted to it).
    #[arg(long, value_name = "OTHER.csv")]
    pub validate: Option<PathBuf>,
    /// Hold out this final fraction of the record as validation data (instead of --validate).
    #[arg(long, value_name = "FRACTION")]
    pub holdout: Option<f64>,
}

/// What a command writes besides what it prints.
#[derive(Clone, Copy, Debug, Default)]
pub struct Outputs<'a> {
    /// `report.html` (self-contained), plots and an `index.md` into this directory.
    pub report: Option<&'a Path>,
    /// The calibrated parameter file (fit, calibrate).
    pub params: Option<&'a Path>,
    /// Replace existing outputs.
    pub force: bool,
}

impl Outputs<'_> {
    /// Refuses existing outputs without `force` before any work is done.
    pub fn guard(&self) -> Result<()> {
        if let Some(p) = self.params {
            data::guard_output(p, self.force)?;
        }
        if let Some(d) = self.report {
            data::guard_output(&d.join("index.md"), self.force)?;
            data::guard_output(&d.join("report.html"), self.force)?;
        }
        Ok(())
    }

    pub fn write_params(&self, model: &dyn ModelUnderTest, comment: String) -> Result<()> {
        match self.params {
            Some(path) => {
                data::write_output(path, &model.parameter_file(Some(comment))?, self.force)
            }
            None => Ok(()),
        }
    }
}
