//! The integration tests, one module a subject, linked into one test binary:
//! each separate binary linked the library and its dependencies again, which
//! cost more than most of them take to run. Tests that need a process of
//! their own stay outside: `tests/no_alloc.rs` installs a counting global
//! allocator, `tests/fmu_random.rs` checks the process-wide count of live
//! FMU instances.
//!
//! `cargo test --release --test suite MODULE` runs one module.

#[path = "../common/mod.rs"]
mod common;

mod batch;
mod cli;
mod cli_help;
mod controller_breakdown;
mod controller_learned_map;
mod controller_robustness;
mod core_physics;
mod damper_dyke;
mod diagnosis_foreign;
mod fmu_capi;
mod fmu_description_units;
mod fmu_hardening;
mod fmu_import;
mod fmu_logging;
mod fmu_model_description;
mod fmu_models;
mod fmu_reachable;
mod fmu_refusals;
mod measurement_cli;
mod measurement_hidden;
mod measurement_report;
mod pedal_release;
mod source_cycles;
mod system_packages;
