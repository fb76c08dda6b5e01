//! A generic FMI 2.0 and 3.0 Co-Simulation implementation. It knows models only through the
//! [`Model`] trait and their [`VariableTable`]; nothing here is about sliding modes.

mod access;
pub mod ffi;
pub mod ffi3;
pub mod fmi3;
pub mod fmu_state;
pub mod handles;
pub mod instance;
pub mod model;
pub mod state_machine;
pub mod time;
pub mod uri;
pub mod variables;

pub use fsmc_fmi::{BaseType3, FmiVersion};
pub use handles::{Matrix, Scalar, Vector};
pub use instance::{Function, Instance, LOG_CATEGORIES, LogSink, Naming, State, Status};
pub use model::{Log, Model, ModelFactory, RestoredTimes, Step};
pub use variables::{
    Causality, DependencyKind, Initial, Unit, Variability, Variable, VariableTable,
};
