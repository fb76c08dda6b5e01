//! The `extern "C"` shell: the 34 functions of the FMI 2.0 common and Co-Simulation API.
//! The only file of the FMI layer with `unsafe`: every pointer and length is checked here,
//! every entry point catches panics, and the safe [`Instance`] does the rest. The entry
//! points are generic over the [`Model`]; [`export_fmu!`] instantiates them for one model type
//! as the `#[no_mangle]` functions, in the crate that builds the FMU binary (`crates/fmu`).
//! That binary has one more FFI shell, the direct C API (`crates/capi`).
// The safety contract of every function here is the FMI 2.0 standard's, not repeated per item.
#![allow(clippy::missing_safety_doc)]

use super::fmu_state::{Snapshot, fnv1a};
use super::instance::{Function, Instance, LOG_CATEGORIES, LogSink, Status, StatusKind};
use super::model::{Model, ModelFactory};
use super::uri::resource_dir;
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

pub type Fmi2Component = *mut c_void;
pub type Fmi2ComponentEnvironment = *mut c_void;
pub type Fmi2FmuState = *mut c_void;
pub type Fmi2ValueReference = u32;
pub type Fmi2Real = f64;
pub type Fmi2Integer = c_int;
pub type Fmi2Boolean = c_int;
pub type Fmi2Char = c_char;
pub type Fmi2String = *const Fmi2Char;
pub type Fmi2Byte = c_char;
// The standard declares the next three as C enums without negative enumerators. GCC and
// Clang give such an enum the type `unsigned int` (bindgen reads fmi2FunctionTypes.h that way,
// see tests/abi), so they are `c_uint` here: the signatures are then exactly the official ones.
/// `fmi2Status`: 0 = OK, 1 = Warning, 2 = Discard, 3 = Error, 4 = Fatal, 5 = Pending.
pub type Fmi2Status = c_uint;
/// `fmi2Type`: 0 = ModelExchange, 1 = CoSimulation.
pub type Fmi2Type = c_uint;
/// `fmi2StatusKind`: 0 = DoStepStatus, 1 = PendingStatus, 2 = LastSuccessfulTime, 3 = Terminated.
pub type Fmi2StatusKind = c_uint;

pub const FMI2_TRUE: Fmi2Boolean = 1;
pub const FMI2_FALSE: Fmi2Boolean = 0;
const FMI2_COSIMULATION: Fmi2Type = 1;

pub type Fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        env: Fmi2ComponentEnvironment,
        instance_name: Fmi2String,
        status: Fmi2Status,
        category: Fmi2String,
        message: Fmi2String,
        ...
    ),
>;
pub type Fmi2CallbackAllocateMemory =
    Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
pub type Fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
pub type Fmi2StepFinished =
    Option<unsafe extern "C" fn(env: Fmi2ComponentEnvironment, status: Fmi2Status)>;

/// `fmi2CallbackFunctions`
#[repr(C)]
pub struct Fmi2CallbackFunctions {
    pub logger: Fmi2CallbackLogger,
    pub allocate_memory: Fmi2CallbackAllocateMemory,
    pub free_memory: Fmi2CallbackFreeMemory,
    pub step_finished: Fmi2StepFinished,
    pub component_environment: Fmi2ComponentEnvironment,
}

/// The instances of this binary, over the model type the FMU crate names.
type FmuInstance<M> = Instance<M>;

/// Tells a live component from a stray pointer (and from a freed one, most of the time).
const MAGIC: u64 = 0x464d_4932_4653_4d43; // "FMI2FSMC"

// `repr(C)`: the magic number is the first word, the only one read before it is checked
// (Rust's own layout may place it after the instance, past the end of a smaller stray block).
#[repr(C)]
struct Component<M: Model> {
    magic: u64,
    instance: FmuInstance<M>,
    /// FNV-1a of the GUID: ties serialized FMU states to this FMU.
    fingerprint: u64,
    fmu_states: FmuStates<Snapshot>,
}

/// Tells our FMU states from other pointers (checked after the owner list).
const STATE_MAGIC: u64 = 0x5354_4154_4653_4d43; // "STATFSMC"

/// One FMU state handed to the host: a boxed snapshot behind a magic number.
pub(crate) struct FmuState<S> {
    magic: u64,
    snapshot: S,
}

/// The FMU states an instance handed out (`fmi2GetFMUstate`, `fmi2DeSerializeFMUstate`, and
/// their FMI 3.0 twins) and that were not freed yet. A pointer from the host is only
/// dereferenced if it is in this list, so a foreign, stale or garbage pointer is refused
/// without being touched.
pub(crate) struct FmuStates<S> {
    live: Vec<*mut FmuState<S>>,
    /// Tells this version's states from other pointers.
    magic: u64,
    /// The standard's word in messages: `FMUstate` (2.0) or `FMUState` (3.0).
    word: &'static str,
}

impl<S> FmuStates<S> {
    pub(crate) fn new(magic: u64, word: &'static str) -> Self {
        FmuStates {
            live: Vec::new(),
            magic,
            word,
        }
    }

    /// The snapshot behind `ptr`, if this instance handed it out and has not freed it.
    pub(crate) fn get(&self, ptr: *mut c_void) -> Result<&S, String> {
        let word = self.word;
        let ptr = ptr as *mut FmuState<S>;
        if ptr.is_null() {
            return Err(format!("{word} is NULL"));
        }
        if !self.live.contains(&ptr) {
            return Err(format!(
                "{word} {ptr:p} was not created by this instance or was already freed"
            ));
        }
        // SAFETY: in the list, so it is a live Box<FmuState> this instance created.
        let state = unsafe { &*ptr };
        if state.magic != self.magic {
            return Err(format!("{word} {ptr:p} is corrupted"));
        }
        Ok(&state.snapshot)
    }

    /// Stores `snapshot` in `*out`: a new FMU state if `*out` is NULL, else the existing one
    /// of this instance is overwritten (as the standard allows).
    pub(crate) fn store(&mut self, out: &mut *mut c_void, snapshot: S) -> Result<(), String> {
        if out.is_null() {
            let ptr = Box::into_raw(Box::new(FmuState {
                magic: self.magic,
                snapshot,
            }));
            self.live.push(ptr);
            *out = ptr as *mut c_void;
            return Ok(());
        }
        self.get(*out)?;
        // SAFETY: validated just above: a live box of this instance.
        unsafe { (*(*out as *mut FmuState<S>)).snapshot = snapshot };
        Ok(())
    }

    pub(crate) fn free(&mut self, ptr: *mut c_void) -> Result<(), String> {
        self.get(ptr)?;
        let ptr = ptr as *mut FmuState<S>;
        self.live.retain(|p| *p != ptr);
        // SAFETY: validated, and removed from the list, so it is freed exactly once.
        let mut boxed = unsafe { Box::from_raw(ptr) };
        boxed.magic = 0;
        drop(boxed);
        Ok(())
    }
}

impl<S> Drop for FmuStates<S> {
    fn drop(&mut self) {
        for ptr in self.live.drain(..) {
            // SAFETY: every pointer in the list is a live box this instance created.
            drop(unsafe { Box::from_raw(ptr) });
        }
    }
}

/// Sends messages to the host's logger with a copy of the instance name. The message is
/// formatted here and passed as the format string with `%` doubled, so printf-style hosts
/// print it as is.
struct HostLogger {
    logger: Fmi2CallbackLogger,
    environment: Fmi2ComponentEnvironment,
    instance_name: CString,
    /// One NUL-terminated copy per declared category.
    categories: Vec<CString>,
}

impl HostLogger {
    fn new(functions: &Fmi2CallbackFunctions, instance_name: &str) -> HostLogger {
        HostLogger {
            logger: functions.logger,
            environment: functions.component_environment,
            instance_name: to_c_string(instance_name),
            categories: LOG_CATEGORIES.iter().map(|(c, _)| to_c_string(c)).collect(),
        }
    }
}

fn to_c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

impl LogSink for HostLogger {
    fn log(&mut self, status: Status, category: &'static str, message: &str) {
        let Some(logger) = self.logger else { return };
        let index = LOG_CATEGORIES
            .iter()
            .position(|(c, _)| *c == category)
            .unwrap_or(2);
        let text = to_c_string(&message.replace('%', "%%"));
        // SAFETY: the host gave us this logger for the instance's lifetime; every string is a
        // valid NUL-terminated copy that outlives the call; no variadic arguments are passed,
        // and the message contains no conversion specifications.
        unsafe {
            logger(
                self.environment,
                self.instance_name.as_ptr(),
                status as Fmi2Status,
                self.categories[index].as_ptr(),
                text.as_ptr(),
            )
        }
    }
}

pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

/// Whether `addr` is a non-NULL multiple of `align` (a power of two), in one comparison
/// (the two tests compile to flag arithmetic, five instructions): `addr − align` rotated
/// right by `log2(align)` is below `usize::MAX >> log2(align)` exactly then. A multiple
/// `m · align` becomes `m − 1`; NULL becomes that bound; a misaligned address carries its
/// low bits to the top.
#[inline(always)]
pub(crate) const fn non_null_aligned(addr: usize, align: usize) -> bool {
    let k = align.trailing_zeros();
    addr.wrapping_sub(align).rotate_right(k) < usize::MAX >> k
}

/// The component behind `c`, if `c` is one of ours.
#[inline(always)]
unsafe fn component<'a, M: Model>(c: Fmi2Component) -> Option<&'a mut Component<M>> {
    if !non_null_aligned(c as usize, std::mem::align_of::<Component<M>>()) {
        return None;
    }
    // SAFETY: non-NULL and aligned; the host promises it came from fmi2Instantiate and
    // was not freed. The magic number catches some violations of that promise.
    let comp = unsafe { &mut *(c as *mut Component<M>) };
    (comp.magic == MAGIC).then_some(comp)
}

/// The common prologue: a valid component, panics caught and turned into fmi2Error.
#[inline(always)]
unsafe fn with_instance<M: Model>(
    c: Fmi2Component,
    function: Function,
    body: impl FnOnce(&mut FmuInstance<M>) -> Status,
) -> Fmi2Status {
    // SAFETY: forwarded contract of `component`.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return Status::Error as Fmi2Status;
    };
    match catch_unwind(AssertUnwindSafe(|| body(&mut comp.instance))) {
        Ok(status) => status as Fmi2Status,
        Err(payload) => after_panic(&mut comp.instance, function, payload),
    }
}

/// A panic inside `function`: logged, and the instance is unusable until reset.
#[cold]
#[inline(never)]
fn after_panic<M: Model>(
    instance: &mut FmuInstance<M>,
    function: Function,
    payload: Box<dyn std::any::Any + Send>,
) -> Fmi2Status {
    let message = panic_message(payload.as_ref());
    let _ = catch_unwind(AssertUnwindSafe(|| instance.poison(function, &message)));
    Status::Error as Fmi2Status
}

/// Like [`with_instance`], with the whole component (for the FMU-state functions).
unsafe fn with_component<M: Model>(
    c: Fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Component<M>) -> Status,
) -> Fmi2Status {
    // SAFETY: forwarded contract of `component`.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return Status::Error as Fmi2Status;
    };
    let comp_ptr: *mut Component<M> = comp;
    // SAFETY: `comp_ptr` is the live component; the closure's borrow ends before the handler
    // below uses it again.
    match catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *comp_ptr }))) {
        Ok(status) => status as Fmi2Status,
        // SAFETY: as above; the closure has ended.
        Err(payload) => after_panic(unsafe { &mut (*comp_ptr).instance }, function, payload),
    }
}

/// What is wrong with a C array the host passed.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ArrayFault {
    Null,
    Misaligned,
    TooLong,
}

impl ArrayFault {
    /// The fault itself, through a cold call: the branches that make one are then laid out
    /// off the usual path.
    #[cold]
    #[inline(never)]
    fn cold(self) -> ArrayFault {
        self
    }

    #[cold]
    #[inline(never)]
    pub(crate) fn message(self, what: &str, len: usize) -> String {
        match self {
            ArrayFault::Null => format!("{what} is NULL but its length is {len}"),
            ArrayFault::Misaligned => format!("{what} is not aligned"),
            ArrayFault::TooLong => format!("{what}: length {len} is too large"),
        }
    }
}

/// A C array as a slice: NULL is only accepted for length 0. Inlined, and the fault is a
/// small value (its message is built on the cold path): this runs twice in every
/// fmi2GetReal/fmi2SetReal.
#[inline(always)]
pub(crate) unsafe fn array<'a, T>(ptr: *const T, len: usize) -> Result<&'a [T], ArrayFault> {
    if len == 0 {
        return Ok(&[]);
    }
    // The faults go through a cold call, so that the usual call falls through the tests.
    if ptr.is_null() {
        Err(ArrayFault::Null.cold())
    } else if (ptr as usize) % std::mem::align_of::<T>() != 0 {
        Err(ArrayFault::Misaligned.cold())
    } else if len > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        Err(ArrayFault::TooLong.cold())
    } else {
        // SAFETY: non-NULL, aligned, size in range; the host promises `len` valid elements.
        Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
    }
}

#[inline(always)]
pub(crate) unsafe fn array_mut<'a, T>(ptr: *mut T, len: usize) -> Result<&'a mut [T], ArrayFault> {
    // SAFETY: same checks as `array`; the host promises the memory is writable.
    unsafe { array(ptr as *const T, len) }
        .map(|s| unsafe { std::slice::from_raw_parts_mut(s.as_ptr() as *mut T, s.len()) })
}

/// [`array`] with the fault as a message naming the argument (for the calls off the hot path).
pub(crate) unsafe fn slice<'a, T>(
    ptr: *const T,
    len: usize,
    what: &str,
) -> Result<&'a [T], String> {
    // SAFETY: forwarded contract of `array`.
    unsafe { array(ptr, len) }.map_err(|fault| fault.message(what, len))
}

pub(crate) unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    len: usize,
    what: &str,
) -> Result<&'a mut [T], String> {
    // SAFETY: forwarded contract of `array_mut`.
    unsafe { array_mut(ptr, len) }.map_err(|fault| fault.message(what, len))
}

/// A Get/Set call whose array `what` (of length `nvr`) is unusable.
#[cold]
#[inline(never)]
fn refuse_array<M: Model>(
    inst: &mut FmuInstance<M>,
    function: Function,
    what: &str,
    fault: ArrayFault,
    nvr: usize,
) -> Status {
    let message = fault.message(what, nvr);
    inst.call(function, |_| Err(message))
}

/// The `vr` and `value` arrays of a Get/Set call, each checked by `array`/`array_mut`, or
/// the refusal of the call, from the first one that is unusable.
macro_rules! get_set_arrays {
    ($inst:expr, $f:expr, $vr:expr, $nvr:expr, $value:expr, $check_value:ident) => {{
        let vr = match array($vr, $nvr) {
            Ok(vr) => vr,
            Err(fault) => return refuse_array($inst, $f, "vr", fault, $nvr),
        };
        match $check_value($value, $nvr) {
            Ok(value) => (vr, value),
            Err(fault) => return refuse_array($inst, $f, "value", fault, $nvr),
        }
    }};
}

pub(crate) unsafe fn c_str<'a>(ptr: Fmi2String, what: &str) -> Result<&'a str, String> {
    if ptr.is_null() {
        return Err(format!("{what} is NULL"));
    }
    // SAFETY: non-NULL; the host promises a NUL-terminated string.
    unsafe { CStr::from_ptr(ptr) }
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

#[inline(always)]
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

#[inline(always)]
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// The arguments of `fmi2Instantiate`, and the factory of the model type.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub unsafe fn instantiate<M: Model>(
    factory: ModelFactory<M>,
    instance_name: Fmi2String,
    fmu_type: Fmi2Type,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: NULL-checked; the host promises a valid struct for the instance's lifetime.
        let functions = unsafe { functions.as_ref() };
        // SAFETY: each string is NULL-checked inside c_str.
        let name = unsafe { c_str(instance_name, "instanceName") }.unwrap_or("(unnamed)");
        let fail = |message: String| {
            if let Some(functions) = functions {
                HostLogger::new(functions, name).log(
                    Status::Error,
                    "logStatusError",
                    &format!("fmi2Instantiate: {message}"),
                );
            }
            std::ptr::null_mut()
        };
        let Some(functions) = functions else {
            return std::ptr::null_mut();
        };
        if instance_name.is_null() {
            return fail("instanceName is NULL".into());
        }
        if fmu_type != FMI2_COSIMULATION {
            return fail(format!(
                "fmuType {fmu_type} is not supported: this FMU implements Co-Simulation (1) only"
            ));
        }
        // SAFETY: NULL-checked inside c_str.
        let guid = match unsafe { c_str(fmu_guid, "fmuGUID") } {
            Ok(g) => g,
            Err(e) => return fail(e),
        };
        let resources = if fmu_resource_location.is_null() {
            None
        } else {
            // SAFETY: non-NULL, checked inside c_str.
            let uri = match unsafe { c_str(fmu_resource_location, "fmuResourceLocation") } {
                Ok(u) => u,
                Err(e) => return fail(e),
            };
            match resource_dir(uri) {
                Ok(dir) => Some(dir),
                Err(e) => return fail(e),
            }
        };
        let model = match factory(guid, resources.as_deref()) {
            Ok(m) => m,
            Err(e) => return fail(e),
        };
        let sink = Box::new(HostLogger::new(functions, name));
        let instance = Instance::new(name, model, sink, logging_on != FMI2_FALSE);
        Box::into_raw(Box::new(Component {
            magic: MAGIC,
            instance,
            fingerprint: fnv1a(guid.as_bytes()),
            fmu_states: FmuStates::new(STATE_MAGIC, "FMUstate"),
        })) as Fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

#[inline(always)]
pub unsafe fn free_instance<M: Model>(c: Fmi2Component) {
    // SAFETY: validated by `component`; after the check we own the box fmi2Instantiate leaked.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return;
    };
    let state = comp.instance.state();
    if Function::FreeInstance.allowed_states() & state as u16 == 0 {
        comp.instance.log_error(
            Function::FreeInstance,
            &format!("illegal call in state {}", state.name()),
        );
        return;
    }
    comp.magic = 0;
    // SAFETY: `c` was produced by Box::into_raw in fmi2Instantiate and is freed once (magic reset).
    let boxed = unsafe { Box::from_raw(c as *mut Component<M>) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}

#[inline(always)]
pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n_categories: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    let f = Function::SetDebugLogging;
    // SAFETY: pointers are checked in `slice` and `c_str`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let parsed = slice(categories, n_categories, "categories").and_then(|list| {
                list.iter()
                    .map(|p| c_str(*p, "category").map(str::to_owned))
                    .collect::<Result<Vec<_>, _>>()
            });
            match parsed {
                Ok(list) => {
                    let refs: Vec<&str> = list.iter().map(String::as_str).collect();
                    inst.set_debug_logging(logging_on != FMI2_FALSE, &refs)
                }
                // Only the logging settings are concerned: refused, the instance unchanged.
                Err(e) => inst.call(f, |inst| Ok(inst.refuse(f, &e))),
            }
        })
    }
}

#[inline(always)]
pub unsafe fn setup_experiment<M: Model>(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2Status {
    // SAFETY: no pointers besides the component.
    unsafe {
        with_instance::<M>(c, Function::SetupExperiment, |inst| {
            inst.setup_experiment(
                (tolerance_defined != FMI2_FALSE).then_some(tolerance),
                start_time,
                (stop_time_defined != FMI2_FALSE).then_some(stop_time),
            )
        })
    }
}

#[inline(always)]
pub unsafe fn enter_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: no pointers besides the component.
    unsafe {
        with_instance::<M>(
            c,
            Function::EnterInitializationMode,
            Instance::enter_initialization_mode,
        )
    }
}

#[inline(always)]
pub unsafe fn exit_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: no pointers besides the component.
    unsafe {
        with_instance::<M>(
            c,
            Function::ExitInitializationMode,
            Instance::exit_initialization_mode,
        )
    }
}

#[inline(always)]
pub unsafe fn terminate<M: Model>(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: no pointers besides the component.
    unsafe { with_instance::<M>(c, Function::Terminate, Instance::terminate) }
}

#[inline(always)]
pub unsafe fn reset<M: Model>(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: no pointers besides the component.
    unsafe { with_instance::<M>(c, Function::Reset, Instance::reset) }
}

#[inline(always)]
pub unsafe fn get_real<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    let f = Function::GetReal;
    // SAFETY: arrays are checked in `array`/`array_mut`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, value) = get_set_arrays!(inst, f, vr, nvr, value, array_mut);
            inst.get_real(vr, value)
        })
    }
}

#[inline(always)]
pub unsafe fn set_real<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Real,
) -> Fmi2Status {
    let f = Function::SetReal;
    // SAFETY: arrays are checked in `array`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, value) = get_set_arrays!(inst, f, vr, nvr, value, array);
            inst.set_real(vr, value)
        })
    }
}

/// Get/Set of a type the models have no variables of.
unsafe fn no_variables<T, M: Model>(
    c: Fmi2Component,
    f: Function,
    type_name: &str,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const T,
) -> Fmi2Status {
    // SAFETY: arrays are checked in `array`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, _) = get_set_arrays!(inst, f, vr, nvr, value, array);
            inst.no_variables_of_type(f, type_name, vr)
        })
    }
}

#[inline(always)]
pub unsafe fn get_integer<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Integer,
) -> Fmi2Status {
    let f = Function::GetInteger;
    // SAFETY: arrays are checked in `array`/`array_mut`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, value) = get_set_arrays!(inst, f, vr, nvr, value, array_mut);
            inst.get_integer(vr, value)
        })
    }
}

#[inline(always)]
pub unsafe fn get_boolean<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: forwarded to the checked helper.
    unsafe {
        no_variables::<_, M>(
            c,
            Function::GetBoolean,
            "Boolean",
            vr,
            nvr,
            value as *const Fmi2Boolean,
        )
    }
}

#[inline(always)]
pub unsafe fn get_string<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2String,
) -> Fmi2Status {
    // SAFETY: forwarded to the checked helper.
    unsafe {
        no_variables::<_, M>(
            c,
            Function::GetString,
            "String",
            vr,
            nvr,
            value as *const Fmi2String,
        )
    }
}

#[inline(always)]
pub unsafe fn set_integer<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Integer,
) -> Fmi2Status {
    let f = Function::SetInteger;
    // SAFETY: arrays are checked in `array`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, value) = get_set_arrays!(inst, f, vr, nvr, value, array);
            inst.set_integer(vr, value)
        })
    }
}

#[inline(always)]
pub unsafe fn set_boolean<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: forwarded to the checked helper.
    unsafe { no_variables::<_, M>(c, Function::SetBoolean, "Boolean", vr, nvr, value) }
}

#[inline(always)]
pub unsafe fn set_string<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2String,
) -> Fmi2Status {
    // SAFETY: forwarded to the checked helper.
    unsafe { no_variables::<_, M>(c, Function::SetString, "String", vr, nvr, value) }
}

#[inline(always)]
pub unsafe fn get_fm_ustate<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    let f = Function::GetFmuState;
    // SAFETY: the out-pointer is checked in `slice_mut`, an existing FMU state in `FmuStates`.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &mut comp.fmu_states;
            comp.instance.call(f, |inst| {
                let out = &mut slice_mut(state, 1, "FMUstate")?[0];
                if !out.is_null() {
                    states.get(*out)?;
                }
                states.store(out, inst.snapshot())?;
                Ok(Status::Ok)
            })
        })
    }
}

#[inline(always)]
pub unsafe fn set_fm_ustate<M: Model>(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    let f = Function::SetFmuState;
    // SAFETY: the FMU state is validated against the component's list before use.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &comp.fmu_states;
            comp.instance.call(f, |inst| {
                let snapshot = states.get(state)?;
                // A snapshot that fails the checks is refused and the instance is unchanged.
                Ok(inst
                    .restore(snapshot)
                    .unwrap_or_else(|e| inst.refuse(f, &e)))
            })
        })
    }
}

#[inline(always)]
pub unsafe fn free_fm_ustate<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    let f = Function::FreeFmuState;
    // SAFETY: the pointer to the FMU state is checked in `slice_mut`, the state itself
    // against the component's list.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &mut comp.fmu_states;
            comp.instance.call(f, |_| {
                let out = &mut slice_mut(state, 1, "FMUstate")?[0];
                // The standard: freeing a NULL FMU state does nothing.
                if !out.is_null() {
                    states.free(*out)?;
                    *out = std::ptr::null_mut();
                }
                Ok(Status::Ok)
            })
        })
    }
}

#[inline(always)]
pub unsafe fn serialized_fm_ustate_size<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    let f = Function::SerializedFmuStateSize;
    // SAFETY: the out-pointer is checked in `slice_mut`, the FMU state against the list.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &comp.fmu_states;
            comp.instance.call(f, |_| {
                let out = slice_mut(size, 1, "size")?;
                out[0] = states.get(state)?.serialized_size();
                Ok(Status::Ok)
            })
        })
    }
}

#[inline(always)]
pub unsafe fn serialize_fm_ustate<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    let f = Function::SerializeFmuState;
    // SAFETY: the buffer is checked in `slice_mut`, the FMU state against the list.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &comp.fmu_states;
            let fingerprint = comp.fingerprint;
            comp.instance.call(f, |_| {
                let snapshot = states.get(state)?;
                let out = slice_mut(bytes as *mut u8, size, "serializedState")?;
                snapshot.serialize_into(fingerprint, out)?;
                Ok(Status::Ok)
            })
        })
    }
}

#[inline(always)]
pub unsafe fn de_serialize_fm_ustate<M: Model>(
    c: Fmi2Component,
    bytes: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    let f = Function::DeSerializeFmuState;
    // SAFETY: both pointers are checked in `slice`/`slice_mut`, an existing FMU state in
    // `FmuStates`.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &mut comp.fmu_states;
            let fingerprint = comp.fingerprint;
            comp.instance.call(f, |inst| {
                let out = &mut slice_mut(state, 1, "FMUstate")?[0];
                if !out.is_null() {
                    states.get(*out)?;
                }
                let input = slice(bytes as *const u8, size, "serializedState")?;
                // A buffer that is not a state of this FMU is refused; nothing changes.
                match Snapshot::deserialize(input, fingerprint, inst.value_count()) {
                    Ok(snapshot) => {
                        states.store(out, snapshot)?;
                        Ok(Status::Ok)
                    }
                    Err(e) => Ok(inst.refuse(f, &e)),
                }
            })
        })
    }
}

#[inline(always)]
pub unsafe fn get_directional_derivative<M: Model>(
    c: Fmi2Component,
    _v_unknown_ref: *const Fmi2ValueReference,
    _n_unknown: usize,
    _v_known_ref: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const Fmi2Real,
    _dv_unknown: *mut Fmi2Real,
) -> Fmi2Status {
    let f = Function::GetDirectionalDerivative;
    // SAFETY: only the component is touched.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.unsupported(f, "providesDirectionalDerivative is false")
        })
    }
}

#[inline(always)]
pub unsafe fn set_real_input_derivatives<M: Model>(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Fmi2Status {
    let f = Function::SetRealInputDerivatives;
    // SAFETY: only the component is touched.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.unsupported(f, "canInterpolateInputs is false")
        })
    }
}

#[inline(always)]
pub unsafe fn get_real_output_derivatives<M: Model>(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Fmi2Status {
    let f = Function::GetRealOutputDerivatives;
    // SAFETY: only the component is touched.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.unsupported(f, "maxOutputDerivativeOrder is 0")
        })
    }
}

#[inline(always)]
pub unsafe fn do_step<M: Model>(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    _no_set_fmu_state_prior_to_current_point: Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: no pointers besides the component.
    unsafe {
        with_instance::<M>(c, Function::DoStep, |inst| {
            #[cfg(feature = "panic-probe")]
            panic_probe(inst);
            inst.do_step(current_communication_point, communication_step_size)
        })
    }
}

/// The instance name that makes fmi2DoStep panic in a test build (`--features panic-probe`):
/// the cross-platform tests check with it that a panic is caught at the C boundary with each
/// target's unwinder. The shipped binaries are built without the feature.
#[cfg(feature = "panic-probe")]
pub const PANIC_PROBE_INSTANCE: &str = "fsmc-panic-probe";

/// Panics like a bug in the step would (an index out of bounds) when `inst` is the probe and
/// in the state where a step computes; in any other state fmi2DoStep refuses as usual.
#[cfg(feature = "panic-probe")]
#[inline(never)]
fn panic_probe<M: Model>(inst: &FmuInstance<M>) {
    if inst.name() == PANIC_PROBE_INSTANCE && inst.state() == super::instance::State::StepComplete {
        let empty: [f64; 0] = [];
        let index = std::hint::black_box(1usize);
        std::hint::black_box(empty[index]);
    }
}

#[inline(always)]
pub unsafe fn cancel_step<M: Model>(c: Fmi2Component) -> Fmi2Status {
    let f = Function::CancelStep;
    // SAFETY: only the component is touched. CancelStep is only legal in StepInProgress,
    // which this FMU never enters (every step completes synchronously).
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.unsupported(f, "canRunAsynchronuously is false")
        })
    }
}

/// The status getters: check the out-pointer, then ask the instance.
unsafe fn status_query<T, M: Model>(
    c: Fmi2Component,
    f: Function,
    kind: Fmi2StatusKind,
    value: *mut T,
    body: impl FnOnce(&mut FmuInstance<M>, StatusKind, &mut T) -> Status,
) -> Fmi2Status {
    // SAFETY: the out-pointer is checked in `slice_mut`.
    unsafe {
        with_instance::<M>(c, f, |inst| match slice_mut(value, 1, "value") {
            Ok(out) => body(inst, StatusKind::from_c(kind), &mut out[0]),
            Err(e) => inst.call(f, |_| Err(e)),
        })
    }
}

#[inline(always)]
pub unsafe fn get_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Status,
) -> Fmi2Status {
    let f = Function::GetStatus;
    // SAFETY: checked in `status_query`.
    unsafe {
        status_query::<_, M>(c, f, kind, value, |inst, kind, _| {
            inst.call(f, |inst| inst.status_unavailable(kind))
        })
    }
}

#[inline(always)]
pub unsafe fn get_real_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    // SAFETY: checked in `status_query`.
    unsafe {
        status_query::<_, M>(
            c,
            Function::GetRealStatus,
            kind,
            value,
            Instance::get_real_status,
        )
    }
}

#[inline(always)]
pub unsafe fn get_integer_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Integer,
) -> Fmi2Status {
    let f = Function::GetIntegerStatus;
    // SAFETY: checked in `status_query`.
    unsafe {
        status_query::<_, M>(c, f, kind, value, |inst, kind, _| {
            inst.call(f, |inst| inst.status_unavailable(kind))
        })
    }
}

#[inline(always)]
pub unsafe fn get_boolean_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: checked in `status_query`.
    unsafe {
        status_query::<_, M>(
            c,
            Function::GetBooleanStatus,
            kind,
            value,
            |inst, kind, out| {
                let mut flag = false;
                let status = inst.get_boolean_status(kind, &mut flag);
                *out = if flag { FMI2_TRUE } else { FMI2_FALSE };
                status
            },
        )
    }
}

#[inline(always)]
pub unsafe fn get_string_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2String,
) -> Fmi2Status {
    let f = Function::GetStringStatus;
    // SAFETY: checked in `status_query`.
    unsafe {
        status_query::<_, M>(c, f, kind, value, |inst, kind, _| {
            inst.call(f, |inst| inst.status_unavailable(kind))
        })
    }
}

/// Emits the 34 `#[no_mangle]` functions of the FMI 2.0 Co-Simulation API for the model type
/// `$model`, whose instances `$factory` ([`ModelFactory`]) creates in `fmi2Instantiate`. This
/// is the one place a model meets the generic layer: the FMU's cdylib crate invokes it once.
///
/// ```ignore
/// fsmc_fmi_slave::export_fmu!(MyModel, my_factory);
/// ```
#[macro_export]
macro_rules! export_fmu {
    ($model:ty, $factory:expr) => {
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::ffi::get_types_platform()
        }

        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::ffi::get_version()
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Instantiate(
            instance_name: $crate::ffi::Fmi2String,
            fmu_type: $crate::ffi::Fmi2Type,
            fmu_guid: $crate::ffi::Fmi2String,
            fmu_resource_location: $crate::ffi::Fmi2String,
            functions: *const $crate::ffi::Fmi2CallbackFunctions,
            _visible: $crate::ffi::Fmi2Boolean,
            logging_on: $crate::ffi::Fmi2Boolean,
        ) -> $crate::ffi::Fmi2Component {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe {
                $crate::ffi::instantiate::<$model>(
                    $factory,
                    instance_name,
                    fmu_type,
                    fmu_guid,
                    fmu_resource_location,
                    functions,
                    _visible,
                    logging_on,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::ffi::Fmi2Component) {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::free_instance::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::ffi::Fmi2Component,
            logging_on: $crate::ffi::Fmi2Boolean,
            n_categories: usize,
            categories: *const $crate::ffi::Fmi2String,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe {
                $crate::ffi::set_debug_logging::<$model>(c, logging_on, n_categories, categories)
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::ffi::Fmi2Component,
            tolerance_defined: $crate::ffi::Fmi2Boolean,
            tolerance: $crate::ffi::Fmi2Real,
            start_time: $crate::ffi::Fmi2Real,
            stop_time_defined: $crate::ffi::Fmi2Boolean,
            stop_time: $crate::ffi::Fmi2Real,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe {
                $crate::ffi::setup_experiment::<$model>(
                    c,
                    tolerance_defined,
                    tolerance,
                    start_time,
                    stop_time_defined,
                    stop_time,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(
            c: $crate::ffi::Fmi2Component,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::enter_initialization_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(
            c: $crate::ffi::Fmi2Component,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::exit_initialization_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Terminate(
            c: $crate::ffi::Fmi2Component,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::terminate::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Reset(
            c: $crate::ffi::Fmi2Component,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::reset::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetReal(
            c: $crate::ffi::Fmi2Component,
            vr: *const $crate::ffi::Fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::ffi::Fmi2Real,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::get_real::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetReal(
            c: $crate::ffi::Fmi2Component,
            vr: *const $crate::ffi::Fmi2ValueReference,
            nvr: usize,
            value: *const $crate::ffi::Fmi2Real,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::set_real::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: $crate::ffi::Fmi2Component,
            vr: *const $crate::ffi::Fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::ffi::Fmi2Integer,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::get_integer::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: $crate::ffi::Fmi2Component,
            vr: *const $crate::ffi::Fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::ffi::Fmi2Boolean,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::get_boolean::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetString(
            c: $crate::ffi::Fmi2Component,
            vr: *const $crate::ffi::Fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::ffi::Fmi2String,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::get_string::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: $crate::ffi::Fmi2Component,
            vr: *const $crate::ffi::Fmi2ValueReference,
            nvr: usize,
            value: *const $crate::ffi::Fmi2Integer,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::set_integer::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: $crate::ffi::Fmi2Component,
            vr: *const $crate::ffi::Fmi2ValueReference,
            nvr: usize,
            value: *const $crate::ffi::Fmi2Boolean,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::set_boolean::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetString(
            c: $crate::ffi::Fmi2Component,
            vr: *const $crate::ffi::Fmi2ValueReference,
            nvr: usize,
            value: *const $crate::ffi::Fmi2String,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::set_string::<$model>(c, vr, nvr, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: $crate::ffi::Fmi2Component,
            state: *mut $crate::ffi::Fmi2FmuState,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::get_fm_ustate::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: $crate::ffi::Fmi2Component,
            state: $crate::ffi::Fmi2FmuState,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::set_fm_ustate::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: $crate::ffi::Fmi2Component,
            state: *mut $crate::ffi::Fmi2FmuState,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::free_fm_ustate::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::ffi::Fmi2Component,
            state: $crate::ffi::Fmi2FmuState,
            size: *mut usize,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::serialized_fm_ustate_size::<$model>(c, state, size) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::ffi::Fmi2Component,
            state: $crate::ffi::Fmi2FmuState,
            bytes: *mut $crate::ffi::Fmi2Byte,
            size: usize,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::serialize_fm_ustate::<$model>(c, state, bytes, size) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::ffi::Fmi2Component,
            bytes: *const $crate::ffi::Fmi2Byte,
            size: usize,
            state: *mut $crate::ffi::Fmi2FmuState,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::de_serialize_fm_ustate::<$model>(c, bytes, size, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::ffi::Fmi2Component,
            _v_unknown_ref: *const $crate::ffi::Fmi2ValueReference,
            _n_unknown: usize,
            _v_known_ref: *const $crate::ffi::Fmi2ValueReference,
            _n_known: usize,
            _dv_known: *const $crate::ffi::Fmi2Real,
            _dv_unknown: *mut $crate::ffi::Fmi2Real,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe {
                $crate::ffi::get_directional_derivative::<$model>(
                    c,
                    _v_unknown_ref,
                    _n_unknown,
                    _v_known_ref,
                    _n_known,
                    _dv_known,
                    _dv_unknown,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::ffi::Fmi2Component,
            _vr: *const $crate::ffi::Fmi2ValueReference,
            _nvr: usize,
            _order: *const $crate::ffi::Fmi2Integer,
            _value: *const $crate::ffi::Fmi2Real,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe {
                $crate::ffi::set_real_input_derivatives::<$model>(c, _vr, _nvr, _order, _value)
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::ffi::Fmi2Component,
            _vr: *const $crate::ffi::Fmi2ValueReference,
            _nvr: usize,
            _order: *const $crate::ffi::Fmi2Integer,
            _value: *mut $crate::ffi::Fmi2Real,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe {
                $crate::ffi::get_real_output_derivatives::<$model>(c, _vr, _nvr, _order, _value)
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::ffi::Fmi2Component,
            current_communication_point: $crate::ffi::Fmi2Real,
            communication_step_size: $crate::ffi::Fmi2Real,
            _no_set_fmu_state_prior_to_current_point: $crate::ffi::Fmi2Boolean,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe {
                $crate::ffi::do_step::<$model>(
                    c,
                    current_communication_point,
                    communication_step_size,
                    _no_set_fmu_state_prior_to_current_point,
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2CancelStep(
            c: $crate::ffi::Fmi2Component,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::cancel_step::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: $crate::ffi::Fmi2Component,
            kind: $crate::ffi::Fmi2StatusKind,
            value: *mut $crate::ffi::Fmi2Status,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::get_status::<$model>(c, kind, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: $crate::ffi::Fmi2Component,
            kind: $crate::ffi::Fmi2StatusKind,
            value: *mut $crate::ffi::Fmi2Real,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::get_real_status::<$model>(c, kind, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: $crate::ffi::Fmi2Component,
            kind: $crate::ffi::Fmi2StatusKind,
            value: *mut $crate::ffi::Fmi2Integer,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::get_integer_status::<$model>(c, kind, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: $crate::ffi::Fmi2Component,
            kind: $crate::ffi::Fmi2StatusKind,
            value: *mut $crate::ffi::Fmi2Boolean,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::get_boolean_status::<$model>(c, kind, value) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStringStatus(
            c: $crate::ffi::Fmi2Component,
            kind: $crate::ffi::Fmi2StatusKind,
            value: *mut $crate::ffi::Fmi2String,
        ) -> $crate::ffi::Fmi2Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi::get_string_status::<$model>(c, kind, value) }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::non_null_aligned;

    #[test]
    fn non_null_aligned_is_the_two_tests() {
        let plain = |addr: usize, align: usize| addr != 0 && addr % align == 0;
        let mut addrs: Vec<usize> = (0..=4200).collect();
        for top in [usize::MAX, usize::MAX / 2, usize::MAX >> 3, usize::MAX >> 2] {
            addrs.extend((0..=40).map(|k| top - k));
            addrs.extend((0..=40).map(|k| (top >> 1).wrapping_add(k)));
        }
        for align in [1, 2, 4, 8, 16, 64, 4096] {
            for &addr in &addrs {
                assert_eq!(
                    non_null_aligned(addr, align),
                    plain(addr, align),
                    "address {addr:#x}, alignment {align}"
                );
            }
        }
    }
}
