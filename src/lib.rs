//! FSMC: a filtered sliding mode controller as FMI 2.0 Co-Simulation FMUs.
//!
//! This crate is the command line's library: the experiments, the reports, the plots, the
//! metrics and the regression comparison. The layers below it are crates of their own (see
//! README's code map): [`control`] (the maths), [`models`] (the shipped models and the
//! exporter, [`export`]), [`master`] (a co-simulation master that loads any FMI 2.0 CS FMU)
//! and [`files`]; they are re-exported here under the names the CLI and the tests use.

#![forbid(unsafe_code)]

pub use fsmc_control as control;
pub use fsmc_files as files;
pub use fsmc_master as master;
pub use fsmc_models as models;
pub use fsmc_models::export;

pub mod design;
pub mod experiments;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod regression;
pub mod report;
pub mod sample_study;
pub mod sweep;
