//! The FMI 3.0 C interface as seen from the importing side: the Co-Simulation functions the
//! master calls, resolved from the FMU's shared library, and the log callback.
//!
//! Types as in `fmi3PlatformTypes.h`: `fmi3Instance` and `fmi3InstanceEnvironment` are
//! `void*`, `fmi3Status` a C enum (passed as int; values 0 to 4 as 2.0's, without Pending),
//! `fmi3Boolean` C99 `bool` (one byte, Rust `bool`), `fmi3ValueReference` `uint32_t`, and
//! `size_t` is `usize`.

use std::ffi::{c_char, c_int, c_void};

use libloading::Library;

use super::fmi2_api::{FMI3_STATE_NAMES, StateFunctions, c_text, symbol};
use super::log::LogEnvironment;

/// `fmi3Instance`
pub(crate) type Instance = *mut c_void;
/// `fmi3InstanceEnvironment`
pub(crate) type InstanceEnvironment = *mut c_void;
/// `fmi3Status`
pub(crate) type Status = c_int;
/// `fmi3String`
pub(crate) type FmiString = *const c_char;
/// `fmi3ValueReference`
pub(crate) type ValueReference = u32;

pub(crate) const FMI3_OK: Status = fsmc_fmi::Status::Ok as Status;
pub(crate) const FMI3_WARNING: Status = fsmc_fmi::Status::Warning as Status;

/// The C name of a status value of an FMI 3.0 function (`fmi3Error`, or `unknown status 5`).
pub(crate) fn status_name(status: Status) -> String {
    fsmc_fmi::Status::describe(status, fsmc_fmi::FmiVersion::V3)
}

/// `fmi3LogMessageCallback`: not variadic (the FMU passes the finished text), no instance
/// name (the environment knows it).
pub(crate) type LogMessageCallback =
    unsafe extern "C" fn(InstanceEnvironment, Status, FmiString, FmiString);

/// `fmi3IntermediateUpdateCallback` (the master passes NULL: it does not offer intermediate
/// updates).
pub(crate) type IntermediateUpdateCallback =
    unsafe extern "C" fn(InstanceEnvironment, f64, bool, bool, bool, bool, *mut bool, *mut f64);

/// The log callback the master hands to every FMI 3.0 instance.
pub(crate) unsafe extern "C" fn log_message(
    environment: InstanceEnvironment,
    status: Status,
    category: FmiString,
    message: FmiString,
) {
    // SAFETY: the FMI standard requires these to be NULL or NUL-terminated strings that live
    // for the duration of the call.
    let (category, message) = unsafe { (c_text(category), c_text(message)) };
    if environment.is_null() {
        super::log::write_stderr(format_args!(
            "{} [{category}] {message}\n",
            status_name(status)
        ));
        return;
    }
    // SAFETY: the only instanceEnvironment the master hands out is a pointer to a
    // `LogEnvironment` boxed in the `InstanceHandle`, which outlives the FMU instance (it is dropped
    // only after fmi3FreeInstance returned). Only shared access is made (a Mutex inside).
    let environment = unsafe { &*(environment as *const LogEnvironment) };
    let text = format!(
        "{}: {} [{category}] {message}",
        environment.instance_name,
        status_name(status)
    );
    environment.push(status, text);
}

/// `fmi3Get*`: instance, value references, their number, values, the number of values.
pub(crate) type Getter<T> =
    unsafe extern "C" fn(Instance, *const ValueReference, usize, *mut T, usize) -> Status;
/// `fmi3Set*`, as [`Getter`].
pub(crate) type Setter<T> =
    unsafe extern "C" fn(Instance, *const ValueReference, usize, *const T, usize) -> Status;

/// The FMI 3.0 Co-Simulation functions the master calls, resolved from the FMU's library.
#[derive(Clone, Copy)]
pub(crate) struct Functions {
    #[allow(clippy::type_complexity)]
    pub instantiate_co_simulation: unsafe extern "C" fn(
        FmiString,
        FmiString,
        FmiString,
        bool,
        bool,
        bool,
        bool,
        *const ValueReference,
        usize,
        InstanceEnvironment,
        Option<LogMessageCallback>,
        Option<IntermediateUpdateCallback>,
    ) -> Instance,
    pub free_instance: unsafe extern "C" fn(Instance),
    pub enter_initialization_mode:
        unsafe extern "C" fn(Instance, bool, f64, f64, bool, f64) -> Status,
    pub exit_initialization_mode: unsafe extern "C" fn(Instance) -> Status,
    pub terminate: unsafe extern "C" fn(Instance) -> Status,
    pub reset: unsafe extern "C" fn(Instance) -> Status,
    pub get_float64: Getter<f64>,
    pub set_float64: Setter<f64>,
    /// The integer and boolean accessors are optional here (a missing one is an error only
    /// when it is called), as for 2.0.
    pub get_int32: Option<Getter<i32>>,
    pub set_int32: Option<Setter<i32>>,
    pub get_int64: Option<Getter<i64>>,
    pub set_int64: Option<Setter<i64>>,
    pub get_boolean: Option<Getter<bool>>,
    pub set_boolean: Option<Setter<bool>>,
    #[allow(clippy::type_complexity)]
    pub do_step: unsafe extern "C" fn(
        Instance,
        f64,
        f64,
        bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut f64,
    ) -> Status,
    /// The FMU-state functions: optional (only FMUs that declare canGetAndSetFMUState /
    /// canSerializeFMUState must export working ones).
    pub states: Option<StateFunctions>,
}

impl Functions {
    /// Resolves every function; the error names the first missing symbol.
    pub(crate) fn resolve(library: &Library) -> Result<Functions, String> {
        // SAFETY: each type is the prototype of that function in fmi3FunctionTypes.h (FMI
        // 3.0), with the types of the module documentation. The copied pointers stay valid as
        // long as `library` is loaded, which the owning `Fmu` guarantees.
        unsafe {
            Ok(Functions {
                instantiate_co_simulation: symbol(library, "fmi3InstantiateCoSimulation")?,
                free_instance: symbol(library, "fmi3FreeInstance")?,
                enter_initialization_mode: symbol(library, "fmi3EnterInitializationMode")?,
                exit_initialization_mode: symbol(library, "fmi3ExitInitializationMode")?,
                terminate: symbol(library, "fmi3Terminate")?,
                reset: symbol(library, "fmi3Reset")?,
                get_float64: symbol(library, "fmi3GetFloat64")?,
                set_float64: symbol(library, "fmi3SetFloat64")?,
                get_int32: symbol(library, "fmi3GetInt32").ok(),
                set_int32: symbol(library, "fmi3SetInt32").ok(),
                get_int64: symbol(library, "fmi3GetInt64").ok(),
                set_int64: symbol(library, "fmi3SetInt64").ok(),
                get_boolean: symbol(library, "fmi3GetBoolean").ok(),
                set_boolean: symbol(library, "fmi3SetBoolean").ok(),
                do_step: symbol(library, "fmi3DoStep")?,
                states: StateFunctions::resolve(library, &FMI3_STATE_NAMES).ok(),
            })
        }
    }
}
