//! The FMI 2.0 C interface as seen from the importing side: types, the function table resolved
//! from the FMU's shared library, and the callbacks the master hands to the FMU.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::sync::Mutex;

use libloading::Library;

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

/// Which messages reach the log output: each level includes the ones above it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// fmi2Error, fmi2Fatal (and what the master reports as errors).
    Error,
    /// ... and fmi2Warning, fmi2Discard, and the master's warnings (an FMI function that
    /// returned fmi2Warning, a NaN let through).
    Warning,
    /// ... and everything the FMU logs with fmi2OK, which the master then asks for
    /// (`loggingOn` = fmi2True in fmi2Instantiate).
    Info,
}

impl LogLevel {
    /// `error`, `warning` or `info`.
    pub fn from_name(name: &str) -> Option<LogLevel> {
        match name {
            "error" => Some(LogLevel::Error),
            "warning" => Some(LogLevel::Warning),
            "info" => Some(LogLevel::Info),
            _ => None,
        }
    }

    /// The level of a message of this status (the codes of both versions are the same).
    fn of_status(status: Status) -> LogLevel {
        use fsmc_fmi::{FmiVersion, Status};
        match Status::from_c(status, FmiVersion::V2) {
            Some(Status::Ok) => LogLevel::Info,
            Some(Status::Warning | Status::Discard | Status::Pending) => LogLevel::Warning,
            _ => LogLevel::Error,
        }
    }
}

/// Receives each log line (without its newline).
pub type LineSink = Box<dyn FnMut(&str) + Send>;

/// Where the log messages of a run go as they arrive, at most `level`: one line each, to
/// stderr or a file. Shared by every instance of a run; nothing is kept here.
pub struct LogOutput {
    level: LogLevel,
    /// Receives each line (without its newline).
    sink: Mutex<LineSink>,
    written: std::sync::atomic::AtomicU64,
}

impl std::fmt::Debug for LogOutput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LogOutput")
            .field("level", &self.level)
            .field("written", &self.written())
            .finish_non_exhaustive()
    }
}

impl LogOutput {
    /// Lines go to `sink`.
    pub fn new(level: LogLevel, sink: LineSink) -> LogOutput {
        LogOutput {
            level,
            sink: Mutex::new(sink),
            written: std::sync::atomic::AtomicU64::new(0),
        }
    }

    /// Lines go to stderr.
    pub fn stderr(level: LogLevel) -> LogOutput {
        LogOutput::new(level, Box::new(|line| eprintln!("{line}")))
    }

    /// Lines go to the file `path` (created or truncated), written as they arrive.
    pub fn file(level: LogLevel, path: &std::path::Path) -> std::io::Result<LogOutput> {
        use std::io::Write;
        let mut file = std::io::LineWriter::new(std::fs::File::create(path)?);
        Ok(LogOutput::new(
            level,
            Box::new(move |line| {
                // A full disk must not stop the run; the line is lost, the count says so.
                let _ = writeln!(file, "{line}");
            }),
        ))
    }

    /// The level passed.
    pub fn level(&self) -> LogLevel {
        self.level
    }

    /// Whether a message of this level is written.
    pub fn passes(&self, level: LogLevel) -> bool {
        level <= self.level
    }

    /// Writes `line` if `level` passes.
    pub fn write(&self, level: LogLevel, line: &str) {
        if !self.passes(level) {
            return;
        }
        let mut sink = self
            .sink
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        sink(line);
        self.written
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }

    /// How many lines were written.
    pub fn written(&self) -> u64 {
        self.written.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// How many of an instance's most recent log messages are kept (to quote in an error).
pub(crate) const RETAINED_LOG_MESSAGES: usize = 20;

/// Per-instance state reachable from the logger through `componentEnvironment`: the
/// messages go to the run's [`LogOutput`] as they arrive; only the most recent
/// [`RETAINED_LOG_MESSAGES`] are kept, so an FMU that logs at every step costs no memory.
#[derive(Debug)]
pub(crate) struct LogEnvironment {
    recent: Mutex<std::collections::VecDeque<String>>,
    /// Every message the FMU logged.
    total: std::sync::atomic::AtomicU64,
    pub output: std::sync::Arc<LogOutput>,
    /// The instance's name, for the FMI 3.0 log callback (which is not given it).
    pub instance_name: String,
}

impl LogEnvironment {
    pub(crate) fn new(output: std::sync::Arc<LogOutput>) -> LogEnvironment {
        LogEnvironment {
            recent: Mutex::new(std::collections::VecDeque::with_capacity(
                RETAINED_LOG_MESSAGES,
            )),
            total: std::sync::atomic::AtomicU64::new(0),
            output,
            instance_name: String::new(),
        }
    }

    /// The most recent messages, oldest first, with a first line saying how many earlier
    /// ones are not kept.
    pub(crate) fn messages(&self) -> Vec<String> {
        let recent = self
            .recent
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let dropped = self.total().saturating_sub(recent.len() as u64);
        let mut messages = Vec::with_capacity(recent.len() + 1);
        if dropped > 0 {
            messages.push(format!("({dropped} earlier messages not kept)"));
        }
        messages.extend(recent.iter().cloned());
        messages
    }

    /// How many messages the FMU logged in all.
    pub(crate) fn total(&self) -> u64 {
        self.total.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// How many messages are kept in memory now (at most [`RETAINED_LOG_MESSAGES`]).
    pub(crate) fn retained(&self) -> usize {
        self.recent
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .len()
    }

    pub(crate) fn push(&self, status: Status, message: String) {
        self.output.write(LogLevel::of_status(status), &message);
        let mut recent = self
            .recent
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if recent.len() == RETAINED_LOG_MESSAGES {
            recent.pop_front();
        }
        recent.push_back(message);
        self.total
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
}

/// Reads a C string the FMU passed, NULL meaning empty.
///
/// # Safety
/// `text` is NULL or points to a NUL-terminated string valid for the duration of the call.
unsafe fn c_text(text: FmiString) -> String {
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
        eprintln!("{text}");
        return;
    }
    // SAFETY: the only componentEnvironment the master hands out is a pointer to a
    // `LogEnvironment` boxed in the `Instance`, which outlives the FMU instance (it is dropped
    // only after fmi2FreeInstance returned). Only shared access is made (a Mutex inside).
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

/// `fmi2GetFMUstate` ... `fmi2DeSerializeFMUstate`.
#[derive(Clone, Copy)]
pub(crate) struct StateFunctions {
    pub get: unsafe extern "C" fn(Component, *mut FmuStatePointer) -> Status,
    pub set: unsafe extern "C" fn(Component, FmuStatePointer) -> Status,
    pub free: unsafe extern "C" fn(Component, *mut FmuStatePointer) -> Status,
    pub serialized_size: unsafe extern "C" fn(Component, FmuStatePointer, *mut usize) -> Status,
    pub serialize: unsafe extern "C" fn(Component, FmuStatePointer, *mut c_char, usize) -> Status,
    pub deserialize:
        unsafe extern "C" fn(Component, *const c_char, usize, *mut FmuStatePointer) -> Status,
}

impl Functions {
    /// Resolves every function; the error names the first missing symbol.
    pub(crate) fn resolve(library: &Library) -> Result<Functions, String> {
        /// Looks up one symbol and copies the function pointer out of it.
        ///
        /// # Safety
        /// `T` must be the function pointer type of the C function `name`.
        unsafe fn get<T: Copy>(library: &Library, name: &str) -> Result<T, String> {
            // SAFETY: the caller guarantees that `T` matches the symbol's C type.
            unsafe { library.get::<T>(name) }
                .map(|symbol| *symbol)
                .map_err(|e| {
                    let reason = std::error::Error::source(&e)
                        .map_or_else(|| e.to_string(), |source| format!("{e}: {source}"));
                    format!("the FMU's library lacks the symbol {name}: {reason}")
                })
        }
        // SAFETY: each type is the prototype of that function in fmi2FunctionTypes.h (FMI 2.0),
        // with fmi2Component = void*, fmi2Status/fmi2Boolean/fmi2Type = int, fmi2Real = double,
        // fmi2ValueReference = unsigned int, size_t = usize. The copied pointers stay valid as
        // long as `library` is loaded, which the owning `Fmu` guarantees.
        unsafe {
            Ok(Functions {
                instantiate: get(library, "fmi2Instantiate")?,
                free_instance: get(library, "fmi2FreeInstance")?,
                setup_experiment: get(library, "fmi2SetupExperiment")?,
                enter_initialization_mode: get(library, "fmi2EnterInitializationMode")?,
                exit_initialization_mode: get(library, "fmi2ExitInitializationMode")?,
                terminate: get(library, "fmi2Terminate")?,
                reset: get(library, "fmi2Reset")?,
                get_real: get(library, "fmi2GetReal")?,
                set_real: get(library, "fmi2SetReal")?,
                get_integer: get(library, "fmi2GetInteger").ok(),
                set_integer: get(library, "fmi2SetInteger").ok(),
                get_boolean: get(library, "fmi2GetBoolean").ok(),
                set_boolean: get(library, "fmi2SetBoolean").ok(),
                do_step: get(library, "fmi2DoStep")?,
                states: (|| -> Result<StateFunctions, String> {
                    Ok(StateFunctions {
                        get: get(library, "fmi2GetFMUstate")?,
                        set: get(library, "fmi2SetFMUstate")?,
                        free: get(library, "fmi2FreeFMUstate")?,
                        serialized_size: get(library, "fmi2SerializedFMUstateSize")?,
                        serialize: get(library, "fmi2SerializeFMUstate")?,
                        deserialize: get(library, "fmi2DeSerializeFMUstate")?,
                    })
                })()
                .ok(),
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
    fn the_log_is_streamed_by_level_and_only_the_latest_are_kept() {
        let lines = std::sync::Arc::new(Mutex::new(Vec::new()));
        let seen = lines.clone();
        let output = std::sync::Arc::new(LogOutput::new(
            LogLevel::Warning,
            Box::new(move |line| seen.lock().unwrap().push(line.to_string())),
        ));
        let environment = LogEnvironment::new(output.clone());
        for k in 0..1000 {
            // Every third message is a warning, the others fmi2OK (info).
            let status = if k % 3 == 0 { FMI2_WARNING } else { FMI2_OK };
            environment.push(status, format!("message {k}"));
        }
        assert_eq!(environment.total(), 1000);
        assert_eq!(environment.retained(), RETAINED_LOG_MESSAGES);
        let kept = environment.messages();
        assert_eq!(kept[0], "(980 earlier messages not kept)");
        assert_eq!(kept.last().unwrap(), "message 999");
        assert_eq!(kept.len(), RETAINED_LOG_MESSAGES + 1);
        // 334 warnings (k = 0, 3, ..., 999) were written, the info messages were not.
        assert_eq!(output.written(), 334);
        let lines = lines.lock().unwrap();
        assert_eq!(lines.len(), 334);
        assert_eq!(
            (lines[0].as_str(), lines[333].as_str()),
            ("message 0", "message 999")
        );
        assert!(LogLevel::Error < LogLevel::Warning && LogLevel::Warning < LogLevel::Info);
        assert_eq!(LogLevel::from_name("info"), Some(LogLevel::Info));
        assert_eq!(LogLevel::from_name("debug"), None);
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
