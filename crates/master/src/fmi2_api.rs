//! The FMI 2.0 C interface as seen from the importing side: types, the function table resolved
//! from the FMU's shared library, and the callbacks the master hands to the FMU.

use std::ffi::{CStr, c_char, c_int, c_void};

use libloading::Library;

use super::log::LogEnvironment;
#[cfg(test)]
use super::log::{LogLevel, LogOutput};
#[cfg(test)]
use std::sync::Mutex;

/// `fmi2Component`
pub(crate) type Component = *mut c_void;
/// `fmi2ComponentEnvironment`
pub(crate) type ComponentEnvironment = *mut c_void;
/// `fmi2Status` (a C enum, passed as int)
pub(crate) type Status = c_int;
/// `fmi2Boolean`
pub(crate) type Boolean = c_int;
/// `fmi2String`
pub(crate) type FmiString = *const c_char;
/// `fmi2ValueReference`
pub(crate) type ValueReference = u32;
/// `fmi2FMUstate`
pub(crate) type FmuStatePointer = *mut c_void;

pub(crate) const FMI2_TRUE: Boolean = 1;
pub(crate) const FMI2_FALSE: Boolean = 0;
/// `fmi2CoSimulation` of the `fmi2Type` enum.
pub(crate) const FMI2_CO_SIMULATION: c_int = 1;

pub(crate) const FMI2_OK: Status = fsmc_fmi::Status::Ok as Status;
pub(crate) const FMI2_WARNING: Status = fsmc_fmi::Status::Warning as Status;

/// The C name of a status value of an FMI 2.0 function (`fmi2Error`, or `unknown status 7`).
pub(crate) fn status_name(status: Status) -> String {
    fsmc_fmi::Status::describe(status, fsmc_fmi::FmiVersion::V2)
}

/// `fmi2CallbackLogger`: C-variadic.
pub(crate) type CallbackLogger =
    unsafe extern "C" fn(ComponentEnvironment, FmiString, Status, FmiString, FmiString, ...);

/// `fmi2CallbackFunctions`, field order as in `fmi2FunctionTypes.h`.
#[repr(C)]
pub(crate) struct CallbackFunctions {
    pub logger: CallbackLogger,
    pub allocate_memory: unsafe extern "C" fn(usize, usize) -> *mut c_void,
    pub free_memory: unsafe extern "C" fn(*mut c_void),
    pub step_finished: Option<unsafe extern "C" fn(ComponentEnvironment, Status)>,
    pub component_environment: ComponentEnvironment,
}

unsafe extern "C" {
    fn calloc(nobj: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}

/// `allocateMemory`: zeroed memory from the C heap.
unsafe extern "C" fn allocate_memory(nobj: usize, size: usize) -> *mut c_void {
    // calloc(0, n) may return NULL, which an FMU would take for "out of memory".
    let (nobj, size) = if nobj == 0 || size == 0 {
        (1, 1)
    } else {
        (nobj, size)
    };
    // SAFETY: calloc has no preconditions; it returns NULL or a valid allocation.
    unsafe { calloc(nobj, size) }
}

/// `freeMemory`: gives memory from `allocate_memory` back (NULL is allowed).
unsafe extern "C" fn free_memory(pointer: *mut c_void) {
    // SAFETY: the FMU only passes pointers it got from `allocate_memory` (calloc) or NULL.
    unsafe { free(pointer) }
}

/// Reads a C string the FMU passed, NULL meaning empty.
///
/// # Safety
/// `text` is NULL or points to a NUL-terminated string valid for the duration of the call.
pub(crate) unsafe fn c_text(text: FmiString) -> String {
    if text.is_null() {
        String::new()
    } else {
        // SAFETY: non-NULL and NUL-terminated by the caller's contract.
        unsafe { CStr::from_ptr(text) }
            .to_string_lossy()
            .into_owned()
    }
}

/// The logger, declared without the variadic tail (stable Rust cannot define a C-variadic
/// function). The message is taken as already formatted, `%%` meaning `%`.
extern "C" fn logger(
    environment: ComponentEnvironment,
    instance_name: FmiString,
    status: Status,
    category: FmiString,
    message: FmiString,
) {
    // SAFETY: the FMI standard requires these to be NULL or NUL-terminated strings that live
    // for the duration of the call.
    let (instance, category, message) =
        unsafe { (c_text(instance_name), c_text(category), c_text(message)) };
    let text = format!(
        "{instance}: {} [{category}] {}",
        status_name(status),
        message.replace("%%", "%")
    );
    if environment.is_null() {
        super::log::write_stderr(format_args!("{text}\n"));
        return;
    }
    // SAFETY: the only componentEnvironment the master hands out is a pointer to a
    // `LogEnvironment` boxed in the `InstanceHandle`, which outlives the FMU instance (it is
    // dropped only after fmi2FreeInstance returned). Only shared access is made (a Mutex inside).
    let environment = unsafe { &*(environment as *const LogEnvironment) };
    environment.push(status, text);
}

impl CallbackFunctions {
    /// The callbacks for one instance whose log goes to `environment`.
    pub(crate) fn new(environment: *const LogEnvironment) -> CallbackFunctions {
        let logger: extern "C" fn(ComponentEnvironment, FmiString, Status, FmiString, FmiString) =
            logger;
        CallbackFunctions {
            // SAFETY: the FMU calls the logger as a C-variadic function with five fixed
            // arguments (pointer, pointer, int, pointer, pointer). On x86_64 System V (and
            // AArch64 Linux AAPCS64) the fixed arguments of a variadic call are passed exactly
            // as those of a non-variadic call with the same prototype; the only extra is %al
            // (number of vector registers used), which a non-variadic callee ignores. Our
            // function never reads variadic arguments, so the call is sound on these targets.
            logger: unsafe {
                std::mem::transmute::<
                    extern "C" fn(ComponentEnvironment, FmiString, Status, FmiString, FmiString),
                    CallbackLogger,
                >(logger)
            },
            allocate_memory,
            free_memory,
            step_finished: None,
            component_environment: environment as *mut c_void,
        }
    }
}

/// `fmi2Get*`: component, value references, their number, values.
pub(crate) type Getter<T> =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *mut T) -> Status;
/// `fmi2Set*`, as [`Getter`].
pub(crate) type Setter<T> =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const T) -> Status;

/// The FMI 2.0 functions the master calls, resolved from the FMU's library.
#[derive(Clone, Copy)]
pub(crate) struct Functions {
    pub instantiate: unsafe extern "C" fn(
        FmiString,
        c_int,
        FmiString,
        FmiString,
        *const CallbackFunctions,
        Boolean,
        Boolean,
    ) -> Component,
    pub free_instance: unsafe extern "C" fn(Component),
    pub setup_experiment:
        unsafe extern "C" fn(Component, Boolean, f64, f64, Boolean, f64) -> Status,
    pub enter_initialization_mode: unsafe extern "C" fn(Component) -> Status,
    pub exit_initialization_mode: unsafe extern "C" fn(Component) -> Status,
    pub terminate: unsafe extern "C" fn(Component) -> Status,
    pub reset: unsafe extern "C" fn(Component) -> Status,
    pub get_real: Getter<f64>,
    pub set_real: Setter<f64>,
    /// Optional here (a missing one is an error only when it is called), so that FMUs with
    /// Real variables only still load even if they leave them out.
    pub get_integer: Option<Getter<c_int>>,
    pub set_integer: Option<Setter<c_int>>,
    pub get_boolean: Option<Getter<Boolean>>,
    pub set_boolean: Option<Setter<Boolean>>,
    pub do_step: unsafe extern "C" fn(Component, f64, f64, Boolean) -> Status,
    /// The FMU-state functions: optional (only FMUs that declare canGetAndSetFMUstate /
    /// canSerializeFMUstate must export working ones).
    pub states: Option<StateFunctions>,
}

/// The FMU-state functions, `fmi2GetFMUstate` ... `fmi2DeSerializeFMUstate` or FMI 3.0's
/// `fmi3GetFMUState` ... `fmi3DeserializeFMUState`: the same C shapes in both versions (the
/// instance and the state are `void*`, the status an `int`; the bytes are `char` in 2.0 and
/// `uint8_t` in 3.0, passed by pointer alike).
#[derive(Clone, Copy)]
pub(crate) struct StateFunctions {
    pub get: unsafe extern "C" fn(Component, *mut FmuStatePointer) -> Status,
    pub set: unsafe extern "C" fn(Component, FmuStatePointer) -> Status,
    pub free: unsafe extern "C" fn(Component, *mut FmuStatePointer) -> Status,
    pub serialized_size: unsafe extern "C" fn(Component, FmuStatePointer, *mut usize) -> Status,
    pub serialize: unsafe extern "C" fn(Component, FmuStatePointer, *mut u8, usize) -> Status,
    pub deserialize:
        unsafe extern "C" fn(Component, *const u8, usize, *mut FmuStatePointer) -> Status,
}

/// One of the FMU-state functions (an index into [`FMI2_STATE_NAMES`], [`FMI3_STATE_NAMES`]).
#[derive(Clone, Copy)]
pub(crate) enum StateCall {
    Get,
    Set,
    Free,
    SerializedSize,
    Serialize,
    Deserialize,
}

/// The FMU-state functions' names in FMI 2.0.
pub(crate) const FMI2_STATE_NAMES: [&str; 6] = [
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
];

/// The FMU-state functions' names in FMI 3.0.
pub(crate) const FMI3_STATE_NAMES: [&str; 6] = [
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
];

impl StateFunctions {
    /// The six functions of `names`, or the first one missing.
    pub(crate) fn resolve(library: &Library, names: &[&str; 6]) -> Result<StateFunctions, String> {
        // SAFETY: each type is the prototype of that function in fmi2FunctionTypes.h and
        // fmi3FunctionTypes.h (see the type's documentation); the pointers stay valid as long
        // as `library` is loaded, which the owning `Fmu` guarantees.
        unsafe {
            Ok(StateFunctions {
                get: symbol(library, names[StateCall::Get as usize])?,
                set: symbol(library, names[StateCall::Set as usize])?,
                free: symbol(library, names[StateCall::Free as usize])?,
                serialized_size: symbol(library, names[StateCall::SerializedSize as usize])?,
                serialize: symbol(library, names[StateCall::Serialize as usize])?,
                deserialize: symbol(library, names[StateCall::Deserialize as usize])?,
            })
        }
    }
}

/// Looks up one symbol of an FMU's library and copies the function pointer out of it; the
/// error names the symbol and the loader's reason.
///
/// # Safety
/// `T` must be the function pointer type of the C function `name`.
pub(crate) unsafe fn symbol<T: Copy>(library: &Library, name: &str) -> Result<T, String> {
    // SAFETY: the caller guarantees that `T` matches the symbol's C type.
    unsafe { library.get::<T>(name) }
        .map(|symbol| *symbol)
        .map_err(|e| {
            let reason = std::error::Error::source(&e)
                .map_or_else(|| e.to_string(), |source| format!("{e}: {source}"));
            format!("the FMU's library lacks the symbol {name}: {reason}")
        })
}

impl Functions {
    /// Resolves every function; the error names the first missing symbol.
    pub(crate) fn resolve(library: &Library) -> Result<Functions, String> {
        // SAFETY: each type is the prototype of that function in fmi2FunctionTypes.h (FMI 2.0),
        // with fmi2Component = void*, fmi2Status/fmi2Boolean/fmi2Type = int, fmi2Real = double,
        // fmi2ValueReference = unsigned int, size_t = usize. The copied pointers stay valid as
        // long as `library` is loaded, which the owning `Fmu` guarantees.
        unsafe {
            Ok(Functions {
                instantiate: symbol(library, "fmi2Instantiate")?,
                free_instance: symbol(library, "fmi2FreeInstance")?,
                setup_experiment: symbol(library, "fmi2SetupExperiment")?,
                enter_initialization_mode: symbol(library, "fmi2EnterInitializationMode")?,
                exit_initialization_mode: symbol(library, "fmi2ExitInitializationMode")?,
                terminate: symbol(library, "fmi2Terminate")?,
                reset: symbol(library, "fmi2Reset")?,
                get_real: symbol(library, "fmi2GetReal")?,
                set_real: symbol(library, "fmi2SetReal")?,
                get_integer: symbol(library, "fmi2GetInteger").ok(),
                set_integer: symbol(library, "fmi2SetInteger").ok(),
                get_boolean: symbol(library, "fmi2GetBoolean").ok(),
                set_boolean: symbol(library, "fmi2SetBoolean").ok(),
                do_step: symbol(library, "fmi2DoStep")?,
                states: StateFunctions::resolve(library, &FMI2_STATE_NAMES).ok(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    #[test]
    fn logger_collects_messages_and_survives_null() {
        let lines = std::sync::Arc::new(Mutex::new(Vec::new()));
        let seen = lines.clone();
        let output = LogOutput::new(
            LogLevel::Warning,
            Box::new(move |line| seen.lock().unwrap().push(line.to_string())),
        );
        let environment = Box::new(LogEnvironment::new(std::sync::Arc::new(output)));
        let callbacks = CallbackFunctions::new(&*environment);
        let name = CString::new("inst").unwrap();
        let category = CString::new("logAll").unwrap();
        let message = CString::new("100%% done").unwrap();
        // SAFETY: calling our own logger through the variadic pointer type, as an FMU would,
        // with valid NUL-terminated strings and a live environment.
        unsafe {
            (callbacks.logger)(
                callbacks.component_environment,
                name.as_ptr(),
                FMI2_WARNING,
                category.as_ptr(),
                message.as_ptr(),
            );
            (callbacks.logger)(
                callbacks.component_environment,
                std::ptr::null(),
                3,
                std::ptr::null(),
                std::ptr::null(),
            );
        }
        assert_eq!(
            environment.messages(),
            [
                "inst: fmi2Warning [logAll] 100% done".to_string(),
                ": fmi2Error [] ".to_string()
            ]
        );
        // Both passed the warning level as they arrived.
        assert_eq!(*lines.lock().unwrap(), environment.messages());
    }

    #[test]
    fn memory_callbacks_work() {
        let callbacks = CallbackFunctions::new(std::ptr::null());
        // SAFETY: allocate 16 zeroed doubles, read them, and free them once.
        unsafe {
            let p = (callbacks.allocate_memory)(16, 8) as *mut f64;
            assert!(!p.is_null());
            assert_eq!(*p.add(15), 0.0);
            (callbacks.free_memory)(p as *mut c_void);
            let q = (callbacks.allocate_memory)(0, 8);
            assert!(!q.is_null());
            (callbacks.free_memory)(q);
            (callbacks.free_memory)(std::ptr::null_mut());
        }
    }
}
