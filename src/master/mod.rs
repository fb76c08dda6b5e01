//! An FMI 2.0 Co-Simulation master: imports any FMI 2.0 CS FMU for Linux x86_64 and runs
//! several of them with a fixed-step Jacobi (parallel) coupling.
//!
//! * [`Fmu::load`] extracts the FMU safely into a fresh temporary directory (removed on drop),
//!   parses `modelDescription.xml` ([`ModelDescription`]), loads
//!   `binaries/linux64/<modelIdentifier>.so` and resolves the FMI functions.
//! * [`Fmu::instantiate`] gives an [`Instance`], a thin checked wrapper of the FMI calls;
//!   dropping it calls `fmi2FreeInstance`.
//! * [`run_jacobi`] runs the loop. For every participant: `fmi2Instantiate` (Co-Simulation,
//!   its own resource URI, not visible, logging off), `fmi2SetupExperiment` (no tolerance, no
//!   stop time), `fmi2SetReal` / `fmi2SetInteger` of its parameters (by type), `fmi2EnterInitializationMode`,
//!   `fmi2ExitInitializationMode`. Then for k = 0..=N, N = round((stop−start)/step),
//!   t_k = start + k·step: read all Real outputs; set every connected input to the value
//!   read; read the outputs again (so outputs with direct feedthrough belong to the inputs
//!   of t_k); while a connected output changed by that (direct feedthrough, e.g. a static
//!   control law `u(x_k)`), set the inputs it feeds again and read again, at most as many
//!   reads as there are participants; record the last read as one row of the
//!   [`Trajectory`] (without feedthrough: exactly the classic Jacobi scheme); stop if k = N; `fmi2DoStep(t_k, step)` for
//!   every participant in order. Finally `fmi2Terminate` for each.
//!
//! Status handling: fmi2OK and fmi2Warning pass (the message stays in the instance's log);
//! fmi2Discard, fmi2Error, fmi2Fatal and fmi2Pending are errors that quote the FMU's log.

mod cosim;
mod error;
mod fmi2;
mod fmu;
mod model_description;
mod unzip;

#[cfg(test)]
mod tests;

pub use cosim::{
    Connection, Options, Participant, Trajectory, connect_by_name, connect_descriptions_by_name,
    parameter_value, parse_connection, parse_connection_between, run_jacobi,
};
pub use error::MasterError;
pub use fmu::{Fmu, Instance};
pub use model_description::{
    DefaultExperiment, EnumerationItem, ModelDescription, ScalarVariable, SimpleType, VariableKind,
};
