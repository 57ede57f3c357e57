//! The model against measurements (issue 4): read a measured record, drive
//! the model with its inputs, see where the model fails, find which physical
//! effect is missing, switch it on, calibrate it, watch the error fall.
//!
//! The machinery is rig-agnostic: a rig implements
//! [`model::ModelUnderTest`] (the pedal simulator does in [`pedal`]).
//!
//! - [`data`]: measurement CSVs (`#` comments, `# key: value` metadata,
//!   column and unit mapping, located errors), writing them, `--force` guard.
//! - [`fit`]: Levenberg–Marquardt on the full simulation, finite-difference
//!   Jacobians (parallel columns, Broyden updates between), active-set bounds,
//!   uncertainties from the Jacobian inflated by the residual's correlation
//!   time, identifiability warnings, optional force-sensor offset.
//! - [`diagnose`]: compare (overall, per regime, worst windows), diagnose
//!   (joint refit per candidate, χ² significance, "the data cannot tell"),
//!   calibrate (the loop, with a second look each round and pairs when no
//!   single effect is significant).
//! - [`report`]: SVG plots and a Markdown page. [`synth`]: data with hidden effects.
//!
//! Adding a rig (issue 5, `--rig damper`): implement [`ModelUnderTest`] in
//! its own module (columns with a [`Quantity::Force`] column and a
//! [`Quantity::Current`]/[`Quantity::Command`] column, the effect catalogue,
//! `effect_parameters` with bounds and scales, `base_parameters` for the
//! always-fitted core such as a Bingham yield and viscous coefficient,
//! `simulate`, `drives` (a damper driven by its measured command has only
//! [`Drive::OpenLoop`]), `regimes` with its own families, e.g. velocity sign
//! and command level), then add a match arm in `cli::measure::build_model`.

pub mod data;
pub mod diagnose;
pub mod fit;
pub mod model;
pub mod pedal;
pub mod regimes;
pub mod report;
pub mod synth;

pub use data::{DataError, Measurement, ReadOptions};
pub use model::{
    ColumnDef, Drive, EffectInfo, ModelUnderTest, ParamHandle, Prediction, Quantity, RegimeFamily,
    Transform,
};
