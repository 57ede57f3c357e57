//! # mrpedal
//!
//! Simulation model of the magnetorheological (MR) damper brake pedal
//! simulator of Wang et al., "Development and Control of a
//! Magnetorheological Damper-Based Brake Pedal Simulator for Vehicle
//! Brake-by-Wire Systems": pedal, gears, overrunning clutch, disk MR damper,
//! coil and sensors ([`plant`], [`rig`]), the RTZRC controller and its
//! comparison modes ([`controller`]), the flywheel test bench and a
//! quarter-car ([`vehicle`]), driver scenarios ([`scenario`]) and the
//! paper's experiments ([`experiments`], with the tool: feature `cli`).
//!
//! [`system::PedalSystem`] is the one stepping core: the command-line tool
//! and the FMI 2.0 Co-Simulation FMU (module `fmi`) both drive it.

// Studies of many runs on all cores (`mrpedal sweep`, the Python package).
#[cfg(feature = "batch")]
pub mod batch;
pub mod catalogue;
pub mod controller;
pub mod effects;
pub mod fmi;
pub mod params;
pub mod plant;
pub mod rig;
pub mod scenario;
pub mod sim;
pub mod system;
pub mod vehicle;
pub mod versioned;

#[cfg(feature = "cli")]
pub mod cli;
// The paper's experiments are the tool's (`mrpedal paper`), not the FMU's.
#[cfg(feature = "cli")]
pub mod experiments;
// Needs csv, nalgebra and plotters, which only the `cli` feature brings.
#[cfg(feature = "cli")]
pub mod measurement;
// Needs plotters (the `cli` feature).
#[cfg(feature = "cli")]
pub mod plot;
