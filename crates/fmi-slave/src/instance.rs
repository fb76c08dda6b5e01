//! One FMU instance in safe Rust: the FMI 2.0 Co-Simulation state machine, the value store
//! with its access rules (`access.rs`), lazy output evaluation, and logging. The `extern "C"`
//! shell in `ffi.rs` turns C pointers into slices and calls these methods.

use super::access::{
    Access, Call, Family, Operation, Refusal, Verdict, is_item, open_and_finite, read_refusal,
    writable,
};
use super::fmu_state::Snapshot;
use super::model::{Log, Model, RestoredTimes, Step, first_non_finite};
pub use super::state_machine::{Function, State};
use super::time;
use super::variables::{Causality, VarType};
use std::ops::Range;

/// `fmi2Status` (and `fmi3Status`): one definition for the whole project.
pub use fsmc_fmi::Status;

/// Log categories declared in modelDescription.xml.
pub const LOG_CATEGORIES: [(&str, &str); 4] = [
    ("logEvents", "Information: initialization, steps, resets"),
    ("logStatusWarning", "Warnings: the FMU continues"),
    ("logStatusError", "Errors: the call failed"),
    ("logStatusFatal", "Fatal errors: the instance is unusable"),
];

/// Where log messages go: the host's logger through the FFI shell, or a test's buffer.
pub trait LogSink {
    fn log(&mut self, status: Status, category: &'static str, message: &str);
}

/// `fmi2StatusKind`
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatusKind {
    DoStepStatus,
    PendingStatus,
    LastSuccessfulTime,
    Terminated,
    Unknown(u32),
}

impl StatusKind {
    pub fn from_c(kind: u32) -> StatusKind {
        match kind {
            0 => StatusKind::DoStepStatus,
            1 => StatusKind::PendingStatus,
            2 => StatusKind::LastSuccessfulTime,
            3 => StatusKind::Terminated,
            other => StatusKind::Unknown(other),
        }
    }
}

/// Copies `block` to `saved` (same length). Blocks of up to eight values (the FSMC's four
/// outputs, a plant's states and disturbance) are copied without a loop, where
/// `copy_from_slice` calls `memcpy`.
#[inline(always)]
fn save_block(saved: &mut [f64], block: &[f64]) {
    if let (Ok(saved), Ok(block)) = (
        <&mut [f64; 4]>::try_from(&mut *saved),
        <&[f64; 4]>::try_from(block),
    ) {
        *saved = *block;
        return;
    }
    match saved.len() {
        1 => save_values::<1>(saved, block),
        2 => save_values::<2>(saved, block),
        3 => save_values::<3>(saved, block),
        5 => save_values::<5>(saved, block),
        6 => save_values::<6>(saved, block),
        7 => save_values::<7>(saved, block),
        8 => save_values::<8>(saved, block),
        _ => saved.copy_from_slice(block),
    }
}

/// [`save_block`] of `N` values.
#[inline(always)]
fn save_values<const N: usize>(saved: &mut [f64], block: &[f64]) {
    match (
        <&mut [f64; N]>::try_from(&mut *saved),
        <&[f64; N]>::try_from(block),
    ) {
        (Ok(saved), Ok(block)) => *saved = *block,
        _ => saved.copy_from_slice(block),
    }
}

/// From the first to the last of ascending value references (empty if there are none).
fn span(mut vrs: impl Iterator<Item = usize>) -> Range<usize> {
    match vrs.next() {
        Some(first) => first..vrs.last().unwrap_or(first) + 1,
        None => 0..0,
    }
}

const LENGTH_MISMATCH: &str = "value reference and value arrays differ in length";

/// Where [`Instance`] keeps the calculated block's values before a calculation.
enum Previous {
    /// The block is the store's first four values (the FSMC's outputs): saved and checked
    /// at offsets the compiler knows, without the general block's length tests.
    FirstFour([f64; 4]),
    /// Any other block, as long as it.
    Block(Box<[f64]>),
}

impl Previous {
    fn values_mut(&mut self) -> &mut [f64] {
        match self {
            Previous::FirstFour(values) => values,
            Previous::Block(values) => values,
        }
    }
}

/// One FMU instance: the state machine and value store around a model. Generic over the
/// model rather than holding a `Box<dyn Model>`: the FFI shell names the binary's model
/// type, so `calculate` and `do_step` are static calls that inline into `fmi2GetReal` and
/// `fmi2DoStep`, and the law's result does not cross a call through memory (see
/// docs/performance.md, "Why the FMI layer is generic over its model").
pub struct Instance<M: Model> {
    name: String,
    model: M,
    values: Vec<f64>,
    state: State,
    logger: Logger,
    start_time: f64,
    time: f64,
    /// The stop time of `fmi2SetupExperiment`, infinite when none was given: no step may
    /// end after it.
    stop_time: f64,
    /// Parameters changed since the model was last configured.
    config_stale: bool,
    /// Inputs or state changed since outputs were last calculated.
    outputs_stale: bool,
    /// The last step's end, for `fmi2LastSuccessfulTime`.
    last_successful_time: f64,
    /// The span of value references from the first to the last that [`Model::calculate`]
    /// writes (outputs, locals, calculated parameters): only this block is saved, checked
    /// and restored around a calculation. Parameters and inputs inside it are harmless:
    /// `calculate` leaves them alone, and they are finite (checked when set; their start
    /// values by [`VariableTable::push`]).
    calculated: Range<usize>,
    /// The values of `calculated` before the last calculation (allocated once): they are
    /// put back if the calculation produced a non-finite value.
    previous: Previous,
    /// The access rules of each value reference (index), from the model's variable table.
    access: Box<[Access]>,
    /// Set by a layer of another FMI version around this instance (the FMI 3.0 one): the
    /// name of the function it is serving and of its own state, for the messages.
    naming: Option<Naming>,
}

/// The names a message uses for the current call when another FMI version's layer drives the
/// instance (`fmi3GetFloat64` in StepMode rather than `fmi2GetReal` in StepComplete).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Naming {
    pub function: &'static str,
    pub state: &'static str,
}

/// The sink and the logging settings of an instance; also the [`Log`] its model writes to
/// (a field, so that a step passes a pointer to it instead of building a log on the stack).
/// A model's warning is only logged (category `logStatusWarning`): the call still returns
/// fmi2OK, because strict hosts stop on a returned fmi2Warning (docs/sample-clock.md,
/// "Status discipline").
struct Logger {
    sink: Box<dyn LogSink>,
    logging_on: bool,
    /// Which categories pass when logging is on (indices into [`LOG_CATEGORIES`]).
    categories_on: [bool; LOG_CATEGORIES.len()],
}

impl Logger {
    fn events_on(&self) -> bool {
        self.logging_on && self.categories_on[0]
    }
}

impl Log for Logger {
    fn warning(&mut self, message: &str) {
        self.sink.log(Status::Warning, "logStatusWarning", message);
    }
    fn info(&mut self, message: &str) {
        if self.events_on() {
            self.sink.log(Status::Ok, "logEvents", message);
        }
    }
}

/// A log that drops everything (for putting a model back after a refused restore).
struct Quiet;

impl Log for Quiet {
    fn warning(&mut self, _: &str) {}
    fn info(&mut self, _: &str) {}
}

type CallResult = Result<Status, String>;

impl<M: Model> Instance<M> {
    pub fn new(name: &str, model: M, sink: Box<dyn LogSink>, logging_on: bool) -> Instance<M> {
        let values = model.variables().start_values();
        let access = Access::table(model.variables());
        let calculated = span(
            model
                .variables()
                .iter()
                .filter(|(_, v)| !matches!(v.causality, Causality::Parameter | Causality::Input))
                .map(|(vr, _)| vr as usize),
        );
        let previous = if calculated == (0..4) {
            Previous::FirstFour([0.0; 4])
        } else {
            Previous::Block(vec![0.0; calculated.len()].into_boxed_slice())
        };
        Instance {
            name: name.to_string(),
            model,
            values,
            state: State::Instantiated,
            logger: Logger {
                sink,
                logging_on,
                categories_on: [true; LOG_CATEGORIES.len()],
            },
            start_time: 0.0,
            time: 0.0,
            stop_time: f64::INFINITY,
            config_stale: true,
            outputs_stale: true,
            last_successful_time: 0.0,
            calculated,
            previous,
            access,
            naming: None,
        }
    }

    /// The names the messages of the next calls use (`None`: this layer's own, FMI 2.0).
    #[inline]
    pub fn set_naming(&mut self, naming: Option<Naming>) {
        self.naming = naming;
    }

    /// The value store as it is (start values in Instantiated), for a layer that reads it in
    /// a state this one does not allow reads in.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Enters the Error state without a message, for a layer that refused a call itself
    /// (and logged why): the snapshot of an instance that failed says so.
    pub fn mark_failed(&mut self) {
        if self.state != State::Fatal {
            self.state = State::Error;
        }
    }

    fn state_name(&self) -> &'static str {
        self.naming.map_or(self.state.name(), |n| n.state)
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn state(&self) -> State {
        self.state
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// The start time of the experiment (0 before initialization).
    pub fn start_time(&self) -> f64 {
        self.start_time
    }

    pub fn model(&self) -> &M {
        &self.model
    }

    /// Logs an error of `function` (always passed to the host, whatever the logging flags).
    pub fn log_error(&mut self, function: Function, message: &str) {
        let name = self.naming.map_or(function.name(), |n| n.function);
        let text = format!("{name}: {message}");
        self.logger.sink.log(Status::Error, "logStatusError", &text);
    }

    fn log_info(&mut self, message: &str) {
        self.logger.info(message);
    }

    /// Runs `body` if `function` is allowed in the current state; an error from it is logged
    /// with the function's name and moves the instance to the Error state.
    pub fn call(
        &mut self,
        function: Function,
        body: impl FnOnce(&mut Self) -> CallResult,
    ) -> Status {
        if self.state as u16 & function.allowed_states() == 0 {
            return self.illegal_call(function);
        }
        match body(self) {
            Ok(status) => status,
            Err(message) => self.fail(function, &message),
        }
    }

    /// Logs and enters the Error state (Fatal stays Fatal).
    #[cold]
    #[inline(never)]
    pub fn fail(&mut self, function: Function, message: &str) -> Status {
        self.log_error(function, message);
        if self.state != State::Fatal {
            self.state = State::Error;
        }
        Status::Error
    }

    /// Logs an error of `function` and returns fmi2Error, leaving the state as it is: for a
    /// request that is refused without touching the instance (an unknown log category, a
    /// forged FMU state), so the host can go on with it.
    #[cold]
    #[inline(never)]
    pub fn refuse(&mut self, function: Function, message: &str) -> Status {
        self.log_error(function, message);
        Status::Error
    }

    /// Marks the instance unusable after a panic inside the model.
    pub fn poison(&mut self, function: Function, message: &str) {
        self.log_error(function, &format!("internal error: {message}"));
        self.state = State::Error;
    }

    /// An unknown category refuses the call (fmi2Error) and changes nothing, the logging
    /// settings included: the instance stays usable, as in the Reference FMUs.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        self.call(Function::SetDebugLogging, |inst| {
            let mut enabled = [categories.is_empty(); LOG_CATEGORIES.len()];
            for category in categories {
                match LOG_CATEGORIES.iter().position(|(c, _)| c == category) {
                    Some(i) => enabled[i] = true,
                    None => {
                        let message = format!(
                            "unknown log category \"{category}\" (declared: {}); nothing changed",
                            LOG_CATEGORIES.map(|(c, _)| c).join(", ")
                        );
                        return Ok(inst.refuse(Function::SetDebugLogging, &message));
                    }
                }
            }
            inst.logger.logging_on = on;
            inst.logger.categories_on = enabled;
            Ok(Status::Ok)
        })
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        self.call(Function::SetupExperiment, |inst| {
            if !start.is_finite() {
                return Err(format!("start time {start} is not finite"));
            }
            if let Some(stop) = stop {
                if stop.is_nan() || stop < start {
                    return Err(format!("stop time {stop} is before start time {start}"));
                }
            }
            if let Some(tol) = tolerance {
                if !(tol.is_finite() && tol > 0.0) {
                    return Err(format!("tolerance {tol} must be positive"));
                }
            }
            inst.start_time = start;
            inst.time = start;
            inst.stop_time = stop.unwrap_or(f64::INFINITY);
            inst.last_successful_time = start;
            Ok(Status::Ok)
        })
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        self.call(Function::EnterInitializationMode, |inst| {
            inst.state = State::InitializationMode;
            inst.time = inst.start_time;
            inst.config_stale = true;
            inst.outputs_stale = true;
            let message = format!("initialization mode at t = {}", inst.time);
            inst.log_info(&message);
            Ok(Status::Ok)
        })
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        self.call(Function::ExitInitializationMode, |inst| {
            // The outputs were initial values up to here; from now on they are computed by
            // the configured model (whose checks run now).
            inst.outputs_stale = true;
            inst.refresh()?;
            inst.state = State::StepComplete;
            Ok(Status::Ok)
        })
    }

    /// Configures the model if parameters changed and recalculates outputs if stale.
    #[inline(always)]
    fn refresh(&mut self) -> Result<(), String> {
        if self.config_stale {
            self.configure_model()?;
        }
        if self.outputs_stale {
            self.recalculate()?;
        }
        Ok(())
    }

    /// Builds the model from the parameters in the value store (once per change of a
    /// parameter: cold, so that the usual read falls through past it).
    #[cold]
    #[inline(never)]
    fn configure_model(&mut self) -> Result<(), String> {
        self.model
            .configure(&self.values, &mut self.logger)
            .map_err(|e| format!("invalid parameters: {e}"))?;
        self.config_stale = false;
        self.outputs_stale = true;
        Ok(())
    }

    /// Calculates the outputs. A model that produced a non-finite value has left its valid
    /// range: that is an error, and the last consistent values are kept, because getters in
    /// the Error state must not hand out that NaN.
    #[inline(always)]
    fn recalculate(&mut self) -> Result<(), String> {
        // The span as its start and the saved copy's length (the same as the span's), and
        // the store's slice, in locals: the model's writes through `values` cannot change
        // them, so the check after the calculation tests no length again.
        if let Previous::FirstFour(previous) = &mut self.previous {
            // The store holds the whole table, so its first four values exist. One slice
            // for the save, the calculation and the check: the store's length is read once.
            let values = &mut self.values[..];
            *previous = *values.first_chunk::<4>().expect("four calculated values");
            if let Some(k) = self.model.calculate_first_four(self.time, values) {
                return Err(self.reject_calculation(k));
            }
            self.outputs_stale = false;
            return Ok(());
        }
        let (start, saved) = (self.calculated.start, self.previous.values_mut());
        let values = &mut self.values[..];
        save_block(saved, &values[start..][..saved.len()]);
        self.model.calculate(self.time, values);
        if let Some(k) = first_non_finite(&values[start..][..saved.len()]) {
            return Err(self.reject_calculation(k));
        }
        self.outputs_stale = false;
        Ok(())
    }

    /// The outputs in Initialization Mode ([`Model::calculate_initial`]), from the parameters
    /// and inputs as they are, without configuring the model: the host may set the
    /// parameters one by one, through sets that are not consistent yet (`u_min` above the old
    /// `u_max` before it raises `u_max`), and fmi2ExitInitializationMode checks them. A
    /// non-finite value refuses the read (fmi2Error, the instance stays in Initialization
    /// Mode) and the previous values are kept.
    #[cold]
    #[inline(never)]
    fn calculate_initial(&mut self) -> Result<(), String> {
        save_block(
            self.previous.values_mut(),
            &self.values[self.calculated.clone()],
        );
        self.model.calculate_initial(self.time, &mut self.values);
        if let Some(k) = first_non_finite(&self.values[self.calculated.clone()]) {
            return Err(self.reject_calculation(k));
        }
        Ok(())
    }

    /// Puts the calculated values back as they were and says that the `k`-th of them was
    /// not finite.
    #[cold]
    #[inline(never)]
    fn reject_calculation(&mut self, k: usize) -> String {
        let vr = (self.calculated.start + k) as u32;
        let value = self.values[vr as usize];
        self.values[self.calculated.clone()].copy_from_slice(self.previous.values_mut());
        let name = self
            .model
            .variables()
            .get(vr)
            .map_or("?", |v| v.name.as_str());
        format!(
            "{name} (vr {vr}) became {value} at t = {}: the model left its valid range",
            self.time
        )
    }

    pub fn terminate(&mut self) -> Status {
        self.call(Function::Terminate, |inst| {
            inst.state = State::Terminated;
            let message = format!("terminated at t = {}", inst.time);
            inst.log_info(&message);
            Ok(Status::Ok)
        })
    }

    /// Back to the state right after instantiation: start values, time, model state.
    pub fn reset(&mut self) -> Status {
        self.call(Function::Reset, |inst| {
            inst.values = inst.model.variables().start_values();
            inst.state = State::Instantiated;
            inst.start_time = 0.0;
            inst.time = 0.0;
            inst.stop_time = f64::INFINITY;
            inst.last_successful_time = 0.0;
            inst.config_stale = true;
            inst.outputs_stale = true;
            inst.log_info("reset");
            Ok(Status::Ok)
        })
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        self.get_values(Function::GetReal, Family::Real, vrs, out, |v| v)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.get_values(Function::GetInteger, Family::Integer, vrs, out, |v| {
            v as i32
        })
    }

    #[inline(always)]
    fn get_values<T>(
        &mut self,
        function: Function,
        family: Family,
        vrs: &[u32],
        out: &mut [T],
        from_f64: impl Fn(f64) -> T,
    ) -> Status {
        // Each rule is decided once, here; a refusal is worded on the cold path from that
        // decision.
        if self.state as u16 & function.allowed_states() == 0 {
            return self.illegal_call(function);
        }
        if vrs.len() != out.len() {
            return self.length_mismatch(function);
        }
        // In Error/Terminated the last consistent values are returned as they are.
        if self.state == State::StepComplete {
            if let Err(message) = self.refresh() {
                return self.fail(function, &message);
            }
        } else if self.state == State::InitializationMode {
            if let Err(message) = self.calculate_initial() {
                return self.refuse(function, &message);
            }
        }
        // Each value reference is checked as it is copied (one pass); the output array's
        // content is unspecified when the call fails. The lookup that accepts a value
        // reference also says why it refuses one: the cold path only words it.
        let access = &self.access[..];
        let values = &self.values[..access.len()];
        let call = Call::of(family, Operation::Read);
        for (&vr, out) in vrs.iter().zip(out) {
            let verdict = access.get(vr as usize).map(|a| a.verdicts[call.0]);
            if verdict != Some(Verdict::Open) {
                return self.refuse_value(function, family, vr, read_refusal(verdict));
            }
            *out = from_f64(values[vr as usize]);
        }
        Status::Ok
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        if vrs.len() != values.len() {
            return self.length_mismatch(Function::SetReal);
        }
        self.set_values(Function::SetReal, Family::Real, vrs, values, |v| v)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        if vrs.len() != values.len() {
            return self.length_mismatch(Function::SetInteger);
        }
        self.set_values(
            Function::SetInteger,
            Family::Integer,
            vrs,
            values,
            f64::from,
        )
    }

    /// The arrays of a Get/Set call differ in length (the state is checked first).
    #[cold]
    #[inline(never)]
    fn length_mismatch(&mut self, function: Function) -> Status {
        self.call(function, |_| Err(LENGTH_MISMATCH.into()))
    }

    #[inline(always)]
    /// `vrs` and `values` have the same length (checked by the caller).
    fn set_values<T: Copy>(
        &mut self,
        function: Function,
        family: Family,
        vrs: &[u32],
        values: &[T],
        to_f64: impl Fn(T) -> f64,
    ) -> Status {
        // As in `get_values`, each rule decided once; the request is checked whole first, so
        // that a refused one changes nothing.
        if self.state as u16 & function.allowed_states() == 0 {
            return self.illegal_call(function);
        }
        let operation = if self.state == State::StepComplete {
            Operation::SetAfterInit
        } else {
            Operation::SetBeforeInit
        };
        let call = Call::of(family, operation);
        let access = &self.access[..];
        // The usual request (every value reference open, every value finite) passes one test
        // per value reference; any other goes through all the rules, which accept it (an
        // enumeration's items) or give the first value reference they refuse and why.
        // The same pass notes whether a parameter is set, so that the store loop does not
        // read the access table again.
        let mut parameter = false;
        for (&vr, &value) in vrs.iter().zip(values) {
            let Some(a) = open_and_finite(access, vr, call, to_f64(value)) else {
                return self.set_values_otherwise(function, family, call, vrs, values, to_f64);
            };
            parameter |= a.parameter;
        }
        // The bits that differ from the stored values, gathered: a value changed if any.
        let mut differing = 0;
        let store = &mut self.values[..access.len()];
        for (&vr, &value) in vrs.iter().zip(values) {
            let value = to_f64(value);
            differing |= store[vr as usize].to_bits() ^ value.to_bits();
            store[vr as usize] = value;
        }
        self.note_stored(parameter, differing != 0);
        Status::Ok
    }

    /// A Set request that is not the usual one: all the rules, which accept it (an
    /// enumeration's items) or give the first value reference they refuse and why. Off the
    /// usual path, so that no call returns into it.
    #[cold]
    #[inline(never)]
    fn set_values_otherwise<T: Copy>(
        &mut self,
        function: Function,
        family: Family,
        call: Call,
        vrs: &[u32],
        values: &[T],
        to_f64: impl Fn(T) -> f64,
    ) -> Status {
        if let Some((vr, refusal)) = self.first_refused(call, vrs, values, &to_f64) {
            return self.refuse_value(function, family, vr, refusal);
        }
        self.store_values(vrs, values, to_f64)
    }

    /// Stores an accepted Set request (`vrs` known and of the same length as `values`).
    #[inline(always)]
    fn store_values<T: Copy>(
        &mut self,
        vrs: &[u32],
        values: &[T],
        to_f64: impl Fn(T) -> f64,
    ) -> Status {
        // Whether any of the value references set is a parameter: one test after the loop.
        let (mut parameter, mut changed) = (false, false);
        let access = &self.access[..];
        let store = &mut self.values[..access.len()];
        for (&vr, &value) in vrs.iter().zip(values) {
            let value = to_f64(value);
            parameter |= access[vr as usize].parameter;
            changed |= store[vr as usize].to_bits() != value.to_bits();
            store[vr as usize] = value;
        }
        self.note_stored(parameter, changed);
        Status::Ok
    }

    /// After a Set request is stored: whether it set a `parameter` and whether it `changed`
    /// a value.
    #[inline(always)]
    fn note_stored(&mut self, parameter: bool, changed: bool) {
        if parameter {
            self.config_stale = true;
        }
        // A host that sets the inputs it set before (held inputs) keeps the outputs
        // calculated for them.
        if changed {
            self.outputs_stale = true;
        }
    }

    /// The first value reference of a Set request that [`writable`] refuses, and why.
    #[cold]
    #[inline(never)]
    fn first_refused<T: Copy>(
        &self,
        call: Call,
        vrs: &[u32],
        values: &[T],
        to_f64: impl Fn(T) -> f64,
    ) -> Option<(u32, Refusal)> {
        let variables = self.model.variables();
        vrs.iter().zip(values).find_map(|(&vr, &value)| {
            let verdict = self.access.get(vr as usize).map(|a| a.verdicts[call.0]);
            writable(verdict, variables, vr, to_f64(value))
                .err()
                .map(|refusal| (vr, refusal))
        })
    }

    /// A call in a state the standard does not allow it in.
    #[cold]
    #[inline(never)]
    fn illegal_call(&mut self, function: Function) -> Status {
        let message = format!("illegal call in state {}", self.state_name());
        self.fail(function, &message)
    }

    /// A value reference of a Get/Set call that the rules refused, worded from the refusal.
    #[cold]
    #[inline(never)]
    fn refuse_value(
        &mut self,
        function: Function,
        family: Family,
        vr: u32,
        refusal: Refusal,
    ) -> Status {
        let message = self.refusal_message(family, vr, refusal);
        self.fail(function, &message)
    }

    /// The words for a refusal at `vr`.
    fn refusal_message(&self, family: Family, vr: u32, refusal: Refusal) -> String {
        let variables = self.model.variables();
        let unknown = || {
            format!(
                "unknown value reference {vr} (the model has {} Real variables)",
                variables.len()
            )
        };
        // An unknown value reference is not in the table (the access table is made from it).
        let Some(v) = variables.get(vr) else {
            return unknown();
        };
        match refusal {
            Refusal::Unknown => unknown(),
            Refusal::OtherType => format!(
                "{} (vr {vr}) is a {} variable, not {}",
                v.name,
                v.ty.access_name(),
                family.name()
            ),
            Refusal::NotSettable => format!(
                "{} (vr {vr}) is a {} {} variable and cannot be set in state {}",
                v.name,
                v.variability.as_str(),
                v.causality.as_str(),
                self.state_name()
            ),
            Refusal::NotFinite(value) => {
                format!("{} (vr {vr}): value {value} is not finite", v.name)
            }
            Refusal::NotAnItem(e, value) => {
                let enumeration = &variables.enumerations()[e];
                let items: Vec<String> = enumeration
                    .items
                    .iter()
                    .map(|(name, item, _)| format!("{name} = {item}"))
                    .collect();
                format!(
                    "{} (vr {vr}): {value} is not an item of {} ({})",
                    v.name,
                    enumeration.name,
                    items.join(", ")
                )
            }
        }
    }

    /// `value` is an item of enumeration `e`.
    fn is_item(&self, e: usize, value: f64) -> bool {
        is_item(self.model.variables().enumerations(), e, value)
    }

    /// Get/Set for types this layer has no variables of: an empty request succeeds, any value
    /// reference is unknown.
    pub fn no_variables_of_type(
        &mut self,
        function: Function,
        type_name: &str,
        vrs: &[u32],
    ) -> Status {
        self.call(function, |_| match vrs.first() {
            None => Ok(Status::Ok),
            Some(vr) => Err(format!(
                "unknown value reference {vr}: the model has no {type_name} variables"
            )),
        })
    }

    /// A copy of everything that makes this instance what it is now (`fmi2GetFMUstate`; the
    /// caller checks the state machine through [`Instance::call`]).
    pub fn snapshot(&self) -> Snapshot {
        let mut model_state = Vec::new();
        if !self.config_stale {
            self.model.save_state(&mut model_state);
        }
        Snapshot {
            state: self.state,
            start_time: self.start_time,
            time: self.time,
            stop_time: (self.stop_time != f64::INFINITY).then_some(self.stop_time),
            last_successful_time: self.last_successful_time,
            config_stale: self.config_stale,
            outputs_stale: self.outputs_stale,
            values: self.values.clone(),
            model_state,
        }
    }

    /// Puts the instance back where `snapshot` was taken (`fmi2SetFMUstate`), after checking
    /// it as strictly as a fresh instance would be: a state of the FMI state machine this
    /// instance can be in and the times and flags that go with it ([`Snapshot::check`]),
    /// every value of its type (an enumeration item, an integer), the parameters through the
    /// model's own checks (`configure`: the design checks), the model state through
    /// `restore_state`, and outputs that the model computes again bit for bit from that state
    /// (a buffer's outputs are never taken on trust). A snapshot that fails is refused with
    /// the reason and the instance is exactly as before (the caller refuses the call without
    /// moving to the Error state).
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<Status, String> {
        if snapshot.values.len() != self.values.len() {
            return Err(format!(
                "the FMU state has {} values, this instance has {}",
                snapshot.values.len(),
                self.values.len()
            ));
        }
        snapshot.check()?;
        self.check_values(&snapshot.values)?;
        if !snapshot.config_stale {
            let current = self.snapshot();
            if let Err(e) = self.load_model(snapshot) {
                self.reload_model(&current);
                return Err(e);
            }
        }
        self.state = snapshot.state;
        self.start_time = snapshot.start_time;
        self.time = snapshot.time;
        self.stop_time = snapshot.stop_time.unwrap_or(f64::INFINITY);
        self.last_successful_time = snapshot.last_successful_time;
        self.config_stale = snapshot.config_stale;
        self.outputs_stale = snapshot.outputs_stale;
        self.values.copy_from_slice(&snapshot.values);
        let message = format!("FMU state restored (t = {})", self.time);
        self.log_info(&message);
        Ok(Status::Ok)
    }

    /// Every value of a snapshot as `fmi2Set*` would accept it: an enumeration's value one of
    /// its items, an Integer's an integer. (Finiteness is checked when the bytes are read.)
    fn check_values(&self, values: &[f64]) -> Result<(), String> {
        for (vr, v) in self.model.variables().iter() {
            let value = values[vr as usize];
            let valid = match v.ty {
                VarType::Real => value.is_finite(),
                VarType::Integer => value.fract() == 0.0 && value.abs() <= i32::MAX as f64,
                VarType::Enumeration(e) => self.is_item(e, value),
            };
            if !valid {
                return Err(format!(
                    "the FMU state's {} (vr {vr}) = {} is not a value of type {}",
                    v.name,
                    fsmc_numbers::Readable(value),
                    v.ty.access_name()
                ));
            }
        }
        Ok(())
    }

    /// Configures the model from the snapshot's parameters, restores its state, and checks
    /// the snapshot's outputs against the model's (if they were current).
    fn load_model(&mut self, snapshot: &Snapshot) -> Result<(), String> {
        self.model
            .configure(&snapshot.values, &mut self.logger)
            .map_err(|e| format!("the FMU state's parameters are invalid: {e}"))?;
        self.model
            .restore_state(
                &snapshot.model_state,
                RestoredTimes {
                    start: snapshot.start_time,
                    time: snapshot.time,
                },
            )
            .map_err(|e| format!("cannot restore the model state: {e}"))?;
        if !snapshot.outputs_stale {
            let mut computed = snapshot.values.clone();
            if snapshot.state == State::InitializationMode {
                self.model.calculate_initial(snapshot.time, &mut computed);
            } else {
                self.model.calculate(snapshot.time, &mut computed);
            }
            let span = self.calculated.clone();
            let differs = computed[span.clone()]
                .iter()
                .zip(&snapshot.values[span.clone()])
                .position(|(a, b)| a.to_bits() != b.to_bits());
            if let Some(k) = differs {
                let vr = (span.start + k) as u32;
                let name = self
                    .model
                    .variables()
                    .get(vr)
                    .map_or("?", |v| v.name.as_str());
                return Err(format!(
                    "the FMU state's {name} (vr {vr}) = {} is not what its model state gives ({}): the state was forged or corrupted",
                    fsmc_numbers::Readable(snapshot.values[span.start + k]),
                    fsmc_numbers::Readable(computed[span.start + k])
                ));
            }
        }
        Ok(())
    }

    /// Puts the model back as `current` (a snapshot of this instance) had it, after a refused
    /// restore. `current` is a real state, so this succeeds; if it did not, the model would
    /// be configured again before its next use.
    fn reload_model(&mut self, current: &Snapshot) {
        if current.config_stale {
            return;
        }
        let reloaded = self
            .model
            .configure(&current.values, &mut Quiet)
            .and_then(|()| {
                self.model.restore_state(
                    &current.model_state,
                    RestoredTimes {
                        start: current.start_time,
                        time: current.time,
                    },
                )
            });
        if reloaded.is_err() {
            self.config_stale = true;
            self.outputs_stale = true;
        }
    }

    /// The number of values in the value store (for checking deserialized FMU states).
    pub fn value_count(&self) -> usize {
        self.values.len()
    }

    /// A function the model does not support (its capability flag is false).
    pub fn unsupported(&mut self, function: Function, why: &str) -> Status {
        self.call(function, |_| Err(format!("not supported: {why}")))
    }

    #[inline(always)]
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        // One test for the usual step (NaN and infinite `t` or `h` fail a comparison); a
        // refused step takes the checked path, which says why.
        let tolerance = time::tolerance(t, h);
        if !(self.state == State::StepComplete
            && h > 2.0 * tolerance
            && (t - self.time).abs() <= tolerance
            && t + h <= self.stop_time + tolerance)
        {
            return self.refuse_step(t, h);
        }
        // Outputs not stale: the last calculation was at this state with these inputs.
        let calculated = !self.outputs_stale;
        let step = Step {
            time: t,
            h,
            tolerance,
        };
        if let Err(message) = self
            .model
            .do_step(step, &self.values, calculated, &mut self.logger)
        {
            return self.fail(Function::DoStep, &message);
        }
        self.time = t + h;
        self.last_successful_time = self.time;
        self.outputs_stale = true;
        Status::Ok
    }

    /// Why `fmi2DoStep(t, h)` cannot run: the state, the step size, its resolution, the
    /// communication point, the stop time, in that order (docs/sample-clock.md).
    #[cold]
    #[inline(never)]
    fn refuse_step(&mut self, t: f64, h: f64) -> Status {
        self.call(Function::DoStep, |inst| {
            if !(h.is_finite() && h > 0.0) {
                return Err(format!(
                    "communication step size {h:e} must be positive and finite"
                ));
            }
            if !t.is_finite() {
                return Err(format!("communication point {t} is not finite"));
            }
            let tolerance = time::tolerance(t, h);
            if h <= 2.0 * tolerance {
                return Err(format!(
                    "communication step size {h:e} s is below the resolution of the time {t:e} s: \
                     steps there must be longer than {:e} s (twice the time tolerance; doubles \
                     near t are {:e} s apart)",
                    2.0 * tolerance,
                    time::ulp(t.abs() + h)
                ));
            }
            if (t - inst.time).abs() > tolerance {
                return Err(format!(
                    "communication point {t:e} does not match the FMU's time {:e} (difference \
                     {:e} s, tolerance {tolerance:e} s)",
                    inst.time,
                    t - inst.time
                ));
            }
            Err(format!(
                "at communication point {t:e} a step of {h:e} s was requested, but the stop \
                 time of fmi2SetupExperiment is {:e} (the step would end {:e} s after it)",
                inst.stop_time,
                t + h - inst.stop_time
            ))
        })
    }

    pub fn get_real_status(&mut self, kind: StatusKind, out: &mut f64) -> Status {
        self.call(Function::GetRealStatus, |inst| match kind {
            StatusKind::LastSuccessfulTime => {
                *out = inst.last_successful_time;
                Ok(Status::Ok)
            }
            other => inst.status_unavailable(other),
        })
    }

    pub fn get_boolean_status(&mut self, kind: StatusKind, out: &mut bool) -> Status {
        self.call(Function::GetBooleanStatus, |inst| match kind {
            StatusKind::Terminated => {
                // The FMU never asks the master to end the simulation.
                *out = false;
                Ok(Status::Ok)
            }
            other => inst.status_unavailable(other),
        })
    }

    /// A status kind this FMU has no value for: fmi2Discard, as the standard prescribes.
    pub fn status_unavailable(&mut self, kind: StatusKind) -> CallResult {
        let message = format!(
            "status {kind:?} is not available: this FMU completes every fmi2DoStep synchronously"
        );
        self.logger
            .sink
            .log(Status::Discard, "logStatusWarning", &message);
        Ok(Status::Discard)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::{Variable, VariableTable};
    use std::sync::{Arc, Mutex};

    /// y = k·x, with an internal integrator s of x: out2 = s.
    struct Gain {
        table: VariableTable,
        k: f64,
        s: f64,
    }

    impl Model for Gain {
        fn variables(&self) -> &VariableTable {
            &self.table
        }
        fn configure(&mut self, values: &[f64], _log: &mut dyn Log) -> Result<(), String> {
            if values[0] < 0.0 {
                return Err("k must not be negative".into());
            }
            self.k = values[0];
            self.s = 0.0;
            Ok(())
        }
        fn calculate(&mut self, _time: f64, values: &mut [f64]) {
            values[2] = self.k * values[1];
            values[3] = self.s;
        }
        fn save_state(&self, out: &mut Vec<f64>) {
            out.push(self.s);
        }
        fn restore_state(&mut self, state: &[f64], _times: RestoredTimes) -> Result<(), String> {
            self.s = state[0];
            Ok(())
        }
        fn do_step(
            &mut self,
            Step { h, .. }: Step,
            values: &[f64],
            _calculated: bool,
            _log: &mut dyn Log,
        ) -> Result<(), String> {
            self.s += h * values[1];
            Ok(())
        }
    }

    #[derive(Clone, Default)]
    struct Buffer(Arc<Mutex<Vec<String>>>);
    impl LogSink for Buffer {
        fn log(&mut self, status: Status, category: &'static str, message: &str) {
            self.0
                .lock()
                .unwrap()
                .push(format!("{status:?} {category} {message}"));
        }
    }

    fn instance() -> (Instance<Gain>, Buffer) {
        let mut table = VariableTable::new();
        table.push(Variable::parameter("k", 2.0, ""));
        table.push(Variable::input("x", 0.0, ""));
        table.push(Variable::output("y", "", vec![1]));
        table.push(Variable::output("s", "", vec![]));
        let mode = table.declare_enumeration(crate::variables::EnumerationType {
            name: "Mode".into(),
            description: String::new(),
            items: vec![
                ("a".into(), 1, String::new()),
                ("b".into(), 2, String::new()),
            ],
        });
        table.push(Variable::enumeration_parameter("mode", mode, 1, ""));
        let buffer = Buffer::default();
        let model = Gain {
            table,
            k: 0.0,
            s: 0.0,
        };
        (
            Instance::new("test", model, Box::new(buffer.clone()), false),
            buffer,
        )
    }

    fn initialized() -> (Instance<Gain>, Buffer) {
        let (mut i, b) = instance();
        assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        (i, b)
    }

    #[test]
    fn outputs_follow_inputs_set_in_the_same_step() {
        let (mut i, _) = initialized();
        assert_eq!(i.set_real(&[1], &[3.0]), Status::Ok);
        let mut y = [0.0];
        assert_eq!(i.get_real(&[2], &mut y), Status::Ok);
        assert_eq!(y[0], 6.0);
        assert_eq!(i.do_step(0.0, 0.5,), Status::Ok);
        let mut s = [0.0];
        i.get_real(&[3], &mut s);
        assert_eq!(s[0], 1.5);
    }

    #[test]
    fn illegal_call_is_logged_and_enters_error() {
        let (mut i, log) = instance();
        assert_eq!(i.do_step(0.0, 0.1), Status::Error);
        assert_eq!(i.state(), State::Error);
        let messages = log.0.lock().unwrap().join("\n");
        assert!(
            messages.contains("fmi2DoStep: illegal call in state Instantiated"),
            "{messages}"
        );
        assert_eq!(i.reset(), Status::Ok);
        assert_eq!(i.state(), State::Instantiated);
    }

    #[test]
    fn invalid_parameters_fail_at_exit_initialization() {
        let (mut i, log) = instance();
        assert_eq!(i.set_real(&[0], &[-1.0]), Status::Ok);
        i.setup_experiment(None, 0.0, None);
        i.enter_initialization_mode();
        assert_eq!(i.exit_initialization_mode(), Status::Error);
        assert!(
            log.0
                .lock()
                .unwrap()
                .last()
                .unwrap()
                .contains("k must not be negative")
        );
    }

    #[test]
    fn set_rules_and_values() {
        let (mut i, _) = initialized();
        assert_eq!(
            i.set_real(&[0], &[1.0]),
            Status::Error,
            "fixed parameter after init"
        );
        let (mut i, _) = initialized();
        assert_eq!(i.set_real(&[2], &[1.0]), Status::Error, "output");
        let (mut i, _) = initialized();
        assert_eq!(i.set_real(&[1], &[f64::NAN]), Status::Error, "NaN");
        let (mut i, _) = initialized();
        assert_eq!(i.set_real(&[9], &[1.0]), Status::Error, "unknown vr");
    }

    #[test]
    fn integer_and_enumeration_access() {
        let (mut i, log) = instance();
        let mut m = [0];
        assert_eq!(i.set_integer(&[4], &[2]), Status::Ok);
        assert_eq!(i.set_integer(&[4], &[3]), Status::Error, "not an item");
        assert!(
            log.0
                .lock()
                .unwrap()
                .last()
                .unwrap()
                .contains("not an item of Mode (a = 1, b = 2)")
        );
        let (mut i, _) = instance();
        i.setup_experiment(None, 0.0, None);
        i.enter_initialization_mode();
        assert_eq!(i.get_integer(&[4], &mut m), Status::Ok);
        assert_eq!(m, [1]);
        let mut r = [0.0];
        assert_eq!(
            i.get_real(&[4], &mut r),
            Status::Error,
            "Integer through GetReal"
        );
        let (mut i, _) = instance();
        assert_eq!(
            i.set_integer(&[0], &[1]),
            Status::Error,
            "Real through SetInteger"
        );
    }

    #[test]
    fn communication_point_is_checked_with_tolerance() {
        let (mut i, _) = initialized();
        assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
        assert_eq!(i.do_step(0.1 + 1e-15, 0.1), Status::Ok);
        assert_eq!(i.do_step(0.5, 0.1), Status::Error);
        let (mut i, _) = initialized();
        assert_eq!(i.do_step(0.0, 0.0), Status::Error);
        let (mut i, _) = initialized();
        assert_eq!(i.do_step(0.0, f64::NAN), Status::Error);
    }

    #[test]
    fn a_non_finite_output_is_an_error_and_never_returned() {
        let (mut i, log) = instance();
        assert_eq!(i.set_real(&[0], &[1e300]), Status::Ok);
        i.setup_experiment(None, 0.0, None);
        i.enter_initialization_mode();
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        assert_eq!(i.set_real(&[1], &[1e300]), Status::Ok);
        let mut y = [0.0];
        assert_eq!(i.get_real(&[2], &mut y), Status::Error);
        assert!(
            log.0
                .lock()
                .unwrap()
                .last()
                .unwrap()
                .contains("y (vr 2) became inf"),
            "{:?}",
            log.0.lock().unwrap().last()
        );
        assert_eq!(
            i.get_real(&[2], &mut y),
            Status::Ok,
            "getters work in Error"
        );
        assert!(y[0].is_finite());
    }

    /// Four outputs first (the layout the layer saves and checks as one block of four):
    /// o_j = x · w_j (vr 0 to 3) for the input x (vr 4), with w = (1, 2, 3, 4).
    struct FourFirst {
        table: VariableTable,
    }

    impl Model for FourFirst {
        fn variables(&self) -> &VariableTable {
            &self.table
        }
        fn configure(&mut self, _values: &[f64], _log: &mut dyn Log) -> Result<(), String> {
            Ok(())
        }
        fn calculate(&mut self, _time: f64, values: &mut [f64]) {
            let x = values[4];
            for (j, o) in values[..4].iter_mut().enumerate() {
                *o = x * (j + 1) as f64;
            }
        }
        fn save_state(&self, _out: &mut Vec<f64>) {}
        fn restore_state(&mut self, _state: &[f64], _times: RestoredTimes) -> Result<(), String> {
            Ok(())
        }
        fn do_step(
            &mut self,
            _step: Step,
            _values: &[f64],
            _calculated: bool,
            _log: &mut dyn Log,
        ) -> Result<(), String> {
            Ok(())
        }
    }

    #[test]
    fn each_of_the_first_four_outputs_is_checked_and_the_last_values_kept() {
        // x large enough that o_j = x · j overflows from position k on: the message names
        // the first, and all four keep the values of the last good calculation.
        for (x, first) in [
            (f64::MAX / 3.5, 3),
            (f64::MAX / 2.5, 2),
            (f64::MAX / 1.5, 1),
        ] {
            let mut table = VariableTable::new();
            for name in ["o1", "o2", "o3", "o4"] {
                table.push(Variable::output(name, "", vec![4]));
            }
            table.push(Variable::input("x", 0.0, ""));
            let buffer = Buffer::default();
            let mut i = Instance::new("four", FourFirst { table }, Box::new(buffer.clone()), false);
            assert!(matches!(i.previous, Previous::FirstFour(_)));
            i.setup_experiment(None, 0.0, None);
            i.enter_initialization_mode();
            assert_eq!(i.exit_initialization_mode(), Status::Ok);
            let mut y = [0.0; 4];
            assert_eq!(i.set_real(&[4], &[-0.5]), Status::Ok);
            assert_eq!(i.get_real(&[0, 1, 2, 3], &mut y), Status::Ok);
            assert_eq!(y, [-0.5, -1.0, -1.5, -2.0]);
            assert_eq!(i.set_real(&[4], &[x]), Status::Ok);
            assert_eq!(i.get_real(&[0, 1, 2, 3], &mut y), Status::Error);
            let message = buffer.0.lock().unwrap().last().unwrap().clone();
            let name = ["o1", "o2", "o3", "o4"][first];
            assert!(
                message.contains(&format!("{name} (vr {first}) became inf")),
                "x = {x}: {message}"
            );
            assert_eq!(i.get_real(&[0, 1, 2, 3], &mut y), Status::Ok);
            assert_eq!(y, [-0.5, -1.0, -1.5, -2.0], "x = {x}: the last good values");
        }
    }

    /// Outputs on both sides of an input and a parameter: a = 2x (vr 0), x (vr 1),
    /// b = x + p (vr 2), p (vr 3).
    struct Sandwich {
        table: VariableTable,
        p: f64,
    }

    impl Model for Sandwich {
        fn variables(&self) -> &VariableTable {
            &self.table
        }
        fn configure(&mut self, values: &[f64], _log: &mut dyn Log) -> Result<(), String> {
            self.p = values[3];
            Ok(())
        }
        fn calculate(&mut self, _time: f64, values: &mut [f64]) {
            values[0] = 2.0 * values[1];
            values[2] = values[1] + self.p;
        }
        fn save_state(&self, _out: &mut Vec<f64>) {}
        fn restore_state(&mut self, _state: &[f64], _times: RestoredTimes) -> Result<(), String> {
            Ok(())
        }
        fn do_step(
            &mut self,
            _step: Step,
            _values: &[f64],
            _calculated: bool,
            _log: &mut dyn Log,
        ) -> Result<(), String> {
            Ok(())
        }
    }

    /// The calculated span (vr 0..=2 here) also holds an input: a failed calculation puts the
    /// outputs back and leaves the input as the host set it.
    #[test]
    fn the_calculated_span_restores_outputs_and_keeps_inputs_inside_it() {
        let mut table = VariableTable::new();
        table.push(Variable::output("a", "", vec![1]));
        table.push(Variable::input("x", 0.0, ""));
        table.push(Variable::output("b", "", vec![1]));
        table.push(Variable::parameter("p", 0.5, ""));
        let model = Sandwich { table, p: 0.0 };
        let buffer = Buffer::default();
        let mut i = Instance::new("span", model, Box::new(buffer.clone()), false);
        assert_eq!(i.calculated, 0..3);
        i.setup_experiment(None, 0.0, None);
        i.enter_initialization_mode();
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        let mut v = [0.0; 3];
        assert_eq!(i.set_real(&[1], &[1.0]), Status::Ok);
        assert_eq!(i.get_real(&[0, 1, 2], &mut v), Status::Ok);
        assert_eq!(v, [2.0, 1.0, 1.5]);
        assert_eq!(i.set_real(&[1], &[1e308]), Status::Ok);
        assert_eq!(i.get_real(&[0], &mut v[..1]), Status::Error);
        assert!(
            buffer
                .0
                .lock()
                .unwrap()
                .last()
                .unwrap()
                .contains("a (vr 0) became inf"),
            "{:?}",
            buffer.0.lock().unwrap().last()
        );
        assert_eq!(i.get_real(&[0, 1, 2], &mut v), Status::Ok);
        assert_eq!(v, [2.0, 1e308, 1.5]);
    }

    #[test]
    fn reset_restores_start() {
        let (mut i, _) = initialized();
        i.set_real(&[1], &[1.0]);
        i.do_step(0.0, 1.0);
        assert_eq!(i.reset(), Status::Ok);
        i.setup_experiment(None, 0.0, None);
        i.enter_initialization_mode();
        i.exit_initialization_mode();
        let mut v = [0.0; 2];
        i.get_real(&[1, 3], &mut v);
        assert_eq!(v, [0.0, 0.0]);
    }
}
