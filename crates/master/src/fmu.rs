//! Loading an FMU (extract, parse, dlopen, resolve) and driving one instance of it.

use std::collections::HashMap;
use std::ffi::{CString, c_void};
use std::path::{Path, PathBuf};
use std::ptr::NonNull;
use std::sync::Arc;

use libloading::Library;

use super::MasterError;
use super::fmi2_api::{self, CallbackFunctions, StateCall};
use super::fmi3_api;
use super::log::{LogEnvironment, LogLevel, LogOutput};
use super::model_description::ModelDescription;

// The FMI 3.0 side of `InstanceHandle` (it reaches the private fields, so it is a child module).
#[path = "fmu3.rs"]
mod fmu3;

/// The function table of the FMU's FMI version.
#[derive(Clone, Copy)]
enum Api {
    Fmi2(fmi2_api::Functions),
    Fmi3(fmi3_api::Functions),
}
use super::unzip::{self, EXTRACTION_PREFIX, ExtractionLimits, TempDir};

/// How FMUs are loaded.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// How much an FMU may unpack to.
    pub limits: ExtractionLimits,
}

/// Removes the extraction directories that processes which are gone left in the temporary
/// directory (killed with SIGKILL, crashed, or ended by an FMU's `exit()`), and returns them.
/// [`Fmu::load`] does this once per process.
pub fn remove_stale_extraction_dirs() -> Vec<PathBuf> {
    unzip::remove_stale_directories(&std::env::temp_dir(), EXTRACTION_PREFIX)
}

/// An error and every error it wraps, `: `-separated (libloading's "dlopen failed" says the
/// loader's reason only in its source).
fn with_sources(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(inner) = source {
        let inner_text = inner.to_string();
        if !text.contains(&inner_text) {
            text.push_str(": ");
            text.push_str(&inner_text);
        }
        source = inner.source();
    }
    text
}

/// A loaded FMI 2.0 or 3.0 Co-Simulation FMU: its extracted content, description and library.
pub struct Fmu {
    // Field order is drop order: the function pointers and the library go before the directory
    // holding the library file is removed.
    api: Api,
    /// Kept loaded for `functions`.
    _library: Library,
    description: ModelDescription,
    path: PathBuf,
    directory: TempDir,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .field("directory", &self.directory.path())
            .field("model_identifier", &self.description.model_identifier)
            .finish_non_exhaustive()
    }
}

/// Turns an absolute path into a `file://` URI, percent-encoding everything but the RFC 3986
/// unreserved characters and `/`.
fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for &byte in path.as_os_str().as_encoded_bytes() {
        if byte.is_ascii_alphanumeric() || b"-._~/".contains(&byte) {
            uri.push(char::from(byte));
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}

fn c_string(text: &str, what: &str, fmu: &Path) -> Result<CString, MasterError> {
    CString::new(text).map_err(|_| MasterError::Variable {
        origin: fmu.display().to_string(),
        variable: text.to_string(),
        message: format!("the {what} contains a NUL byte"),
    })
}

impl Fmu {
    /// Extracts the FMU into a fresh temporary directory (removed when the `Fmu` is dropped),
    /// parses `modelDescription.xml`, loads `binaries/linux64/<modelIdentifier>.so` (FMI 2.0)
    /// or `binaries/x86_64-linux/<modelIdentifier>.so` (FMI 3.0) and resolves the functions
    /// of that version.
    pub fn load(path: &Path) -> Result<Fmu, MasterError> {
        Fmu::load_with(path, &LoadOptions::default())
    }

    /// [`Fmu::load`] with these options. The first load of a process also removes the
    /// extraction directories of processes that are gone ([`remove_stale_extraction_dirs`]).
    pub fn load_with(path: &Path, options: &LoadOptions) -> Result<Fmu, MasterError> {
        static SWEEP: std::sync::Once = std::sync::Once::new();
        SWEEP.call_once(|| {
            remove_stale_extraction_dirs();
        });
        let directory = TempDir::new(EXTRACTION_PREFIX).map_err(|error| MasterError::Io {
            path: std::env::temp_dir(),
            action: format!("creating an extraction directory for {}", path.display()),
            error,
        })?;
        unzip::extract(path, directory.path(), &options.limits)?;

        let xml_path = directory.path().join("modelDescription.xml");
        let source = format!("{}!modelDescription.xml", path.display());
        let bytes = std::fs::read(&xml_path).map_err(|error| MasterError::Io {
            path: path.to_path_buf(),
            action: "reading modelDescription.xml from the FMU".into(),
            error,
        })?;
        let xml = String::from_utf8(bytes).map_err(|e| {
            let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            MasterError::ModelDescription {
                source: source.clone(),
                line,
                message: "not valid UTF-8".into(),
            }
        })?;
        let description = ModelDescription::parse(&xml, &source)?;

        let identifier = &description.model_identifier;
        if identifier.is_empty() || identifier.contains(['/', '\0']) || identifier.starts_with('.')
        {
            return Err(MasterError::Library {
                fmu: path.to_path_buf(),
                message: format!("modelIdentifier {identifier:?} is not a valid file name"),
            });
        }
        // FMI 2.0 and 3.0 name the platform folders differently.
        let platform = fsmc_fmi::binary_folder(
            description.version,
            fsmc_fmi::Arch::X86_64,
            fsmc_fmi::Os::Linux,
        )
        .expect("both versions name x86_64 Linux");
        let library_path = directory
            .path()
            .join("binaries")
            .join(platform)
            .join(format!("{identifier}.so"));
        if !library_path.is_file() {
            return Err(MasterError::Library {
                fmu: path.to_path_buf(),
                message: format!(
                    "the FMU has no binaries/{platform}/{identifier}.so (no Linux x86_64 binary for modelIdentifier {identifier:?}, FMI {})",
                    description.fmi_version
                ),
            });
        }
        // SAFETY: loading a shared library runs its initialisers; that is inherent to importing
        // an FMU, whose code the user chose to run. RTLD_NOW reports unresolved symbols here
        // rather than in the middle of a simulation; RTLD_LOCAL keeps the symbols of two FMUs
        // apart. The path is in our own fresh directory, so each load is a separate copy.
        #[cfg(unix)]
        let library = unsafe {
            libloading::os::unix::Library::open(
                Some(&library_path),
                libloading::os::unix::RTLD_NOW | libloading::os::unix::RTLD_LOCAL,
            )
        }
        .map(Library::from);
        // The master runs linux64 binaries; elsewhere it only has to compile, because the
        // FMU binary (this crate's cdylib) is cross-built for Windows and macOS too.
        // SAFETY: as above.
        #[cfg(not(unix))]
        let library = unsafe { Library::new(&library_path) };
        let library = library.map_err(|e| MasterError::Library {
            fmu: path.to_path_buf(),
            message: format!(
                "cannot load binaries/{platform}/{identifier}.so: {}",
                with_sources(&e)
            ),
        })?;
        let library_error = |message| MasterError::Library {
            fmu: path.to_path_buf(),
            message,
        };
        let api = if description.is_fmi3() {
            Api::Fmi3(fmi3_api::Functions::resolve(&library).map_err(library_error)?)
        } else {
            Api::Fmi2(fmi2_api::Functions::resolve(&library).map_err(library_error)?)
        };
        Ok(Fmu {
            api,
            _library: library,
            description,
            path: path.to_path_buf(),
            directory,
        })
    }

    /// The parsed `modelDescription.xml`.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// The path the FMU was loaded from (for an FMU inside an SSP: `System.ssp!resources/X.fmu`).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Names the FMU by `path` in messages from now on (an FMU unpacked from an SSP is named
    /// by the SSP and its place inside, not by a temporary file).
    pub(crate) fn set_path(&mut self, path: PathBuf) {
        self.path = path;
    }

    /// The directory the FMU was extracted into.
    pub fn directory(&self) -> &Path {
        self.directory.path()
    }

    /// `file:///abs/path/resources` of the extracted FMU.
    pub fn resource_uri(&self) -> String {
        file_uri(&self.directory.path().join("resources"))
    }

    /// `fmi2Instantiate` as Co-Simulation, not visible, or for FMI 3.0
    /// `fmi3InstantiateCoSimulation` (not visible, `eventModeUsed` and `earlyReturnAllowed`
    /// false, no intermediate variables or update callback). The FMU's log messages go to
    /// `log` as they arrive (only the last few stay in memory, to quote in errors); with
    /// [`LogLevel::Info`] the FMU is asked to log (`loggingOn`).
    pub fn instantiate(
        &self,
        instance_name: &str,
        log: Arc<LogOutput>,
    ) -> Result<InstanceHandle<'_>, MasterError> {
        let functions = match self.api {
            Api::Fmi3(functions) => return self.instantiate3(functions, instance_name, log),
            Api::Fmi2(functions) => functions,
        };
        let name = c_string(instance_name, "instance name", &self.path)?;
        let guid = c_string(&self.description.guid, "GUID", &self.path)?;
        let resources = c_string(&self.resource_uri(), "resource URI", &self.path)?;
        let logging_on = log.level() == LogLevel::Info;
        let environment = Box::new(LogEnvironment::new(log));
        let callbacks = Box::new(CallbackFunctions::new(&*environment));
        // SAFETY: fmi2Instantiate with valid NUL-terminated strings that live for the call, and
        // a callbacks struct and environment that are boxed in the returned `InstanceHandle` (or
        // dropped after the call if it fails), so they outlive the FMU instance.
        let component = unsafe {
            (functions.instantiate)(
                name.as_ptr(),
                fmi2_api::FMI2_CO_SIMULATION,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                fmi2_api::FMI2_FALSE,
                if logging_on {
                    fmi2_api::FMI2_TRUE
                } else {
                    fmi2_api::FMI2_FALSE
                },
            )
        };
        let Some(component) = NonNull::new(component) else {
            return Err(MasterError::Instantiate {
                fmu: self.path.clone(),
                instance: instance_name.to_string(),
                function: "fmi2Instantiate",
                log: environment.messages(),
            });
        };
        Ok(InstanceHandle {
            fmu: self,
            api: Api::Fmi2(functions),
            component,
            name: instance_name.to_string(),
            _callbacks: Some(callbacks),
            environment,
            warnings: 0,
            warnings_are_errors: false,
            fmi3: None,
        })
    }
}

/// An FMU state the FMU holds for one instance (`fmi2FMUstate`, `fmi3FMUState`): from
/// [`InstanceHandle::get_fmu_state`] or [`InstanceHandle::deserialize_fmu_state`], given back with
/// [`InstanceHandle::free_fmu_state`] (else the FMU frees it in `fmi2FreeInstance`). Only the
/// instance that made it accepts it.
#[derive(Debug)]
pub struct FmuState {
    pointer: NonNull<c_void>,
    /// The component it belongs to (compared, never dereferenced).
    owner: *mut c_void,
}

/// One FMU instance. Dropping it calls `fmi2FreeInstance` (`fmi3FreeInstance`).
///
/// The calls are named after FMI 2.0 and take the master's numbers of
/// [`ScalarVariable::value_reference`](crate::ScalarVariable::value_reference); for an FMI
/// 3.0 FMU they map onto the 3.0 calls: [`InstanceHandle::get_real`] / [`InstanceHandle::set_real`] to
/// `fmi3GetFloat64` / `fmi3SetFloat64` of the arrays the elements belong to (with `nValues`
/// the number of their elements; an array is always set whole, the elements not given keep
/// the values last set, at first their start values), the integer calls to `fmi3Get/SetInt32`
/// or, for Enumeration and Int64 variables, `fmi3Get/SetInt64`.
pub struct InstanceHandle<'a> {
    fmu: &'a Fmu,
    api: Api,
    component: NonNull<c_void>,
    name: String,
    // Both must outlive the component: Drop frees the component first, then these fields drop.
    _callbacks: Option<Box<CallbackFunctions>>,
    environment: Box<LogEnvironment>,
    /// How many calls returned fmi2Warning (fmi3Warning).
    warnings: u64,
    /// Whether fmi2Warning is treated as an error.
    warnings_are_errors: bool,
    /// What an FMI 3.0 instance needs beyond the function table.
    fmi3: Option<Box<fmu3::State>>,
}

impl std::fmt::Debug for InstanceHandle<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InstanceHandle")
            .field("fmu", &self.fmu.path)
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl InstanceHandle<'_> {
    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The FMU this is an instance of.
    pub fn fmu(&self) -> &Fmu {
        self.fmu
    }

    /// The FMU's most recent log messages (at most the last 20, preceded by a line saying
    /// how many earlier ones were not kept): every message went to the run's log output as
    /// it arrived.
    pub fn log_messages(&self) -> Vec<String> {
        self.environment.messages()
    }

    /// How many messages the FMU logged in all.
    pub fn log_count(&self) -> u64 {
        self.environment.total()
    }

    /// How many log messages this instance holds in memory (bounded whatever the FMU logs).
    pub fn retained_log_messages(&self) -> usize {
        self.environment.retained()
    }

    /// How many FMI calls returned fmi2Warning.
    pub fn warnings(&self) -> u64 {
        self.warnings
    }

    /// Treat fmi2Warning as an error (a strict host) instead of reporting it and going on.
    pub fn set_warnings_are_errors(&mut self, strict: bool) {
        self.warnings_are_errors = strict;
    }

    /// The run's log output.
    pub fn log_output(&self) -> &LogOutput {
        &self.environment.output
    }

    /// fmi2OK passes; fmi2Warning is reported on the log output (with the FMU's own
    /// message, which the FMU logged just before) and passes, unless warnings are errors;
    /// anything else is an error naming the function. The test for fmi2OK is inlined into
    /// every call; the rest is out of line.
    #[inline]
    fn check(
        &mut self,
        function: &'static str,
        status: fmi2_api::Status,
        context: impl FnOnce() -> String,
    ) -> Result<(), MasterError> {
        if status == fmi2_api::FMI2_OK {
            Ok(())
        } else {
            self.not_ok(function, status, context())
        }
    }

    #[cold]
    #[inline(never)]
    fn not_ok(
        &mut self,
        function: &'static str,
        status: fmi2_api::Status,
        context: String,
    ) -> Result<(), MasterError> {
        // fmi2Warning and fmi3Warning are both 1.
        if status == fmi2_api::FMI2_WARNING && !self.warnings_are_errors {
            self.warnings += 1;
            let warning = if function.starts_with("fmi3") {
                "fmi3Warning"
            } else {
                "fmi2Warning"
            };
            self.environment.output.write(
                LogLevel::Warning,
                &format!(
                    "warning: {}: instance {:?}: {function} returned {warning}{context}",
                    self.fmu.path.display(),
                    self.name
                ),
            );
            return Ok(());
        }
        Err(MasterError::Fmi {
            fmu: self.fmu.path.clone(),
            instance: self.name.clone(),
            function,
            status,
            context,
            log: self.log_messages(),
        })
    }

    /// Whether outputs may be read after inputs were set without a step in between, so that
    /// outputs with direct feedthrough can be seen at the same communication point. True for
    /// FMI 2.0; FMI 3.0 forbids it in Step Mode ("fmi3Get{VariableType} is not allowed after
    /// fmi3Set{VariableType} without calling fmi3DoStep in between"): such outputs are read
    /// at the next point.
    pub fn outputs_follow_inputs(&self) -> bool {
        self.fmi3.is_none()
    }

    fn component(&self) -> fmi2_api::Component {
        self.component.as_ptr()
    }

    /// `fmi2SetupExperiment` without tolerance; `stop` = None means stopTimeDefined = false.
    /// FMI 3.0 has no such call: the times are passed at `fmi3EnterInitializationMode`.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), MasterError> {
        let functions = match self.api {
            Api::Fmi2(functions) => functions,
            Api::Fmi3(_) => return self.setup_experiment3(start, stop),
        };
        // SAFETY: a live component of this library; plain values only.
        let status = unsafe {
            (functions.setup_experiment)(
                self.component(),
                fmi2_api::FMI2_FALSE,
                0.0,
                start,
                if stop.is_some() {
                    fmi2_api::FMI2_TRUE
                } else {
                    fmi2_api::FMI2_FALSE
                },
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", status, || {
            format!(" (start={start})")
        })
    }

    /// `fmi2EnterInitializationMode`; for FMI 3.0 `fmi3EnterInitializationMode` with the
    /// times of [`InstanceHandle::setup_experiment`] (start 0, no stop time without it).
    pub fn enter_initialization_mode(&mut self) -> Result<(), MasterError> {
        let functions = match self.api {
            Api::Fmi2(functions) => functions,
            Api::Fmi3(_) => return self.enter_initialization_mode3(),
        };
        // SAFETY: a live component of this library.
        let status = unsafe { (functions.enter_initialization_mode)(self.component()) };
        self.check("fmi2EnterInitializationMode", status, String::new)
    }

    /// `fmi2ExitInitializationMode`
    pub fn exit_initialization_mode(&mut self) -> Result<(), MasterError> {
        let functions = match self.api {
            Api::Fmi2(functions) => functions,
            Api::Fmi3(_) => return self.exit_initialization_mode3(),
        };
        // SAFETY: a live component of this library.
        let status = unsafe { (functions.exit_initialization_mode)(self.component()) };
        self.check("fmi2ExitInitializationMode", status, String::new)
    }

    fn missing(&self, function: &str) -> MasterError {
        MasterError::Variable {
            origin: format!("{}: instance {:?}", self.fmu.path.display(), self.name),
            variable: function.to_string(),
            message: format!("the FMU's library does not export {function}"),
        }
    }

    #[inline]
    fn check_lengths(&self, function: &str, vrs: usize, values: usize) -> Result<(), MasterError> {
        if vrs == values {
            Ok(())
        } else {
            Err(self.length_mismatch(function, vrs, values))
        }
    }

    #[cold]
    fn length_mismatch(&self, function: &str, vrs: usize, values: usize) -> MasterError {
        MasterError::Variable {
            origin: format!("{}: instance {:?}", self.fmu.path.display(), self.name),
            variable: format!("{vrs} value references"),
            message: format!("{function} was given {values} values for {vrs} value references"),
        }
    }

    /// An `fmi2Get*` call: `values[k]` receives the value of `vrs[k]`.
    #[inline]
    fn get2<T>(
        &mut self,
        function: &'static str,
        entry: Option<fmi2_api::Getter<T>>,
        vrs: &[u32],
        values: &mut [T],
    ) -> Result<(), MasterError> {
        self.check_lengths(function, vrs.len(), values.len())?;
        let entry = entry.ok_or_else(|| self.missing(function))?;
        // SAFETY: both arrays have `vrs.len()` elements and live for the call; the FMU writes
        // only `vrs.len()` values; `T` is the C type of `entry`'s values (fmi2.rs).
        let status = unsafe {
            entry(
                self.component(),
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check(function, status, move || {
            format!(" for value references {vrs:?}")
        })
    }

    /// An `fmi2Set*` call: `vrs[k]` takes `values[k]`.
    #[inline]
    fn set2<T>(
        &mut self,
        function: &'static str,
        entry: Option<fmi2_api::Setter<T>>,
        vrs: &[u32],
        values: &[T],
    ) -> Result<(), MasterError> {
        self.check_lengths(function, vrs.len(), values.len())?;
        let entry = entry.ok_or_else(|| self.missing(function))?;
        // SAFETY: both arrays have `vrs.len()` elements and live for the call; `T` is the C
        // type of `entry`'s values (fmi2.rs).
        let status = unsafe { entry(self.component(), vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check(function, status, move || {
            format!(" for value references {vrs:?}")
        })
    }

    /// `fmi2SetReal`; for FMI 3.0 `fmi3SetFloat64`
    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), MasterError> {
        match self.api {
            Api::Fmi2(f) => self.set2("fmi2SetReal", Some(f.set_real), vrs, values),
            Api::Fmi3(_) => self.set_real3(vrs, values),
        }
    }

    /// `fmi2GetReal`; for FMI 3.0 `fmi3GetFloat64`
    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), MasterError> {
        match self.api {
            Api::Fmi2(f) => self.get2("fmi2GetReal", Some(f.get_real), vrs, values),
            Api::Fmi3(_) => self.get_real3(vrs, values),
        }
    }

    /// `fmi2SetInteger` (also for Enumeration variables); for FMI 3.0 `fmi3SetInt32`, and
    /// `fmi3SetInt64` for Enumeration variables
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), MasterError> {
        match self.api {
            Api::Fmi2(f) => self.set2("fmi2SetInteger", f.set_integer, vrs, values),
            Api::Fmi3(_) => self.set_integer3(vrs, values),
        }
    }

    /// `fmi2GetInteger` (also for Enumeration variables); for FMI 3.0 `fmi3GetInt32`, and
    /// `fmi3GetInt64` for Enumeration variables
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), MasterError> {
        match self.api {
            Api::Fmi2(f) => self.get2("fmi2GetInteger", f.get_integer, vrs, values),
            Api::Fmi3(_) => self.get_integer3(vrs, values),
        }
    }

    /// `fmi2SetBoolean` (fmi2Boolean is a C int: 0 false, anything else true); for FMI 3.0
    /// `fmi3SetBoolean` (C99 `bool`), a scalar or a whole array at a time
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), MasterError> {
        match self.api {
            Api::Fmi2(f) => self.set2("fmi2SetBoolean", f.set_boolean, vrs, values),
            Api::Fmi3(_) => self.set_boolean3(vrs, values),
        }
    }

    /// `fmi2GetBoolean` (fmi2Boolean is a C int: 0 false, anything else true); for FMI 3.0
    /// `fmi3GetBoolean` (C99 `bool`, given as 0 and 1)
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), MasterError> {
        match self.api {
            Api::Fmi2(f) => self.get2("fmi2GetBoolean", f.get_boolean, vrs, values),
            Api::Fmi3(_) => self.get_boolean3(vrs, values),
        }
    }

    /// `fmi3SetInt64` of Int64 variables (FMI 3.0 only: FMI 2.0 has no 64-bit integers)
    pub fn set_int64(&mut self, vrs: &[u32], values: &[i64]) -> Result<(), MasterError> {
        match self.api {
            Api::Fmi2(_) => Err(self.no_int64("fmi3SetInt64")),
            Api::Fmi3(_) => self.set_int64_3(vrs, values),
        }
    }

    /// `fmi3GetInt64` of Int64 variables (FMI 3.0 only)
    pub fn get_int64(&mut self, vrs: &[u32], values: &mut [i64]) -> Result<(), MasterError> {
        match self.api {
            Api::Fmi2(_) => Err(self.no_int64("fmi3GetInt64")),
            Api::Fmi3(_) => self.get_int64_3(vrs, values),
        }
    }

    #[cold]
    fn no_int64(&self, function: &str) -> MasterError {
        MasterError::Variable {
            origin: format!("{}: instance {:?}", self.fmu.path.display(), self.name),
            variable: function.to_string(),
            message: "an FMI 2.0 FMU has no Int64 variables".into(),
        }
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = fmi2True)`; for FMI 3.0
    /// `fmi3DoStep` with the same arguments, whose out-flags must say the step was taken
    /// whole: `eventHandlingNeeded` (the master does not use Event Mode), `terminateSimulation`
    /// and `earlyReturn` are errors, as is a `lastSuccessfulTime` other than `t + h`.
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), MasterError> {
        let functions = match self.api {
            Api::Fmi2(functions) => functions,
            Api::Fmi3(_) => return self.do_step3(t, h),
        };
        // SAFETY: a live component of this library; plain values only.
        let status = unsafe { (functions.do_step)(self.component(), t, h, fmi2_api::FMI2_TRUE) };
        self.check("fmi2DoStep", status, move || {
            format!(" at t={t} (step {h})")
        })
    }

    /// `fmi2Terminate`
    pub fn terminate(&mut self) -> Result<(), MasterError> {
        let functions = match self.api {
            Api::Fmi2(functions) => functions,
            Api::Fmi3(_) => return self.terminate3(),
        };
        // SAFETY: a live component of this library.
        let status = unsafe { (functions.terminate)(self.component()) };
        self.check("fmi2Terminate", status, String::new)
    }

    /// The FMU-state functions for `call`, if the model description declares the capability
    /// (and the library exports them): the function table and the C name of `call`; else an
    /// error naming the FMU, the function and the attribute.
    fn state_functions(
        &self,
        call: StateCall,
    ) -> Result<(fmi2_api::StateFunctions, &'static str), MasterError> {
        let (exported, names, spelling) = match self.api {
            Api::Fmi2(f) => (f.states, &fmi2_api::FMI2_STATE_NAMES, "FMUstate"),
            Api::Fmi3(f) => (f.states, &fmi2_api::FMI3_STATE_NAMES, "FMUState"),
        };
        let function = names[call as usize];
        let refuse = |reason: String| MasterError::Library {
            fmu: self.fmu.path.clone(),
            message: format!("instance {:?}: {function}: {reason}", self.name),
        };
        let description = &self.fmu.description;
        let serializing = matches!(
            call,
            StateCall::SerializedSize | StateCall::Serialize | StateCall::Deserialize
        );
        let (declared, attribute) = if serializing {
            (
                description.can_get_and_set_fmu_state && description.can_serialize_fmu_state,
                format!("canGetAndSet{spelling} and canSerialize{spelling}"),
            )
        } else {
            (
                description.can_get_and_set_fmu_state,
                format!("canGetAndSet{spelling}"),
            )
        };
        if !declared {
            return Err(refuse(format!(
                "the FMU does not declare {attribute}=\"true\" in its modelDescription.xml, so the master cannot save and restore its state"
            )));
        }
        let functions = exported.ok_or_else(|| {
            refuse(format!(
                "the model description declares FMU states, but the FMU's library does not export all of {} ... {}",
                names[0], names[5]
            ))
        })?;
        Ok((functions, function))
    }

    fn check_owner(&self, function: &'static str, state: &FmuState) -> Result<(), MasterError> {
        if state.owner == self.component() {
            Ok(())
        } else {
            Err(MasterError::Variable {
                origin: format!("{}: instance {:?}", self.fmu.path.display(), self.name),
                variable: "FMU state".into(),
                message: format!("{function}: the FMU state was made by another instance"),
            })
        }
    }

    /// `fmi2GetFMUstate` (`fmi3GetFMUState`): a new FMU state holding the instance's current
    /// state.
    pub fn get_fmu_state(&mut self) -> Result<FmuState, MasterError> {
        let (functions, function) = self.state_functions(StateCall::Get)?;
        let mut pointer: fmi2_api::FmuStatePointer = std::ptr::null_mut();
        // SAFETY: a live component of this library; a valid out-pointer, NULL on entry (the
        // FMU then allocates a new state).
        let status = unsafe { (functions.get)(self.component(), &mut pointer) };
        self.check(function, status, String::new)?;
        self.owned_state(function, pointer)
    }

    fn owned_state(
        &self,
        function: &'static str,
        pointer: fmi2_api::FmuStatePointer,
    ) -> Result<FmuState, MasterError> {
        let Some(pointer) = NonNull::new(pointer) else {
            return Err(MasterError::Variable {
                origin: format!("{}: instance {:?}", self.fmu.path.display(), self.name),
                variable: "FMU state".into(),
                message: format!("{function} returned OK but no FMU state (NULL)"),
            });
        };
        Ok(FmuState {
            pointer,
            owner: self.component(),
        })
    }

    /// `fmi2SetFMUstate` (`fmi3SetFMUState`): the instance takes the state `state` holds.
    pub fn set_fmu_state(&mut self, state: &FmuState) -> Result<(), MasterError> {
        let (functions, function) = self.state_functions(StateCall::Set)?;
        self.check_owner(function, state)?;
        // SAFETY: a live component of this library and a state it made (checked above).
        let status = unsafe { (functions.set)(self.component(), state.pointer.as_ptr()) };
        self.check(function, status, String::new)
    }

    /// `fmi2FreeFMUstate` (`fmi3FreeFMUState`)
    pub fn free_fmu_state(&mut self, state: FmuState) -> Result<(), MasterError> {
        let (functions, function) = self.state_functions(StateCall::Free)?;
        self.check_owner(function, &state)?;
        let mut pointer = state.pointer.as_ptr();
        // SAFETY: a live component of this library and a state it made, given back once
        // (`state` is consumed).
        let status = unsafe { (functions.free)(self.component(), &mut pointer) };
        self.check(function, status, String::new)
    }

    /// `fmi2SerializedFMUstateSize` (`fmi3SerializedFMUStateSize`)
    pub fn serialized_fmu_state_size(&mut self, state: &FmuState) -> Result<usize, MasterError> {
        let (functions, function) = self.state_functions(StateCall::SerializedSize)?;
        self.check_owner(function, state)?;
        let mut size = 0usize;
        // SAFETY: a live component, its own state, a valid out-pointer.
        let status = unsafe {
            (functions.serialized_size)(self.component(), state.pointer.as_ptr(), &mut size)
        };
        self.check(function, status, String::new)?;
        Ok(size)
    }

    /// `fmi2SerializedFMUstateSize` and `fmi2SerializeFMUstate` (FMI 3.0: `...FMUState`): the
    /// state as bytes, which [`InstanceHandle::deserialize_fmu_state`] of any instance of the
    /// same FMU (in this process or another) turns back into a state.
    pub fn serialize_fmu_state(&mut self, state: &FmuState) -> Result<Vec<u8>, MasterError> {
        let size = self.serialized_fmu_state_size(state)?;
        let (functions, function) = self.state_functions(StateCall::Serialize)?;
        let mut bytes = vec![0u8; size];
        // SAFETY: a live component, its own state, a buffer of `size` bytes.
        let status = unsafe {
            (functions.serialize)(
                self.component(),
                state.pointer.as_ptr(),
                bytes.as_mut_ptr(),
                size,
            )
        };
        self.check(function, status, || format!(" ({size} bytes)"))?;
        Ok(bytes)
    }

    /// `fmi2DeSerializeFMUstate` (`fmi3DeserializeFMUState`): a new FMU state from bytes of
    /// [`InstanceHandle::serialize_fmu_state`].
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuState, MasterError> {
        let (functions, function) = self.state_functions(StateCall::Deserialize)?;
        let mut pointer: fmi2_api::FmuStatePointer = std::ptr::null_mut();
        // SAFETY: a live component, a buffer of `bytes.len()` bytes, a valid out-pointer.
        let status = unsafe {
            (functions.deserialize)(self.component(), bytes.as_ptr(), bytes.len(), &mut pointer)
        };
        let size = bytes.len();
        self.check(function, status, || format!(" ({size} bytes)"))?;
        self.owned_state(function, pointer)
    }

    /// The instance's current state as bytes (get, serialize, free).
    pub fn save_state(&mut self) -> Result<Vec<u8>, MasterError> {
        let state = self.get_fmu_state()?;
        let bytes = self.serialize_fmu_state(&state);
        self.free_fmu_state(state)?;
        bytes
    }

    /// Puts the instance into the state of bytes from [`InstanceHandle::save_state`] (deserialize,
    /// set, free).
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<(), MasterError> {
        let state = self.deserialize_fmu_state(bytes)?;
        let set = self.set_fmu_state(&state);
        self.free_fmu_state(state)?;
        set
    }

    /// `fmi2Reset`
    pub fn reset(&mut self) -> Result<(), MasterError> {
        let functions = match self.api {
            Api::Fmi2(functions) => functions,
            Api::Fmi3(_) => return self.reset3(),
        };
        // SAFETY: a live component of this library.
        let status = unsafe { (functions.reset)(self.component()) };
        self.check("fmi2Reset", status, String::new)
    }
}

impl Drop for InstanceHandle<'_> {
    fn drop(&mut self) {
        // SAFETY: the component came from this library's fmi2Instantiate
        // (fmi3InstantiateCoSimulation) and is freed exactly once, here; the callbacks and
        // environment it may use are dropped only afterwards.
        unsafe {
            match self.api {
                Api::Fmi2(functions) => (functions.free_instance)(self.component()),
                Api::Fmi3(functions) => (functions.free_instance)(self.component()),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_encodes() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/résources")),
            "file:///tmp/a%20b/r%C3%A9sources"
        );
        assert_eq!(
            file_uri(Path::new("/tmp/fsmc-fmu-1/resources")),
            "file:///tmp/fsmc-fmu-1/resources"
        );
    }
}
