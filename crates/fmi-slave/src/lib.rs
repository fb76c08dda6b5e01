//! A generic FMI 2.0 Co-Simulation implementation. It knows models only through the
//! [`Model`] trait and their [`VariableTable`]; nothing here is about sliding modes.

pub mod ffi;
pub mod fmu_state;
pub mod handles;
pub mod instance;
pub mod model;
pub mod time;
pub mod uri;
pub mod variables;

pub use handles::{Matrix, Scalar, Vector};
pub use instance::{Function, Instance, LOG_CATEGORIES, LogSink, State, Status};
pub use model::{Log, Model, ModelFactory, Step};
pub use variables::{Causality, DependencyKind, Initial, Variability, Variable, VariableTable};
