//! The `extern "C"` shell of the FMI 3.0 layer: all 75 functions of `fmi3Functions.h` (hosts
//! such as fmpy bind every one of them when they load the library). The second file of the
//! FMI layer with `unsafe`, with the same rules as `ffi.rs`: every pointer and length is
//! checked here, every entry point catches panics, and the safe [`Instance3`] does the rest.
//! [`export_fmu3!`] instantiates the functions for one model type as `#[no_mangle]` symbols.
// The safety contract of every function here is the FMI 3.0 standard's, not repeated per item.
#![allow(clippy::missing_safety_doc)]

use super::ffi::{
    FmuStates, array, array_mut, c_str, non_null_aligned, panic_message, slice, slice_mut,
};
use super::fmi3::{Form, Function3, Instance3, Snapshot3, parse_token};
use super::fmu_state::fnv1a;
use super::instance::{LOG_CATEGORIES, LogSink, Status};
use super::model::{Model, ModelFactory};
use fsmc_fmi::BaseType3;
use std::ffi::{CString, c_char, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

pub type Fmi3Instance = *mut c_void;
pub type Fmi3InstanceEnvironment = *mut c_void;
pub type Fmi3FmuState = *mut c_void;
pub type Fmi3ValueReference = u32;
pub type Fmi3Float64 = f64;
pub type Fmi3Float32 = f32;
/// `fmi3Boolean` and `fmi3Clock` are C99 `bool` (one byte), unlike 2.0's `int`.
pub type Fmi3Boolean = bool;
pub type Fmi3Clock = bool;
pub type Fmi3Char = c_char;
pub type Fmi3String = *const Fmi3Char;
pub type Fmi3Byte = u8;
pub type Fmi3Binary = *const Fmi3Byte;
// C enums without negative enumerators: `unsigned int` with GCC and Clang (as in `ffi.rs`).
/// `fmi3Status`: 0 = OK, 1 = Warning, 2 = Discard, 3 = Error, 4 = Fatal.
pub type Fmi3Status = c_uint;
/// `fmi3DependencyKind`
pub type Fmi3DependencyKind = c_uint;
/// `fmi3IntervalQualifier`
pub type Fmi3IntervalQualifier = c_uint;

/// `fmi3LogMessageCallback`: not variadic; the message is final text.
pub type Fmi3LogMessageCallback = Option<
    unsafe extern "C" fn(
        env: Fmi3InstanceEnvironment,
        status: Fmi3Status,
        category: Fmi3String,
        message: Fmi3String,
    ),
>;
/// `fmi3IntermediateUpdateCallback` (never called: `providesIntermediateUpdate = false`).
pub type Fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        env: Fmi3InstanceEnvironment,
        intermediate_update_time: Fmi3Float64,
        intermediate_variable_set_requested: Fmi3Boolean,
        intermediate_variable_get_allowed: Fmi3Boolean,
        intermediate_step_finished: Fmi3Boolean,
        can_return_early: Fmi3Boolean,
        early_return_requested: *mut Fmi3Boolean,
        early_return_time: *mut Fmi3Float64,
    ),
>;
/// `fmi3ClockUpdateCallback` (Scheduled Execution only).
pub type Fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(env: Fmi3InstanceEnvironment)>;
/// `fmi3LockPreemptionCallback` / `fmi3UnlockPreemptionCallback` (Scheduled Execution only).
pub type Fmi3PreemptionCallback = Option<unsafe extern "C" fn()>;

/// Tells a live instance from a stray pointer (and from a 2.0 component).
const MAGIC: u64 = 0x464d_4933_4653_4d43; // "FMI3FSMC"
/// Tells our FMU states from other pointers (checked after the owner list).
const STATE_MAGIC: u64 = 0x5354_4133_4653_4d43; // "STA3FSMC"

// `repr(C)`: the magic number is the first word, the only one read before it is checked
// (Rust's own layout may place it after the instance, past the end of a smaller stray block).
#[repr(C)]
struct Component3<M: Model> {
    magic: u64,
    instance: Instance3<M>,
    /// FNV-1a of "fmi3" and the instantiation token: ties serialized FMU states to this FMU
    /// and this version.
    fingerprint: u64,
    fmu_states: FmuStates<Snapshot3>,
}

/// Sends messages to the host's `logMessage` callback.
struct HostLogger3 {
    log_message: Fmi3LogMessageCallback,
    environment: Fmi3InstanceEnvironment,
    categories: Vec<CString>,
}

impl HostLogger3 {
    fn new(log_message: Fmi3LogMessageCallback, environment: Fmi3InstanceEnvironment) -> Self {
        HostLogger3 {
            log_message,
            environment,
            categories: LOG_CATEGORIES.iter().map(|(c, _)| to_c_string(c)).collect(),
        }
    }
}

fn to_c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

impl LogSink for HostLogger3 {
    fn log(&mut self, status: Status, category: &'static str, message: &str) {
        let Some(log_message) = self.log_message else {
            return;
        };
        let index = LOG_CATEGORIES
            .iter()
            .position(|(c, _)| *c == category)
            .unwrap_or(2);
        let text = to_c_string(message);
        // SAFETY: the host gave us this callback for the instance's lifetime; both strings are
        // valid NUL-terminated copies that outlive the call.
        unsafe {
            log_message(
                self.environment,
                status as Fmi3Status,
                self.categories[index].as_ptr(),
                text.as_ptr(),
            )
        }
    }
}

/// The instance behind `c`, if `c` is one of ours.
#[inline(always)]
unsafe fn component<'a, M: Model>(c: Fmi3Instance) -> Option<&'a mut Component3<M>> {
    if !non_null_aligned(c as usize, std::mem::align_of::<Component3<M>>()) {
        return None;
    }
    // SAFETY: non-NULL and aligned; the host promises it came from
    // fmi3InstantiateCoSimulation and was not freed. The magic number catches some violations.
    let comp = unsafe { &mut *(c as *mut Component3<M>) };
    (comp.magic == MAGIC).then_some(comp)
}

#[cold]
#[inline(never)]
fn after_panic<M: Model>(
    instance: &mut Instance3<M>,
    f: Function3,
    payload: Box<dyn std::any::Any + Send>,
) -> Fmi3Status {
    let message = panic_message(payload.as_ref());
    let _ = catch_unwind(AssertUnwindSafe(|| instance.poison(f, &message)));
    Status::Error as Fmi3Status
}

/// The common prologue: a valid component, panics caught and turned into fmi3Error.
#[inline(always)]
unsafe fn with_component<M: Model>(
    c: Fmi3Instance,
    f: Function3,
    body: impl FnOnce(&mut Component3<M>) -> Status,
) -> Fmi3Status {
    // SAFETY: forwarded contract of `component`.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return Status::Error as Fmi3Status;
    };
    let comp_ptr: *mut Component3<M> = comp;
    // SAFETY: `comp_ptr` is the live component; the closure's borrow ends before the handler
    // uses it again.
    match catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *comp_ptr }))) {
        Ok(status) => status as Fmi3Status,
        // SAFETY: as above; the closure has ended.
        Err(payload) => after_panic(unsafe { &mut (*comp_ptr).instance }, f, payload),
    }
}

#[inline(always)]
unsafe fn with_instance<M: Model>(
    c: Fmi3Instance,
    f: Function3,
    body: impl FnOnce(&mut Instance3<M>) -> Status,
) -> Fmi3Status {
    // SAFETY: forwarded.
    unsafe { with_component::<M>(c, f, |comp| body(&mut comp.instance)) }
}

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3InstantiateCoSimulation`: checks the token against the model's resources (through
/// `factory`) and refuses what this FMU does not offer (event mode, intermediate variables).
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    factory: ModelFactory<M>,
    instance_name: Fmi3String,
    instantiation_token: Fmi3String,
    resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    _early_return_allowed: Fmi3Boolean,
    _required_intermediate_variables: *const Fmi3ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
    _intermediate_update: Fmi3IntermediateUpdateCallback,
) -> Fmi3Instance {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let fail = |message: String| {
            HostLogger3::new(log_message, instance_environment).log(
                Status::Error,
                "logStatusError",
                &format!("fmi3InstantiateCoSimulation: {message}"),
            );
            std::ptr::null_mut()
        };
        // SAFETY: each string is NULL-checked inside c_str.
        let name = match unsafe { c_str(instance_name, "instanceName") } {
            Ok(name) => name,
            Err(e) => return fail(e),
        };
        // SAFETY: as above.
        let token = match unsafe { c_str(instantiation_token, "instantiationToken") } {
            Ok(token) => token,
            Err(e) => return fail(e),
        };
        let (guid, form): (&str, Form) = parse_token(token);
        // Clocks need Event Mode; the other forms have none.
        if event_mode_used != (form == Form::Clocked) {
            return fail(if event_mode_used {
                "eventModeUsed = true, but this FMU has no Event Mode (hasEventMode = false)".into()
            } else {
                "eventModeUsed = false, but this FMU's sample is a clock: it needs Event Mode (hasEventMode = true)".into()
            });
        }
        if n_required_intermediate_variables != 0 {
            return fail(format!(
                "{n_required_intermediate_variables} required intermediate variables, but this FMU provides no intermediate update"
            ));
        }
        // A native path; fmpy passes it with a trailing separator, rust-fmi without.
        let resources = if resource_path.is_null() {
            None
        } else {
            // SAFETY: non-NULL; the host promises a NUL-terminated string.
            match unsafe { c_str(resource_path, "resourcePath") } {
                Ok(path) => Some(PathBuf::from(path)),
                Err(e) => return fail(e),
            }
        };
        let model = match factory(guid, resources.as_deref()) {
            Ok(model) => model,
            Err(e) => return fail(e),
        };
        let sink = Box::new(HostLogger3::new(log_message, instance_environment));
        let mut fingerprint_input = b"fmi3".to_vec();
        fingerprint_input.extend_from_slice(token.as_bytes());
        let component = Box::new(Component3 {
            magic: MAGIC,
            instance: Instance3::new(name, model, sink, logging_on, form),
            fingerprint: fnv1a(&fingerprint_input),
            fmu_states: FmuStates::new(STATE_MAGIC, "FMUState"),
        });
        Box::into_raw(component) as Fmi3Instance
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateModelExchange` / `fmi3InstantiateScheduledExecution`: NULL, with a message.
pub unsafe fn instantiate_other(
    interface: &str,
    instance_environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
) -> Fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        HostLogger3::new(log_message, instance_environment).log(
            Status::Error,
            "logStatusError",
            &format!(
                "fmi3Instantiate{interface}: this FMU implements Co-Simulation only (no <{interface}> in its modelDescription.xml)"
            ),
        )
    }));
    std::ptr::null_mut()
}

pub unsafe fn free_instance<M: Model>(c: Fmi3Instance) {
    // SAFETY: forwarded contract of `component`; NULL and foreign pointers are ignored.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return;
    };
    comp.magic = 0;
    // SAFETY: ours (magic checked), created by Box::into_raw in instantiate; the host frees it
    // once.
    let boxed = unsafe { Box::from_raw(comp as *mut Component3<M>) };
    let _ = catch_unwind(AssertUnwindSafe(|| drop(boxed)));
}

pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi3Instance,
    logging_on: Fmi3Boolean,
    n_categories: usize,
    categories: *const Fmi3String,
) -> Fmi3Status {
    let f = Function3::SetDebugLogging;
    // SAFETY: the array and each string are checked.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let names: Result<Vec<&str>, String> = slice(categories, n_categories, "categories")
                .and_then(|ptrs| ptrs.iter().map(|&p| c_str(p, "category")).collect());
            match names {
                Ok(names) => inst.set_debug_logging(logging_on, &names),
                Err(e) => inst.fail(f, &e),
            }
        })
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(
    c: Fmi3Instance,
    tolerance_defined: Fmi3Boolean,
    tolerance: Fmi3Float64,
    start_time: Fmi3Float64,
    stop_time_defined: Fmi3Boolean,
    stop_time: Fmi3Float64,
) -> Fmi3Status {
    // SAFETY: no pointers besides the instance.
    unsafe {
        with_instance::<M>(c, Function3::EnterInitializationMode, |inst| {
            inst.enter_initialization_mode(
                tolerance_defined.then_some(tolerance),
                start_time,
                stop_time_defined.then_some(stop_time),
            )
        })
    }
}

pub unsafe fn exit_initialization_mode<M: Model>(c: Fmi3Instance) -> Fmi3Status {
    // SAFETY: no pointers besides the instance.
    unsafe {
        with_instance::<M>(c, Function3::ExitInitializationMode, |inst| {
            inst.exit_initialization_mode()
        })
    }
}

pub unsafe fn terminate<M: Model>(c: Fmi3Instance) -> Fmi3Status {
    // SAFETY: no pointers besides the instance.
    unsafe { with_instance::<M>(c, Function3::Terminate, |inst| inst.terminate()) }
}

pub unsafe fn reset<M: Model>(c: Fmi3Instance) -> Fmi3Status {
    // SAFETY: no pointers besides the instance.
    unsafe { with_instance::<M>(c, Function3::Reset, |inst| inst.reset()) }
}

/// The value references and values of a Get/Set call (`nValueReferences` and `nValues` long),
/// or the refusal of the call.
macro_rules! get_set {
    ($inst:expr, $f:expr, $vr:expr, $nvr:expr, $values:expr, $n:expr, $check:ident) => {{
        let vr = match array($vr, $nvr) {
            Ok(vr) => vr,
            Err(fault) => return $inst.fail($f, &fault.message("valueReferences", $nvr)),
        };
        match $check($values, $n) {
            Ok(values) => (vr, values),
            Err(fault) => return $inst.fail($f, &fault.message("values", $n)),
        }
    }};
}

#[inline(always)]
pub unsafe fn get_float64<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut Fmi3Float64,
    n_values: usize,
) -> Fmi3Status {
    let f = Function3::Get(BaseType3::Float64);
    // SAFETY: arrays are checked in `array`/`array_mut`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, values) = get_set!(inst, f, vr, nvr, values, n_values, array_mut);
            inst.get_float64(vr, values)
        })
    }
}

#[inline(always)]
pub unsafe fn set_float64<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const Fmi3Float64,
    n_values: usize,
) -> Fmi3Status {
    let f = Function3::Set(BaseType3::Float64);
    // SAFETY: arrays are checked in `array`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, values) = get_set!(inst, f, vr, nvr, values, n_values, array);
            inst.set_float64(vr, values)
        })
    }
}

pub unsafe fn get_int64<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut i64,
    n_values: usize,
) -> Fmi3Status {
    let f = Function3::Get(BaseType3::Int64);
    // SAFETY: arrays are checked in `array`/`array_mut`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, values) = get_set!(inst, f, vr, nvr, values, n_values, array_mut);
            inst.get_int64(vr, values)
        })
    }
}

pub unsafe fn set_int64<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const i64,
    n_values: usize,
) -> Fmi3Status {
    let f = Function3::Set(BaseType3::Int64);
    // SAFETY: arrays are checked in `array`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, values) = get_set!(inst, f, vr, nvr, values, n_values, array);
            inst.set_int64(vr, values)
        })
    }
}

pub unsafe fn get_int32<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut i32,
    n_values: usize,
) -> Fmi3Status {
    let f = Function3::Get(BaseType3::Int32);
    // SAFETY: arrays are checked in `array`/`array_mut`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, values) = get_set!(inst, f, vr, nvr, values, n_values, array_mut);
            inst.get_int32(vr, values)
        })
    }
}

pub unsafe fn set_int32<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const i32,
    n_values: usize,
) -> Fmi3Status {
    let f = Function3::Set(BaseType3::Int32);
    // SAFETY: arrays are checked in `array`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, values) = get_set!(inst, f, vr, nvr, values, n_values, array);
            inst.set_int32(vr, values)
        })
    }
}

/// Get/Set (and the clock functions) of a type the model has no variables of: the value
/// references are checked, the values never touched.
pub unsafe fn no_variables<M: Model>(
    c: Fmi3Instance,
    f: Function3,
    ty: BaseType3,
    vr: *const Fmi3ValueReference,
    nvr: usize,
) -> Fmi3Status {
    // SAFETY: the array is checked in `array`.
    unsafe {
        with_instance::<M>(c, f, |inst| match array(vr, nvr) {
            Ok(vr) => inst.no_variables_of_type(f, ty, vr),
            Err(fault) => inst.fail(f, &fault.message("valueReferences", nvr)),
        })
    }
}

/// A function this FMU does not offer (its capability flag is false, or it belongs to Model
/// Exchange or Scheduled Execution): the state machine first, then fmi3Error naming why.
pub unsafe fn unsupported<M: Model>(c: Fmi3Instance, f: Function3, why: &str) -> Fmi3Status {
    // SAFETY: no pointers besides the instance.
    unsafe { with_instance::<M>(c, f, |inst| inst.unsupported(f, why)) }
}

/// Writes an output argument, refusing a NULL pointer.
unsafe fn put<T>(ptr: *mut T, value: T, what: &str) -> Result<(), String> {
    // SAFETY: checked by slice_mut.
    let out = unsafe { slice_mut(ptr, 1, what) }?;
    out[0] = value;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub unsafe fn do_step<M: Model>(
    c: Fmi3Instance,
    current_communication_point: Fmi3Float64,
    communication_step_size: Fmi3Float64,
    _no_set_fmu_state_prior_to_current_point: Fmi3Boolean,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut Fmi3Float64,
) -> Fmi3Status {
    let f = Function3::DoStep;
    // SAFETY: the output pointers are checked in `put` before the step.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let outputs = [event_handling_needed, terminate_simulation, early_return];
            if outputs.iter().any(|p| p.is_null()) || last_successful_time.is_null() {
                return inst.fail(
                    f,
                    "an output argument (eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime) is NULL",
                );
            }
            let (status, result) =
                inst.do_step(current_communication_point, communication_step_size);
            let written = put(
                event_handling_needed,
                result.event_handling_needed,
                "eventHandlingNeeded",
            )
            .and_then(|()| {
                put(
                    terminate_simulation,
                    result.terminate_simulation,
                    "terminateSimulation",
                )
            })
            .and_then(|()| put(early_return, result.early_return, "earlyReturn"))
            .and_then(|()| {
                put(
                    last_successful_time,
                    result.last_successful_time,
                    "lastSuccessfulTime",
                )
            });
            match written {
                Ok(()) => status,
                Err(e) => inst.fail(f, &e),
            }
        })
    }
}

pub unsafe fn get_fmu_state<M: Model>(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    let f = Function3::GetFMUState;
    // SAFETY: the out-pointer is checked in `slice_mut`, an existing FMU state in the list.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &mut comp.fmu_states;
            comp.instance.call(f, |inst| {
                let out = &mut slice_mut(state, 1, "FMUState")?[0];
                if !out.is_null() {
                    states.get(*out)?;
                }
                states.store(out, inst.snapshot())?;
                Ok(Status::Ok)
            })
        })
    }
}

pub unsafe fn set_fmu_state<M: Model>(c: Fmi3Instance, state: Fmi3FmuState) -> Fmi3Status {
    let f = Function3::SetFMUState;
    // SAFETY: the FMU state is validated against the component's list before use.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &comp.fmu_states;
            comp.instance.call(f, |inst| {
                let snapshot = states.get(state)?.clone();
                inst.restore(&snapshot)
            })
        })
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    let f = Function3::FreeFMUState;
    // SAFETY: the pointer is checked in `slice_mut`, the state against the list.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &mut comp.fmu_states;
            comp.instance.call(f, |_| {
                let out = &mut slice_mut(state, 1, "FMUState")?[0];
                // Freeing a NULL FMU state does nothing.
                if !out.is_null() {
                    states.free(*out)?;
                    *out = std::ptr::null_mut();
                }
                Ok(Status::Ok)
            })
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    size: *mut usize,
) -> Fmi3Status {
    let f = Function3::SerializedFMUStateSize;
    // SAFETY: the state is checked against the list, `size` in `put`.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &comp.fmu_states;
            comp.instance.call(f, |_| {
                let n = states.get(state)?.serialized_size();
                put(size, n, "size")?;
                Ok(Status::Ok)
            })
        })
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    bytes: *mut Fmi3Byte,
    size: usize,
) -> Fmi3Status {
    let f = Function3::SerializeFMUState;
    // SAFETY: the state is checked against the list, the buffer in `slice_mut`.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &comp.fmu_states;
            let fingerprint = comp.fingerprint;
            comp.instance.call(f, |_| {
                let snapshot = states.get(state)?;
                let out = slice_mut(bytes, size, "serializedState")?;
                snapshot.serialize_into(fingerprint, out)?;
                Ok(Status::Ok)
            })
        })
    }
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Fmi3Instance,
    bytes: *const Fmi3Byte,
    size: usize,
    state: *mut Fmi3FmuState,
) -> Fmi3Status {
    let f = Function3::DeserializeFMUState;
    // SAFETY: the buffer is checked in `slice`, the out-pointer in `slice_mut`.
    unsafe {
        with_component::<M>(c, f, |comp| {
            let states = &mut comp.fmu_states;
            let fingerprint = comp.fingerprint;
            comp.instance.call(f, |inst| {
                let bytes = slice(bytes, size, "serializedState")?;
                let out = &mut slice_mut(state, 1, "FMUState")?[0];
                let snapshot = Snapshot3::deserialize(bytes, fingerprint, inst.value_count())?;
                if !out.is_null() {
                    states.get(*out)?;
                }
                states.store(out, snapshot)?;
                Ok(Status::Ok)
            })
        })
    }
}

pub unsafe fn enter_event_mode<M: Model>(c: Fmi3Instance) -> Fmi3Status {
    // SAFETY: no pointers besides the instance.
    unsafe { with_instance::<M>(c, Function3::EnterEventMode, |inst| inst.enter_event_mode()) }
}

pub unsafe fn enter_step_mode<M: Model>(c: Fmi3Instance) -> Fmi3Status {
    // SAFETY: no pointers besides the instance.
    unsafe { with_instance::<M>(c, Function3::EnterStepMode, |inst| inst.enter_step_mode()) }
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: Model>(
    c: Fmi3Instance,
    discrete_states_need_update: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    nominals_of_continuous_states_changed: *mut Fmi3Boolean,
    values_of_continuous_states_changed: *mut Fmi3Boolean,
    next_event_time_defined: *mut Fmi3Boolean,
    next_event_time: *mut Fmi3Float64,
) -> Fmi3Status {
    let f = Function3::UpdateDiscreteStates;
    // SAFETY: every output pointer is checked in `put`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let flags = [
                (discrete_states_need_update, "discreteStatesNeedUpdate"),
                (terminate_simulation, "terminateSimulation"),
                (
                    nominals_of_continuous_states_changed,
                    "nominalsOfContinuousStatesChanged",
                ),
                (
                    values_of_continuous_states_changed,
                    "valuesOfContinuousStatesChanged",
                ),
                (next_event_time_defined, "nextEventTimeDefined"),
            ];
            if let Some((_, what)) = flags.iter().find(|(p, _)| p.is_null()) {
                return inst.fail(f, &format!("{what} is NULL"));
            }
            if next_event_time.is_null() {
                return inst.fail(f, "nextEventTime is NULL");
            }
            let status = inst.update_discrete_states();
            if status == Status::Ok {
                // The ticks of an input clock are in the XML: no next event to announce.
                for (p, what) in flags {
                    let _ = put(p, false, what);
                }
                let _ = put(next_event_time, 0.0, "nextEventTime");
            }
            status
        })
    }
}

pub unsafe fn get_clock<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut Fmi3Clock,
) -> Fmi3Status {
    let f = Function3::GetClock;
    // SAFETY: both arrays are nvr long, checked in `array`/`array_mut`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, values) = get_set!(inst, f, vr, nvr, values, nvr, array_mut);
            inst.get_clock(vr, values)
        })
    }
}

pub unsafe fn set_clock<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const Fmi3Clock,
) -> Fmi3Status {
    let f = Function3::SetClock;
    // SAFETY: both arrays are nvr long, checked in `array`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, values) = get_set!(inst, f, vr, nvr, values, nvr, array);
            inst.set_clock(vr, values)
        })
    }
}

pub unsafe fn get_interval_decimal<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    intervals: *mut Fmi3Float64,
    qualifiers: *mut Fmi3IntervalQualifier,
) -> Fmi3Status {
    let f = Function3::GetIntervalDecimal;
    // SAFETY: the arrays are nvr long, checked in `array`/`array_mut`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, intervals) = get_set!(inst, f, vr, nvr, intervals, nvr, array_mut);
            match array_mut(qualifiers, nvr) {
                Ok(qualifiers) => inst.get_interval_decimal(vr, intervals, qualifiers),
                Err(fault) => inst.fail(f, &fault.message("qualifiers", nvr)),
            }
        })
    }
}

pub unsafe fn get_shift_decimal<M: Model>(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    shifts: *mut Fmi3Float64,
) -> Fmi3Status {
    let f = Function3::GetShiftDecimal;
    // SAFETY: the arrays are nvr long, checked in `array`/`array_mut`.
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (vr, shifts) = get_set!(inst, f, vr, nvr, shifts, nvr, array_mut);
            inst.get_shift_decimal(vr, shifts)
        })
    }
}

/// The names of the 75 functions `export_fmu3!` emits (for the exporter's check of a binary).
pub const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3SetFloat32",
    "fmi3GetFloat64",
    "fmi3SetFloat64",
    "fmi3GetInt8",
    "fmi3SetInt8",
    "fmi3GetUInt8",
    "fmi3SetUInt8",
    "fmi3GetInt16",
    "fmi3SetInt16",
    "fmi3GetUInt16",
    "fmi3SetUInt16",
    "fmi3GetInt32",
    "fmi3SetInt32",
    "fmi3GetUInt32",
    "fmi3SetUInt32",
    "fmi3GetInt64",
    "fmi3SetInt64",
    "fmi3GetUInt64",
    "fmi3SetUInt64",
    "fmi3GetBoolean",
    "fmi3SetBoolean",
    "fmi3GetString",
    "fmi3SetString",
    "fmi3GetBinary",
    "fmi3SetBinary",
    "fmi3GetClock",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

/// Emits the 75 `#[no_mangle]` functions of FMI 3.0 (`fmi3Functions.h`) for the model type
/// `$model`, whose instances `$factory` ([`ModelFactory`]) creates in
/// `fmi3InstantiateCoSimulation` from the GUID part of the instantiation token. Beside
/// [`export_fmu!`](crate::export_fmu) in the same cdylib, one binary serves FMI 2.0 and 3.0.
///
/// ```ignore
/// fsmc_fmi_slave::export_fmu3!(MyModel, my_factory);
/// ```
#[macro_export]
macro_rules! export_fmu3 {
    ($model:ty, $factory:expr) => {
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
            $crate::ffi3::get_version()
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetDebugLogging(c: $crate::ffi3::Fmi3Instance, logging_on: $crate::ffi3::Fmi3Boolean, n_categories: usize, categories: *const $crate::ffi3::Fmi3String) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::set_debug_logging::<$model>(c, logging_on, n_categories, categories) }
        }

        #[unsafe(no_mangle)]
        #[allow(clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3InstantiateModelExchange(_instance_name: $crate::ffi3::Fmi3String, _instantiation_token: $crate::ffi3::Fmi3String, _resource_path: $crate::ffi3::Fmi3String, _visible: $crate::ffi3::Fmi3Boolean, _logging_on: $crate::ffi3::Fmi3Boolean, instance_environment: $crate::ffi3::Fmi3InstanceEnvironment, log_message: $crate::ffi3::Fmi3LogMessageCallback) -> $crate::ffi3::Fmi3Instance {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::instantiate_other("ModelExchange", instance_environment, log_message) }
        }

        #[unsafe(no_mangle)]
        #[allow(clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3InstantiateCoSimulation(instance_name: $crate::ffi3::Fmi3String, instantiation_token: $crate::ffi3::Fmi3String, resource_path: $crate::ffi3::Fmi3String, visible: $crate::ffi3::Fmi3Boolean, logging_on: $crate::ffi3::Fmi3Boolean, event_mode_used: $crate::ffi3::Fmi3Boolean, early_return_allowed: $crate::ffi3::Fmi3Boolean, required_intermediate_variables: *const $crate::ffi3::Fmi3ValueReference, n_required_intermediate_variables: usize, instance_environment: $crate::ffi3::Fmi3InstanceEnvironment, log_message: $crate::ffi3::Fmi3LogMessageCallback, intermediate_update: $crate::ffi3::Fmi3IntermediateUpdateCallback) -> $crate::ffi3::Fmi3Instance {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::instantiate_co_simulation::<$model>($factory, instance_name, instantiation_token, resource_path, visible, logging_on, event_mode_used, early_return_allowed, required_intermediate_variables, n_required_intermediate_variables, instance_environment, log_message, intermediate_update) }
        }

        #[unsafe(no_mangle)]
        #[allow(clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(_instance_name: $crate::ffi3::Fmi3String, _instantiation_token: $crate::ffi3::Fmi3String, _resource_path: $crate::ffi3::Fmi3String, _visible: $crate::ffi3::Fmi3Boolean, _logging_on: $crate::ffi3::Fmi3Boolean, instance_environment: $crate::ffi3::Fmi3InstanceEnvironment, log_message: $crate::ffi3::Fmi3LogMessageCallback, _clock_update: $crate::ffi3::Fmi3ClockUpdateCallback, _lock_preemption: $crate::ffi3::Fmi3PreemptionCallback, _unlock_preemption: $crate::ffi3::Fmi3PreemptionCallback) -> $crate::ffi3::Fmi3Instance {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::instantiate_other("ScheduledExecution", instance_environment, log_message) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3FreeInstance(c: $crate::ffi3::Fmi3Instance) {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::free_instance::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterInitializationMode(c: $crate::ffi3::Fmi3Instance, tolerance_defined: $crate::ffi3::Fmi3Boolean, tolerance: f64, start_time: f64, stop_time_defined: $crate::ffi3::Fmi3Boolean, stop_time: f64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::enter_initialization_mode::<$model>(c, tolerance_defined, tolerance, start_time, stop_time_defined, stop_time) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ExitInitializationMode(c: $crate::ffi3::Fmi3Instance) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::exit_initialization_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterEventMode(c: $crate::ffi3::Fmi3Instance) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::enter_event_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3Terminate(c: $crate::ffi3::Fmi3Instance) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::terminate::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3Reset(c: $crate::ffi3::Fmi3Instance) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::reset::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFloat32(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *mut f32, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Get($crate::BaseType3::Float32), $crate::BaseType3::Float32, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFloat32(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *const f32, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Set($crate::BaseType3::Float32), $crate::BaseType3::Float32, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFloat64(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, values: *mut f64, n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::get_float64::<$model>(c, vr, nvr, values, n_values) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFloat64(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, values: *const f64, n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::set_float64::<$model>(c, vr, nvr, values, n_values) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt8(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *mut i8, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Get($crate::BaseType3::Int8), $crate::BaseType3::Int8, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt8(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *const i8, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Set($crate::BaseType3::Int8), $crate::BaseType3::Int8, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetUInt8(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *mut u8, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Get($crate::BaseType3::UInt8), $crate::BaseType3::UInt8, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetUInt8(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *const u8, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Set($crate::BaseType3::UInt8), $crate::BaseType3::UInt8, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt16(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *mut i16, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Get($crate::BaseType3::Int16), $crate::BaseType3::Int16, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt16(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *const i16, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Set($crate::BaseType3::Int16), $crate::BaseType3::Int16, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetUInt16(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *mut u16, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Get($crate::BaseType3::UInt16), $crate::BaseType3::UInt16, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetUInt16(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *const u16, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Set($crate::BaseType3::UInt16), $crate::BaseType3::UInt16, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt32(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, values: *mut i32, n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::get_int32::<$model>(c, vr, nvr, values, n_values) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt32(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, values: *const i32, n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::set_int32::<$model>(c, vr, nvr, values, n_values) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetUInt32(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *mut u32, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Get($crate::BaseType3::UInt32), $crate::BaseType3::UInt32, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetUInt32(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *const u32, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Set($crate::BaseType3::UInt32), $crate::BaseType3::UInt32, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt64(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, values: *mut i64, n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::get_int64::<$model>(c, vr, nvr, values, n_values) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt64(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, values: *const i64, n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::set_int64::<$model>(c, vr, nvr, values, n_values) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetUInt64(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *mut u64, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Get($crate::BaseType3::UInt64), $crate::BaseType3::UInt64, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetUInt64(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *const u64, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Set($crate::BaseType3::UInt64), $crate::BaseType3::UInt64, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetBoolean(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *mut $crate::ffi3::Fmi3Boolean, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Get($crate::BaseType3::Boolean), $crate::BaseType3::Boolean, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetBoolean(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *const $crate::ffi3::Fmi3Boolean, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Set($crate::BaseType3::Boolean), $crate::BaseType3::Boolean, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetString(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *mut $crate::ffi3::Fmi3String, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Get($crate::BaseType3::String), $crate::BaseType3::String, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetString(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _values: *const $crate::ffi3::Fmi3String, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Set($crate::BaseType3::String), $crate::BaseType3::String, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetBinary(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _value_sizes: *mut usize, _values: *mut $crate::ffi3::Fmi3Binary, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Get($crate::BaseType3::Binary), $crate::BaseType3::Binary, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetBinary(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, _value_sizes: *const usize, _values: *const $crate::ffi3::Fmi3Binary, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::no_variables::<$model>(c, $crate::fmi3::Function3::Set($crate::BaseType3::Binary), $crate::BaseType3::Binary, vr, nvr) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetClock(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, values: *mut $crate::ffi3::Fmi3Clock) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::get_clock::<$model>(c, vr, nvr, values) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetClock(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, values: *const $crate::ffi3::Fmi3Clock) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::set_clock::<$model>(c, vr, nvr, values) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(c: $crate::ffi3::Fmi3Instance, _value_reference: $crate::ffi3::Fmi3ValueReference, _n_dependencies: *mut usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetNumberOfVariableDependencies, "providesPerElementDependencies = false (the dependencies are in <ModelStructure>)") }
        }

        #[unsafe(no_mangle)]
        #[allow(clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetVariableDependencies(c: $crate::ffi3::Fmi3Instance, _dependent: $crate::ffi3::Fmi3ValueReference, _element_indices_of_dependent: *mut usize, _independents: *mut $crate::ffi3::Fmi3ValueReference, _element_indices_of_independents: *mut usize, _dependency_kinds: *mut $crate::ffi3::Fmi3DependencyKind, _n_dependencies: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetVariableDependencies, "providesPerElementDependencies = false (the dependencies are in <ModelStructure>)") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFMUState(c: $crate::ffi3::Fmi3Instance, state: *mut $crate::ffi3::Fmi3FmuState) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::get_fmu_state::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFMUState(c: $crate::ffi3::Fmi3Instance, state: $crate::ffi3::Fmi3FmuState) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::set_fmu_state::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3FreeFMUState(c: $crate::ffi3::Fmi3Instance, state: *mut $crate::ffi3::Fmi3FmuState) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::free_fmu_state::<$model>(c, state) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: $crate::ffi3::Fmi3Instance, state: $crate::ffi3::Fmi3FmuState, size: *mut usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::serialized_fmu_state_size::<$model>(c, state, size) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SerializeFMUState(c: $crate::ffi3::Fmi3Instance, state: $crate::ffi3::Fmi3FmuState, bytes: *mut $crate::ffi3::Fmi3Byte, size: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::serialize_fmu_state::<$model>(c, state, bytes, size) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3DeserializeFMUState(c: $crate::ffi3::Fmi3Instance, bytes: *const $crate::ffi3::Fmi3Byte, size: usize, state: *mut $crate::ffi3::Fmi3FmuState) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::deserialize_fmu_state::<$model>(c, bytes, size, state) }
        }

        #[unsafe(no_mangle)]
        #[allow(clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetDirectionalDerivative(c: $crate::ffi3::Fmi3Instance, _unknowns: *const $crate::ffi3::Fmi3ValueReference, _n_unknowns: usize, _knowns: *const $crate::ffi3::Fmi3ValueReference, _n_knowns: usize, _seed: *const f64, _n_seed: usize, _sensitivity: *mut f64, _n_sensitivity: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetDirectionalDerivative, "providesDirectionalDerivatives = false") }
        }

        #[unsafe(no_mangle)]
        #[allow(clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetAdjointDerivative(c: $crate::ffi3::Fmi3Instance, _unknowns: *const $crate::ffi3::Fmi3ValueReference, _n_unknowns: usize, _knowns: *const $crate::ffi3::Fmi3ValueReference, _n_knowns: usize, _seed: *const f64, _n_seed: usize, _sensitivity: *mut f64, _n_sensitivity: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetAdjointDerivative, "providesAdjointDerivatives = false") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: $crate::ffi3::Fmi3Instance) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::EnterConfigurationMode, "this FMU has no structural parameters") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: $crate::ffi3::Fmi3Instance) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::ExitConfigurationMode, "this FMU has no structural parameters") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetIntervalDecimal(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, intervals: *mut f64, qualifiers: *mut $crate::ffi3::Fmi3IntervalQualifier) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::get_interval_decimal::<$model>(c, vr, nvr, intervals, qualifiers) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetIntervalFraction(c: $crate::ffi3::Fmi3Instance, _vr: *const $crate::ffi3::Fmi3ValueReference, _nvr: usize, _counters: *mut u64, _resolutions: *mut u64, _qualifiers: *mut $crate::ffi3::Fmi3IntervalQualifier) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetIntervalFraction, "this FMU declares no clocks") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetShiftDecimal(c: $crate::ffi3::Fmi3Instance, vr: *const $crate::ffi3::Fmi3ValueReference, nvr: usize, shifts: *mut f64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::get_shift_decimal::<$model>(c, vr, nvr, shifts) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetShiftFraction(c: $crate::ffi3::Fmi3Instance, _vr: *const $crate::ffi3::Fmi3ValueReference, _nvr: usize, _counters: *mut u64, _resolutions: *mut u64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetShiftFraction, "this FMU declares no clocks") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetIntervalDecimal(c: $crate::ffi3::Fmi3Instance, _vr: *const $crate::ffi3::Fmi3ValueReference, _nvr: usize, _intervals: *const f64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::SetIntervalDecimal, "this FMU declares no clocks") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetIntervalFraction(c: $crate::ffi3::Fmi3Instance, _vr: *const $crate::ffi3::Fmi3ValueReference, _nvr: usize, _counters: *const u64, _resolutions: *const u64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::SetIntervalFraction, "this FMU declares no clocks") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetShiftDecimal(c: $crate::ffi3::Fmi3Instance, _vr: *const $crate::ffi3::Fmi3ValueReference, _nvr: usize, _shifts: *const f64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::SetShiftDecimal, "this FMU declares no clocks") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetShiftFraction(c: $crate::ffi3::Fmi3Instance, _vr: *const $crate::ffi3::Fmi3ValueReference, _nvr: usize, _counters: *const u64, _resolutions: *const u64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::SetShiftFraction, "this FMU declares no clocks") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: $crate::ffi3::Fmi3Instance) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::EvaluateDiscreteStates, "providesEvaluateDiscreteStates = false") }
        }

        #[unsafe(no_mangle)]
        #[allow(clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3UpdateDiscreteStates(c: $crate::ffi3::Fmi3Instance, discrete_states_need_update: *mut $crate::ffi3::Fmi3Boolean, terminate_simulation: *mut $crate::ffi3::Fmi3Boolean, nominals_of_continuous_states_changed: *mut $crate::ffi3::Fmi3Boolean, values_of_continuous_states_changed: *mut $crate::ffi3::Fmi3Boolean, next_event_time_defined: *mut $crate::ffi3::Fmi3Boolean, next_event_time: *mut f64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::update_discrete_states::<$model>(c, discrete_states_need_update, terminate_simulation, nominals_of_continuous_states_changed, values_of_continuous_states_changed, next_event_time_defined, next_event_time) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: $crate::ffi3::Fmi3Instance) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::EnterContinuousTimeMode, "Model Exchange only; this FMU implements Co-Simulation") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3CompletedIntegratorStep(c: $crate::ffi3::Fmi3Instance, _no_set_fmu_state_prior_to_current_point: $crate::ffi3::Fmi3Boolean, _enter_event_mode: *mut $crate::ffi3::Fmi3Boolean, _terminate_simulation: *mut $crate::ffi3::Fmi3Boolean) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::CompletedIntegratorStep, "Model Exchange only; this FMU implements Co-Simulation") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetTime(c: $crate::ffi3::Fmi3Instance, _time: f64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::SetTime, "Model Exchange only; this FMU implements Co-Simulation") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetContinuousStates(c: $crate::ffi3::Fmi3Instance, _continuous_states: *const f64, _n_continuous_states: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::SetContinuousStates, "Model Exchange only; this FMU implements Co-Simulation") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(c: $crate::ffi3::Fmi3Instance, _values: *mut f64, _n: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetContinuousStateDerivatives, "Model Exchange only; this FMU implements Co-Simulation") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetEventIndicators(c: $crate::ffi3::Fmi3Instance, _values: *mut f64, _n: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetEventIndicators, "Model Exchange only; this FMU implements Co-Simulation") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetContinuousStates(c: $crate::ffi3::Fmi3Instance, _values: *mut f64, _n: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetContinuousStates, "Model Exchange only; this FMU implements Co-Simulation") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(c: $crate::ffi3::Fmi3Instance, _values: *mut f64, _n: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetNominalsOfContinuousStates, "Model Exchange only; this FMU implements Co-Simulation") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: $crate::ffi3::Fmi3Instance, _n: *mut usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetNumberOfEventIndicators, "Model Exchange only; this FMU implements Co-Simulation") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: $crate::ffi3::Fmi3Instance, _n: *mut usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetNumberOfContinuousStates, "Model Exchange only; this FMU implements Co-Simulation") }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterStepMode(c: $crate::ffi3::Fmi3Instance) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::enter_step_mode::<$model>(c) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetOutputDerivatives(c: $crate::ffi3::Fmi3Instance, _vr: *const $crate::ffi3::Fmi3ValueReference, _nvr: usize, _orders: *const i32, _values: *mut f64, _n_values: usize) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::GetOutputDerivatives, "maxOutputDerivativeOrder = 0") }
        }

        #[unsafe(no_mangle)]
        #[allow(clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3DoStep(c: $crate::ffi3::Fmi3Instance, current_communication_point: f64, communication_step_size: f64, no_set_fmu_state_prior_to_current_point: $crate::ffi3::Fmi3Boolean, event_handling_needed: *mut $crate::ffi3::Fmi3Boolean, terminate_simulation: *mut $crate::ffi3::Fmi3Boolean, early_return: *mut $crate::ffi3::Fmi3Boolean, last_successful_time: *mut f64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::do_step::<$model>(c, current_communication_point, communication_step_size, no_set_fmu_state_prior_to_current_point, event_handling_needed, terminate_simulation, early_return, last_successful_time) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ActivateModelPartition(c: $crate::ffi3::Fmi3Instance, _clock_reference: $crate::ffi3::Fmi3ValueReference, _activation_time: f64) -> $crate::ffi3::Fmi3Status {
            // SAFETY: the caller's contract is the FMI standard's, forwarded unchanged.
            unsafe { $crate::ffi3::unsupported::<$model>(c, $crate::fmi3::Function3::ActivateModelPartition, "Scheduled Execution only; this FMU implements Co-Simulation") }
        }

    };
}
