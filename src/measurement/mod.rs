//! The model against measurements: read a measured record, drive the model
//! with its inputs, see where the model fails, find which physical effect is
//! missing, switch it on, calibrate it, watch the error fall.
//!
//! The machinery is rig-agnostic: a rig implements [`model::ModelUnderTest`]
//! in its own file under [`rigs`] (the pedal simulator, a bare damper).
//!
//! - [`workflow`]: the commands compare, diagnose, fit and calibrate as
//!   library functions, the same for every rig.
//! - [`data`]: measurement CSVs (`#` comments, `# key: value` metadata,
//!   column and unit mapping, located errors), writing them, `--force` guard.
//! - [`fit`]: Levenberg–Marquardt on the full simulation, finite-difference
//!   Jacobians (parallel columns, Broyden updates between), active-set bounds,
//!   uncertainties from the Jacobian inflated by the residual's correlation
//!   time, identifiability warnings, optional force-sensor offset.
//! - [`diagnose`]: compare (overall, per regime, worst windows), diagnose
//!   (joint refit per candidate, χ² significance, "the data cannot tell").
//! - [`calibrate`]: the loop, with a second look each round and pairs when
//!   no single effect is significant.
//! - [`report`]: one self-contained `report.html` (charts inline) and an
//!   `index.md`; [`provenance`]: what made it. [`synth`]: data with hidden effects.
//!
//! Adding a rig: one file in [`rigs`] with a `RIG` entry and a
//! [`ModelUnderTest`] (columns, the catalogues of effects and parameters with
//! bounds and scales, `simulate`, `drives`, `regimes`), and its module name
//! in the list of `rigs/mod.rs`.

pub mod adequacy;
pub mod calibrate;
pub mod compare;
pub mod data;
pub mod diagnose;
pub mod error;
pub mod fit;
pub mod guard;
pub mod html;
pub mod model;
pub mod noise;
pub mod options;
pub mod parallel;
pub mod provenance;
pub mod regimes;
pub mod report;
pub mod rigs;
pub mod sanity;
pub mod score;
pub mod screen;
pub mod select;
pub mod signature;
pub mod specific;
pub mod study;
pub mod synth;
pub mod warnings;
pub mod workflow;

pub use data::{DataError, Measurement, ReadOptions};
pub use error::MeasurementError;
pub use model::{
    Channels, ColumnDef, Drive, EffectId, EffectInfo, ModelUnderTest, ParamId, ParamInfo,
    Prediction, Quantity, RegimeFamily, Transform,
};
