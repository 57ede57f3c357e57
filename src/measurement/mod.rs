//! The model against measurements (issue 4): read a measured record, drive
//! the model with its inputs, see where the model fails, find which physical
//! effect is missing, switch it on, calibrate it, watch the error fall.
//!
//! The machinery is rig-agnostic: a rig implements
//! [`model::ModelUnderTest`] (the pedal simulator does in [`pedal`]).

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
