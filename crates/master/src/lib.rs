//! An FMI 2.0 and 3.0 Co-Simulation master: imports any FMI 2.0 or 3.0 CS FMU for Linux x86_64
//! and runs several of them, of either version, with a fixed-step Jacobi (parallel) coupling.
//! What follows names the FMI 2.0 calls; an FMI 3.0 FMU gets their 3.0 counterparts, its
//! arrays listed element by element (`fmu.rs`, `fmu3.rs`, `model_description3.rs`;
//! docs/fmi3-master.md).
//!
//! * [`Fmu::load`] extracts the FMU safely into a fresh temporary directory (removed on drop,
//!   and by [`remove_live_extraction_dirs`] from a signal handler; directories left by a
//!   killed process are removed at the next start), within [`ExtractionLimits`], parses
//!   `modelDescription.xml` ([`ModelDescription`], linear in its size, nesting at most
//!   [`MAX_NESTING`] deep), loads `binaries/linux64/<modelIdentifier>.so` and resolves the
//!   FMI functions.
//! * [`Fmu::instantiate`] gives an [`InstanceHandle`], a thin checked wrapper of the FMI calls;
//!   dropping it calls `fmi2FreeInstance`. The FMU's log messages stream to a [`LogOutput`]
//!   (stderr or a file, by [`LogLevel`]); only the last few stay in memory.
//! * [`System`] is a set of loaded FMUs with participant names, start values and
//!   connections, from FMU files or from an SSP 1.0 archive ([`Ssp`]); [`System::run`] runs
//!   it (as often as wanted, each run with fresh instances).
//! * [`run_jacobi`] runs the loop. For every participant: `fmi2Instantiate` (Co-Simulation,
//!   its own resource URI, not visible, `loggingOn` only at [`LogLevel::Info`]),
//!   `fmi2SetupExperiment` (no tolerance, the stop time), `fmi2SetReal` / `fmi2SetInteger` /
//!   `fmi2SetBoolean` of its parameters (by type), `fmi2EnterInitializationMode`,
//!   `fmi2ExitInitializationMode`. Then for the communication points t_k of the [`TimeGrid`]
//!   (t_k = start + k·step from the integer k, the last one the stop time, by a shorter last
//!   step if need be): read the recorded variables and the connected outputs (Real, Integer,
//!   Enumeration, Boolean: one get call per type); set every connected input to the value read; read the outputs again (so
//!   outputs with direct feedthrough belong to the inputs of t_k); while a connected output
//!   changed by that (direct feedthrough, e.g. a static control law `u(x_k)`), set the inputs
//!   it feeds again and read again, at most as many reads as there are participants; record
//!   the last read as one row of the [`Trajectory`] (every [`Options::output_interval`], and
//!   the stop time; without feedthrough: exactly the classic Jacobi scheme); stop at the last point; `fmi2DoStep(t_k, h_k)` for every participant in
//!   order. Finally `fmi2Terminate` for each. A failure keeps the rows recorded before it
//!   ([`RunError`]).
//!
//! Status handling: fmi2OK passes; fmi2Warning is reported on the log output and passes
//! (or fails, for a strict run); fmi2Discard, fmi2Error, fmi2Fatal and fmi2Pending are errors
//! that quote the FMU's last log messages. A NaN or infinite output is an error naming the
//! FMU, the variable and the time, unless [`NonFinite::Warn`] lets it through.

mod cosim;
mod error;
mod fmi2_api;
mod fmi3_api;
mod fmu;
mod log;
mod model_description;
mod model_description3;
mod ssp;
mod system;
mod unzip;

#[cfg(test)]
mod tests;

pub use cosim::{
    Connection, MIN_STEP_IN_ULPS, NonFinite, Options, Participant, RunError, Snapshot, TimeGrid,
    Trajectory, connect_by_name, connect_descriptions_by_name, output_stride, parameter_value,
    parse_connection, parse_connection_between, run_jacobi, run_jacobi_from, snapshot_jacobi,
    state_attributes,
};
pub use error::MasterError;
pub use fmu::{Fmu, FmuState, InstanceHandle, LoadOptions, remove_stale_extraction_dirs};
/// The FMI words the descriptions use (from the shared vocabulary crate `fsmc-fmi`).
pub use fsmc_fmi::{Causality, FmiVersion, Variability};
pub use log::{LogLevel, LogOutput, write_stderr};
pub use model_description::{
    DefaultExperiment, EnumerationItem, Fmi3Description, Fmi3Element, Fmi3Variable, MAX_NESTING,
    ModelDescription, ScalarVariable, SimpleType, VariableKind,
};
pub use model_description3::MAX_ELEMENTS;
pub use ssp::{Ssp, SspComponent, SspConnection, SspConnector, SspParameter};
pub use system::System;
pub use unzip::{ExtractionLimits, remove_live_directories as remove_live_extraction_dirs};
