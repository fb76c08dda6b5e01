//! FSMC: a filtered sliding mode controller as FMI 2.0 Co-Simulation FMUs.
//!
//! Layers, each readable alone: [`control`] (the maths), [`fmi2`] (a generic FMI 2.0 CS
//! implementation that knows nothing about sliding modes), [`models`] (the FSMC and plant
//! adapters that give the FMI layer a variable table), [`export`] (design file → `.fmu`)
//! and [`master`] (a co-simulation master that loads any FMI 2.0 CS FMU). [`capi`] is the
//! direct C API (`fsmc_*`, declared with the `fmi2*` functions in `include/fsmc.h`).

pub mod capi;
pub mod control;
pub mod design;
pub mod experiments;
pub mod export;
pub mod files;
pub mod fmi2;
pub mod master;
pub mod metrics;
pub mod models;
pub mod plot;
pub mod regression;
pub mod report;
pub mod sample_study;

/// The model type of the FMU binary's instances, and the factory its `fmi2Instantiate` uses:
/// the one place the generic FMI layer meets this project's models.
pub(crate) type ExportedModel = models::AnyModel;
pub(crate) const MODEL_FACTORY: fmi2::ModelFactory<ExportedModel> = models::create_model;
