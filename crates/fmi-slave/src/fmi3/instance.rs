//! One FMI 3.0 Co-Simulation instance in safe Rust: the 3.0 state machine and value
//! references over an [`Instance`], which keeps the value store, the access rules and the
//! model. The `extern "C"` shell in `ffi3.rs` turns pointers into slices and calls these
//! methods.
//!
//! Differences from the 2.0 layer that this file decides: every fmi3Error leaves the instance
//! in Terminated (FMI 3.0 has no Error state; `fmi3SetFMUState` or `fmi3Reset` lead back);
//! `nValues` counts values, arrays contribute all their elements row by row; start values can
//! be read in Instantiated; Enumerations are read and written as Int64.

use super::state_machine::{Function3, State3};
use super::view::{Form, View3, base_type};
use crate::fmu_state::{Snapshot, fnv1a};
use crate::instance::{Function, Instance, LogSink, Naming, State, Status};
use crate::model::Model;
use fsmc_fmi::BaseType3;

/// The results of `fmi3DoStep` besides its status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepResult {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// An FMI 3.0 FMU state: the shared instance's snapshot and the 3.0 state it was taken in.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot3 {
    pub core: Snapshot,
    pub state: State3,
    /// The sample clock of the clocked form.
    pub clock: Option<Clock>,
}

/// The sample clock of [`Form::Clocked`]: the host activates each tick `start + k·Ts` in
/// Event Mode; the model takes the sample in the step that starts there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Clock {
    /// The tick at or after the instance's time.
    pub k: u64,
    /// Tick `k` was activated and its sample taken (`fmi3UpdateDiscreteStates`).
    pub taken: bool,
    /// `fmi3SetClock` activated it and `fmi3UpdateDiscreteStates` has not run yet.
    pub active: bool,
}

/// The serialized form: [`Snapshot::serialize`] of `core`, then one byte of the 3.0 state,
/// one byte saying whether a clock follows, the clock (k: 8 bytes, taken, active: 1 byte
/// each), then FNV-1a 64 of everything before it.
const TRAILER: usize = 1 + 1 + 8 + 1 + 1 + 8;

impl Snapshot3 {
    pub fn serialized_size(&self) -> usize {
        self.core.serialized_size() + TRAILER
    }

    pub fn serialize_into(&self, fingerprint: u64, out: &mut [u8]) -> Result<(), String> {
        let size = self.serialized_size();
        if out.len() < size {
            return Err(format!(
                "the buffer has {} bytes, the serialized FMU state needs {size} (see fmi3SerializedFMUStateSize)",
                out.len()
            ));
        }
        let core = self.core.serialized_size();
        self.core.serialize_into(fingerprint, &mut out[..core])?;
        let clock = self.clock.unwrap_or(Clock {
            k: 0,
            taken: false,
            active: false,
        });
        out[core] = self.state as u8;
        out[core + 1] = self.clock.is_some() as u8;
        out[core + 2..core + 10].copy_from_slice(&clock.k.to_le_bytes());
        out[core + 10] = clock.taken as u8;
        out[core + 11] = clock.active as u8;
        let checksum = fnv1a(&out[..core + 12]);
        out[core + 12..size].copy_from_slice(&checksum.to_le_bytes());
        Ok(())
    }

    pub fn deserialize(
        bytes: &[u8],
        fingerprint: u64,
        n_values: usize,
    ) -> Result<Snapshot3, String> {
        if bytes.len() < TRAILER {
            return Err(format!(
                "serialized FMU state is truncated ({} bytes)",
                bytes.len()
            ));
        }
        let body = bytes.len() - 8;
        let stored = u64::from_le_bytes(bytes[body..].try_into().expect("8 bytes"));
        let tail = body - (TRAILER - 8);
        // The inner form has its own magic, fingerprint and checksum: read it first, so that a
        // foreign buffer is refused as such.
        let core = Snapshot::deserialize(&bytes[..tail], fingerprint, n_values)?;
        if fnv1a(&bytes[..body]) != stored {
            return Err(
                "serialized FMU state is corrupted (checksum mismatch) or truncated".into(),
            );
        }
        let t = &bytes[tail..body];
        let bits = t[0];
        let state = State3::from_bits(bits).ok_or_else(|| {
            format!("serialized FMU state has the FMI 3.0 state {bits:#x}, which does not exist")
        })?;
        let flag = |b: u8, what: &str| match b {
            0 => Ok(false),
            1 => Ok(true),
            other => Err(format!(
                "serialized FMU state has {what} = {other}, not 0 or 1"
            )),
        };
        let has_clock = flag(t[1], "the clock flag")?;
        let clock = Clock {
            k: u64::from_le_bytes(t[2..10].try_into().expect("8 bytes")),
            taken: flag(t[10], "the clock's taken flag")?,
            active: flag(t[11], "the clock's active flag")?,
        };
        let no_clock = Clock {
            k: 0,
            taken: false,
            active: false,
        };
        if !has_clock && clock != no_clock {
            return Err("serialized FMU state has clock data without a clock".into());
        }
        let snapshot = Snapshot3 {
            core,
            state,
            clock: has_clock.then_some(clock),
        };
        snapshot.check()?;
        Ok(snapshot)
    }

    /// The 3.0 state goes with the shared instance's state (what an instance of this FMU can
    /// save: no configuration modes, no event mode without clocks).
    pub fn check(&self) -> Result<(), String> {
        let consistent = match self.state {
            State3::Instantiated => self.core.state == State::Instantiated,
            State3::InitializationMode => self.core.state == State::InitializationMode,
            State3::StepMode => self.core.state == State::StepComplete,
            State3::EventMode => self.core.state == State::StepComplete && self.clock.is_some(),
            State3::Terminated => matches!(self.core.state, State::Terminated | State::Error),
            _ => false,
        };
        let clock_consistent = match self.clock {
            None => true,
            // Active only in Event Mode; taken and active exclude each other.
            Some(c) => !(c.active && (c.taken || self.state != State3::EventMode)),
        };
        if consistent && clock_consistent {
            Ok(())
        } else {
            Err(format!(
                "the FMU state is not one an instance can be in: FMI 3.0 state {} with the value store in state {}",
                self.state.name(),
                self.core.state.name()
            ))
        }
    }
}

/// One FMU instance of the FMI 3.0 layer.
pub struct Instance3<M: Model> {
    core: Instance<M>,
    state: State3,
    view: View3,
    /// The table indices of the current call's values (allocated once, reused).
    indices: Vec<u32>,
    /// Integer values of the current call (reused).
    integers: Vec<i32>,
    form: Form,
    /// [`Form::Clocked`] after initialization.
    clock: Option<Clock>,
}

type CallResult = Result<Status, String>;

/// How the value references of a call map onto the value store.
enum Expanded {
    /// `indices` are table indices, one per value.
    Store,
    /// `indices` also hold the value reference of `time` (which is not in the store).
    WithTime,
}

impl<M: Model> Instance3<M> {
    pub fn new(
        name: &str,
        model: M,
        sink: Box<dyn LogSink>,
        logging_on: bool,
        form: Form,
    ) -> Instance3<M> {
        let view = View3::new(model.variables(), form);
        Instance3 {
            core: Instance::new(name, model, sink, logging_on),
            state: State3::Instantiated,
            view,
            indices: Vec::new(),
            integers: Vec::new(),
            form,
            clock: None,
        }
    }

    /// Does this instance declare the sample as a clock ([`Form::Clocked`])?
    pub fn is_clocked(&self) -> bool {
        self.form == Form::Clocked
    }

    pub fn state(&self) -> State3 {
        self.state
    }

    pub fn view(&self) -> &View3 {
        &self.view
    }

    /// The shared instance (value store, model, times).
    pub fn core(&self) -> &Instance<M> {
        &self.core
    }

    pub fn time(&self) -> f64 {
        self.core.time()
    }

    pub fn name(&self) -> &str {
        self.core.name()
    }

    pub fn value_count(&self) -> usize {
        self.core.value_count()
    }

    #[inline(always)]
    fn name_call(&mut self, f: Function3) {
        self.core.set_naming(Some(Naming {
            function: f.name(),
            state: self.state.name(),
        }));
    }

    /// Logs `message` as an error of `f` and enters Terminated.
    #[cold]
    #[inline(never)]
    pub fn fail(&mut self, f: Function3, message: &str) -> Status {
        self.name_call(f);
        // The function's name comes from the naming; the 2.0 function is not used.
        self.core.log_error(Function::DoStep, message);
        self.terminate_after_error();
        Status::Error
    }

    /// Logs an error of `f` that happened before there was an instance state to speak of
    /// (used by the FFI shell for bad pointers), entering Terminated.
    #[cold]
    fn illegal_call(&mut self, f: Function3) -> Status {
        let message = format!("illegal call in state {}", self.state.name());
        self.fail(f, &message)
    }

    fn terminate_after_error(&mut self) {
        self.core.mark_failed();
        self.state = State3::Terminated;
    }

    /// An fmi3Error of the shared instance (which logged it) ends in Terminated too.
    #[inline(always)]
    fn finish(&mut self, status: Status) -> Status {
        if matches!(status, Status::Error | Status::Fatal) {
            self.terminate_after_error();
        }
        status
    }

    /// Runs `body` if `f` is allowed in the current state.
    pub fn call(&mut self, f: Function3, body: impl FnOnce(&mut Self) -> CallResult) -> Status {
        self.name_call(f);
        if !f.allowed_in(self.state) {
            return self.illegal_call(f);
        }
        match body(self) {
            Ok(status) => self.finish(status),
            Err(message) => self.fail(f, &message),
        }
    }

    /// Marks the instance unusable after a panic inside the model.
    pub fn poison(&mut self, f: Function3, message: &str) {
        self.fail(f, &format!("internal error: {message}"));
    }

    /// A function whose capability flag is false (or that belongs to another interface type):
    /// the state check first, then fmi3Error naming why.
    pub fn unsupported(&mut self, f: Function3, why: &str) -> Status {
        self.call(f, |_| Err(format!("not supported: {why}")))
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        self.call(Function3::SetDebugLogging, |inst| {
            Ok(inst.core.set_debug_logging(on, categories))
        })
    }

    pub fn enter_initialization_mode(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        self.call(Function3::EnterInitializationMode, |inst| {
            let status = inst.core.setup_experiment(tolerance, start, stop);
            if status != Status::Ok {
                return Ok(status);
            }
            let status = inst.core.enter_initialization_mode();
            if status == Status::Ok {
                inst.state = State3::InitializationMode;
            }
            Ok(status)
        })
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        self.call(Function3::ExitInitializationMode, |inst| {
            if inst.is_clocked() {
                let ts = inst.sample_period();
                if !(ts.is_finite() && ts > 0.0) {
                    return Err(format!(
                        "sample_period = {ts:e}: the clocked form needs a positive sample period (it is the clock's interval)"
                    ));
                }
            }
            let status = inst.core.exit_initialization_mode();
            if status == Status::Ok {
                if inst.is_clocked() {
                    // Event Mode at the start time, the first tick.
                    inst.state = State3::EventMode;
                    inst.clock = Some(Clock {
                        k: 0,
                        taken: false,
                        active: false,
                    });
                } else {
                    inst.state = State3::StepMode;
                }
            }
            Ok(status)
        })
    }

    /// The clock's interval: the sample period of the table (not an FMI 3.0 variable in the
    /// clocked form, so it keeps the design's value).
    fn sample_period(&self) -> f64 {
        self.view
            .clock()
            .map_or(f64::NAN, |(_, sp)| self.core.values()[sp as usize])
    }

    /// The time of tick `k`: as the model's own clock counts its samples.
    fn tick(&self, k: u64) -> f64 {
        self.core.start_time() + k as f64 * self.sample_period()
    }

    const NO_EVENT_MODE: &'static str = "this FMU has no Event Mode (hasEventMode = false)";

    pub fn enter_event_mode(&mut self) -> Status {
        self.call(Function3::EnterEventMode, |inst| {
            if !inst.is_clocked() {
                return Err(format!("not supported: {}", Self::NO_EVENT_MODE));
            }
            inst.state = State3::EventMode;
            Ok(Status::Ok)
        })
    }

    pub fn enter_step_mode(&mut self) -> Status {
        self.call(Function3::EnterStepMode, |inst| {
            let Some(clock) = inst.clock else {
                return Err(format!("not supported: {}", Self::NO_EVENT_MODE));
            };
            if clock.active {
                return Err("the clock sample is still active: fmi3UpdateDiscreteStates takes its sample before fmi3EnterStepMode".into());
            }
            inst.state = State3::StepMode;
            Ok(Status::Ok)
        })
    }

    /// `fmi3UpdateDiscreteStates`: takes the active tick's sample (the model computes it in
    /// the step that starts there); every flag false (the ticks are in the XML).
    pub fn update_discrete_states(&mut self) -> Status {
        self.call(Function3::UpdateDiscreteStates, |inst| {
            let Some(clock) = inst.clock.as_mut() else {
                return Err(format!("not supported: {}", Self::NO_EVENT_MODE));
            };
            if clock.active {
                clock.active = false;
                clock.taken = true;
            }
            Ok(Status::Ok)
        })
    }

    /// The clock's value reference, or the reason `vr` is not it.
    fn check_clock_vr(&self, vr: u32) -> Result<(), String> {
        match self.view.clock() {
            Some((clock, _)) if clock == vr => Ok(()),
            Some((clock, _)) => Err(format!(
                "value reference {vr} is not a clock (the FMU's clock sample has value reference {clock})"
            )),
            None => Err(format!(
                "value reference {vr}: {}",
                "this FMU declares no clocks"
            )),
        }
    }

    pub fn set_clock(&mut self, vrs: &[u32], values: &[bool]) -> Status {
        self.call(Function3::SetClock, |inst| {
            for (&vr, &on) in vrs.iter().zip(values) {
                inst.check_clock_vr(vr)?;
                let time = inst.core.time();
                let Some(clock) = inst.clock else {
                    return Err("the clock has not started (fmi3ExitInitializationMode)".into());
                };
                let tick = inst.tick(clock.k);
                if on {
                    let tolerance = crate::time::tolerance(time, inst.sample_period());
                    if clock.taken || (time - tick).abs() > tolerance {
                        let next = if clock.taken { inst.tick(clock.k + 1) } else { tick };
                        return Err(format!(
                            "sample activated at t = {time:e}, but its next tick is at {next:e} (every {:e} s from {:e})",
                            inst.sample_period(),
                            inst.core.start_time()
                        ));
                    }
                }
                if let Some(c) = inst.clock.as_mut() {
                    c.active = on;
                }
            }
            Ok(Status::Ok)
        })
    }

    pub fn get_clock(&mut self, vrs: &[u32], out: &mut [bool]) -> Status {
        self.call(Function3::GetClock, |inst| {
            for (&vr, out) in vrs.iter().zip(out) {
                inst.check_clock_vr(vr)?;
                *out = inst.clock.is_some_and(|c| c.active);
            }
            Ok(Status::Ok)
        })
    }

    /// `fmi3GetIntervalDecimal`: the sample period, unchanged (a constant clock).
    pub fn get_interval_decimal(
        &mut self,
        vrs: &[u32],
        intervals: &mut [f64],
        qualifiers: &mut [u32],
    ) -> Status {
        self.call(Function3::GetIntervalDecimal, |inst| {
            if !inst.is_clocked() {
                return Err("not supported: this FMU declares no clocks".into());
            }
            for k in 0..vrs.len() {
                inst.check_clock_vr(vrs[k])?;
                intervals[k] = inst.sample_period();
                // fmi3IntervalUnchanged
                qualifiers[k] = 1;
            }
            Ok(Status::Ok)
        })
    }

    pub fn get_shift_decimal(&mut self, vrs: &[u32], shifts: &mut [f64]) -> Status {
        self.call(Function3::GetShiftDecimal, |inst| {
            if !inst.is_clocked() {
                return Err("not supported: this FMU declares no clocks".into());
            }
            for k in 0..vrs.len() {
                inst.check_clock_vr(vrs[k])?;
                shifts[k] = 0.0;
            }
            Ok(Status::Ok)
        })
    }

    /// The clocked form's rule for a step `[t, t + h]`: a tick at `t` must have been activated,
    /// and the step may end at the next tick but not pass it. Returns the clock after it.
    fn check_clocked_step(&self, clock: Clock, t: f64, h: f64) -> Result<Clock, String> {
        let tolerance = crate::time::tolerance(t, h);
        let tick = self.tick(clock.k);
        let at_tick = (t - tick).abs() <= tolerance;
        if at_tick && !clock.taken {
            return Err(format!(
                "the step from t = {t:e} starts at the tick of sample (t = {tick:e}), which was not activated (fmi3EnterEventMode, fmi3SetClock, fmi3UpdateDiscreteStates, fmi3EnterStepMode)"
            ));
        }
        let next = if at_tick { clock.k + 1 } else { clock.k };
        let next_tick = self.tick(next);
        if t + h > next_tick + tolerance {
            return Err(format!(
                "the step [{t:e}, {:e}] passes the tick of sample at t = {next_tick:e}, which was not activated: end the step there",
                t + h
            ));
        }
        Ok(Clock {
            k: next,
            taken: false,
            active: false,
        })
    }

    pub fn terminate(&mut self) -> Status {
        self.call(Function3::Terminate, |inst| {
            let status = inst.core.terminate();
            if status == Status::Ok {
                inst.state = State3::Terminated;
            }
            Ok(status)
        })
    }

    pub fn reset(&mut self) -> Status {
        self.call(Function3::Reset, |inst| {
            let status = inst.core.reset();
            if status == Status::Ok {
                inst.state = State3::Instantiated;
                inst.clock = None;
            }
            Ok(status)
        })
    }

    /// `fmi3DoStep`: the step as the 2.0 layer checks and computes it; the FMU never asks for
    /// event handling, never ends the simulation and never returns early.
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> (Status, StepResult) {
        let f = Function3::DoStep;
        self.name_call(f);
        let status = if f.allowed_in(self.state) {
            match self.clock.map(|c| self.check_clocked_step(c, t, h)) {
                Some(Err(message)) => self.fail(f, &message),
                clocked => {
                    let status = self.core.do_step(t, h);
                    if status == Status::Ok {
                        if let Some(Ok(clock)) = clocked {
                            self.clock = Some(clock);
                        }
                    }
                    self.finish(status)
                }
            }
        } else {
            self.illegal_call(f)
        };
        let result = StepResult {
            event_handling_needed: false,
            terminate_simulation: false,
            early_return: false,
            last_successful_time: self.core.time(),
        };
        (status, result)
    }

    /// Checks the value references of a typed Get/Set against the FMI 3.0 variables, fills
    /// `indices` with the table index of every value, and checks `n_values`.
    fn expand(
        &self,
        ty: BaseType3,
        vrs: &[u32],
        n_values: usize,
        setting: bool,
        indices: &mut Vec<u32>,
    ) -> Result<Expanded, String> {
        indices.clear();
        let table = self.core.model().variables();
        let time_vr = self.view.time_vr();
        let mut with_time = false;
        for &vr in vrs {
            if vr == time_vr {
                if ty != BaseType3::Float64 {
                    return Err(format!(
                        "time (vr {vr}) is a Float64 variable, not {}",
                        ty.as_str()
                    ));
                }
                if setting {
                    return Err(format!(
                        "time (vr {vr}) is the independent variable: it cannot be set (it advances with fmi3DoStep)"
                    ));
                }
                with_time = true;
                indices.push(vr);
                continue;
            }
            let Some(range) = self.view.elements(vr) else {
                return Err(self.unknown_vr(vr));
            };
            let v = table.get(range.start).expect("in the table");
            let declared = base_type(v);
            if declared.access() != ty {
                let name = &self.view.variable_of(vr).name;
                return Err(format!(
                    "{name} (vr {vr}) is a {} variable, not {} (use fmi3{}{})",
                    declared.as_str(),
                    ty.as_str(),
                    if setting { "Set" } else { "Get" },
                    declared.access().as_str()
                ));
            }
            indices.extend(range);
        }
        if indices.len() != n_values {
            let sizes: Vec<String> = vrs
                .iter()
                .filter_map(|&vr| self.view.get(vr))
                .filter(|v| !v.dims.is_empty())
                .map(|v| format!("{} has {}", v.name, v.len()))
                .collect();
            return Err(format!(
                "nValues = {n_values}, but the {} value references have {} values{} (nValues counts values, arrays with all their elements)",
                vrs.len(),
                indices.len(),
                if sizes.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", sizes.join(", "))
                }
            ));
        }
        Ok(if with_time {
            Expanded::WithTime
        } else {
            Expanded::Store
        })
    }

    #[cold]
    fn unknown_vr(&self, vr: u32) -> String {
        let inner = (vr as usize) < self.core.value_count();
        if inner {
            let array = self.view.variable_of(vr);
            format!(
                "unknown value reference {vr}: it is inside the array {} (vr {}, {} values); this FMU declares arrays as one variable",
                array.name,
                array.vr,
                array.len()
            )
        } else {
            format!(
                "unknown value reference {vr} (the FMU's value references: 0 to {}, time = {})",
                self.view.time_vr(),
                self.view.time_vr()
            )
        }
    }

    /// Start values in Instantiated, straight from the store: there is nothing calculated yet.
    fn read_start_values(&self, indices: &[u32]) -> Result<(), String> {
        let table = self.core.model().variables();
        for &index in indices {
            if index == self.view.time_vr() {
                continue;
            }
            let v = table.get(index).expect("checked");
            if v.start.is_none() {
                let var = self.view.variable_of(index);
                return Err(format!(
                    "{} (vr {}) has no start value: it is calculated from Initialization Mode on",
                    var.name, var.vr
                ));
            }
        }
        Ok(())
    }

    #[inline]
    pub fn get_float64(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        let f = Function3::Get(BaseType3::Float64);
        self.name_call(f);
        if !f.allowed_in(self.state) {
            return self.illegal_call(f);
        }
        let mut indices = std::mem::take(&mut self.indices);
        let status = match self.expand(BaseType3::Float64, vrs, out.len(), false, &mut indices) {
            Err(message) => self.fail(f, &message),
            Ok(expanded) => self.read_float64(f, expanded, &indices, out),
        };
        self.indices = indices;
        status
    }

    fn read_float64(
        &mut self,
        f: Function3,
        expanded: Expanded,
        indices: &[u32],
        out: &mut [f64],
    ) -> Status {
        if self.state == State3::Instantiated {
            if let Err(message) = self.read_start_values(indices) {
                return self.fail(f, &message);
            }
            let values = self.core.values();
            for (o, &index) in out.iter_mut().zip(indices) {
                *o = values
                    .get(index as usize)
                    .copied()
                    .unwrap_or(self.core.time());
            }
            return Status::Ok;
        }
        match expanded {
            Expanded::Store => {
                let status = self.core.get_real(indices, out);
                self.finish(status)
            }
            Expanded::WithTime => {
                let time_vr = self.view.time_vr();
                for (k, &index) in indices.iter().enumerate() {
                    if index == time_vr {
                        out[k] = self.core.time();
                    } else {
                        let status = self.core.get_real(&[index], &mut out[k..k + 1]);
                        if status != Status::Ok {
                            return self.finish(status);
                        }
                    }
                }
                Status::Ok
            }
        }
    }

    #[inline]
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        let f = Function3::Set(BaseType3::Float64);
        self.name_call(f);
        if !f.allowed_in(self.state) {
            return self.illegal_call(f);
        }
        let mut indices = std::mem::take(&mut self.indices);
        let status = match self.expand(BaseType3::Float64, vrs, values.len(), true, &mut indices) {
            Err(message) => self.fail(f, &message),
            Ok(_)
                if self.is_clocked()
                    && self.state == State3::StepMode
                    && self.sets_an_input(&indices) =>
            {
                let message = "the inputs belong to the clock sample: they are set in Event Mode, at its ticks".to_string();
                self.fail(f, &message)
            }
            Ok(_) => {
                let status = self.core.set_real(&indices, values);
                self.finish(status)
            }
        };
        self.indices = indices;
        status
    }

    fn sets_an_input(&self, indices: &[u32]) -> bool {
        let table = self.core.model().variables();
        indices.iter().any(|&k| {
            table
                .get(k)
                .is_some_and(|v| v.causality == crate::Causality::Input)
        })
    }

    /// `fmi3GetInt64` (Enumerations) and `fmi3GetInt32` (Integers): `ty` is the access type.
    fn get_integers<T>(
        &mut self,
        ty: BaseType3,
        vrs: &[u32],
        out: &mut [T],
        from: impl Fn(i32) -> T,
    ) -> Status {
        let f = Function3::Get(ty);
        self.name_call(f);
        if !f.allowed_in(self.state) {
            return self.illegal_call(f);
        }
        let mut indices = std::mem::take(&mut self.indices);
        let mut integers = std::mem::take(&mut self.integers);
        let status = match self.expand(ty, vrs, out.len(), false, &mut indices) {
            Err(message) => self.fail(f, &message),
            Ok(_) if self.state == State3::Instantiated => match self.read_start_values(&indices) {
                Err(message) => self.fail(f, &message),
                Ok(()) => {
                    let values = self.core.values();
                    for (o, &index) in out.iter_mut().zip(&indices) {
                        *o = from(values[index as usize] as i32);
                    }
                    Status::Ok
                }
            },
            Ok(_) => {
                integers.clear();
                integers.resize(indices.len(), 0);
                let status = self.core.get_integer(&indices, &mut integers);
                for (o, &v) in out.iter_mut().zip(&integers) {
                    *o = from(v);
                }
                self.finish(status)
            }
        };
        self.indices = indices;
        self.integers = integers;
        status
    }

    /// `fmi3SetInt64` / `fmi3SetInt32`: every value must fit the store's integers (and be an
    /// item of the enumeration, which the shared rules check).
    fn set_integers<T: Copy + Into<i64>>(
        &mut self,
        ty: BaseType3,
        vrs: &[u32],
        values: &[T],
    ) -> Status {
        let f = Function3::Set(ty);
        self.name_call(f);
        if !f.allowed_in(self.state) {
            return self.illegal_call(f);
        }
        let mut indices = std::mem::take(&mut self.indices);
        let mut integers = std::mem::take(&mut self.integers);
        let status = match self.expand(ty, vrs, values.len(), true, &mut indices) {
            Err(message) => self.fail(f, &message),
            Ok(_) => {
                integers.clear();
                let mut out_of_range = None;
                for (&index, &v) in indices.iter().zip(values) {
                    match i32::try_from(v.into()) {
                        Ok(v) => integers.push(v),
                        Err(_) => {
                            out_of_range = Some((index, v.into()));
                            break;
                        }
                    }
                }
                match out_of_range {
                    Some((index, v)) => {
                        let var = self.view.variable_of(index);
                        let message = format!(
                            "{} (vr {}): {v} is not a value of the variable (its items and integers lie within the 32-bit range)",
                            var.name, var.vr
                        );
                        self.fail(f, &message)
                    }
                    None => {
                        let status = self.core.set_integer(&indices, &integers);
                        self.finish(status)
                    }
                }
            }
        };
        self.indices = indices;
        self.integers = integers;
        status
    }

    pub fn get_int64(&mut self, vrs: &[u32], out: &mut [i64]) -> Status {
        self.get_integers(BaseType3::Int64, vrs, out, i64::from)
    }

    pub fn set_int64(&mut self, vrs: &[u32], values: &[i64]) -> Status {
        self.set_integers(BaseType3::Int64, vrs, values)
    }

    pub fn get_int32(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.get_integers(BaseType3::Int32, vrs, out, |v| v)
    }

    pub fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set_integers(BaseType3::Int32, vrs, values)
    }

    /// Get/Set of a type this model has no variables of: an empty request succeeds; any value
    /// reference is refused with what it is.
    pub fn no_variables_of_type(&mut self, f: Function3, ty: BaseType3, vrs: &[u32]) -> Status {
        self.call(f, |inst| match vrs.first() {
            None => Ok(Status::Ok),
            Some(&vr) => {
                let what = if vr == inst.view.time_vr() {
                    format!("time (vr {vr}) is a Float64 variable")
                } else if let Some(v) = inst.view.get(vr) {
                    let declared = base_type(
                        inst.core
                            .model()
                            .variables()
                            .get(v.first)
                            .expect("in the table"),
                    );
                    format!("{} (vr {vr}) is a {} variable", v.name, declared.as_str())
                } else {
                    inst.unknown_vr(vr)
                };
                Err(format!(
                    "{what}; the model has no {} variables",
                    ty.as_str()
                ))
            }
        })
    }

    /// `fmi3GetFMUState` (the caller checks the state machine through [`Instance3::call`]).
    pub fn snapshot(&self) -> Snapshot3 {
        Snapshot3 {
            core: self.core.snapshot(),
            state: self.state,
            clock: self.clock,
        }
    }

    /// `fmi3SetFMUState`: the shared instance's checks ([`Instance::restore`]), then the 3.0
    /// state the snapshot was taken in.
    pub fn restore(&mut self, snapshot: &Snapshot3) -> CallResult {
        snapshot.check()?;
        if snapshot.clock.is_some() && !self.is_clocked() {
            return Err("the FMU state has a sample clock, this instance has none".into());
        }
        let status = self.core.restore(&snapshot.core)?;
        self.state = snapshot.state;
        self.clock = snapshot.clock;
        Ok(status)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Log, RestoredTimes, Step};
    use crate::variables::{EnumerationType, Variable, VariableTable};
    use std::sync::{Arc, Mutex};

    /// y = k·(x[1] + x[2]) and s = ∫ x[1].
    struct Sum {
        table: VariableTable,
        k: f64,
        s: f64,
    }

    impl Model for Sum {
        fn variables(&self) -> &VariableTable {
            &self.table
        }
        fn configure(&mut self, values: &[f64], _log: &mut dyn Log) -> Result<(), String> {
            self.k = values[4];
            self.s = 0.0;
            Ok(())
        }
        fn calculate(&mut self, _time: f64, values: &mut [f64]) {
            values[0] = self.k * (values[2] + values[3]);
            values[1] = self.s;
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
            step: Step,
            values: &[f64],
            _c: bool,
            _log: &mut dyn Log,
        ) -> Result<(), String> {
            self.s += step.h * values[2];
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

    fn instance(form: Form) -> (Instance3<Sum>, Buffer) {
        let mut table = VariableTable::new();
        table.scalar(Variable::output("y", "", vec![2, 3]));
        table.scalar(Variable::output("s", "", vec![]));
        table.vector(2, |i| Variable::input(format!("x[{}]", i + 1), 0.0, ""));
        table.scalar(Variable::parameter("k", 2.0, ""));
        let e = table.declare_enumeration(EnumerationType {
            name: "Mode".into(),
            description: String::new(),
            items: vec![
                ("a".into(), 1, String::new()),
                ("b".into(), 2, String::new()),
            ],
        });
        table.scalar(Variable::enumeration_parameter("mode", e, 1, ""));
        let buffer = Buffer::default();
        let model = Sum {
            table,
            k: 0.0,
            s: 0.0,
        };
        (
            Instance3::new("t", model, Box::new(buffer.clone()), false, form),
            buffer,
        )
    }

    fn last(b: &Buffer) -> String {
        b.0.lock().unwrap().last().cloned().unwrap_or_default()
    }

    #[test]
    fn arrays_count_values_and_steps_report_their_end() {
        let (mut i, log) = instance(Form::Arrays);
        assert_eq!(i.enter_initialization_mode(None, 0.0, None), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        assert_eq!(i.state(), State3::StepMode);
        assert_eq!(i.set_float64(&[2], &[1.0, 2.0]), Status::Ok);
        let mut y = [0.0];
        assert_eq!(i.get_float64(&[0], &mut y), Status::Ok);
        assert_eq!(y, [6.0]);
        let (status, r) = i.do_step(0.0, 0.5);
        assert_eq!(status, Status::Ok);
        assert_eq!(r.last_successful_time, 0.5);
        assert!(!r.event_handling_needed && !r.terminate_simulation && !r.early_return);
        let mut v = [0.0; 4];
        assert_eq!(
            i.get_float64(&[1, 2, 6], &mut v),
            Status::Ok,
            "s, x (2 values), time"
        );
        assert_eq!(v, [0.5, 1.0, 2.0, 0.5]);
        let mut x = [0.0];
        assert_eq!(
            i.get_float64(&[2], &mut x),
            Status::Error,
            "nValues = 1 for an array of 2"
        );
        assert!(
            last(&log).contains(
                "fmi3GetFloat64: nValues = 1, but the 1 value references have 2 values (x has 2)"
            ),
            "{}",
            last(&log)
        );
        assert_eq!(i.state(), State3::Terminated);
        assert_eq!(
            i.get_float64(&[1], &mut x),
            Status::Ok,
            "values stay readable"
        );
        assert_eq!(i.set_float64(&[2], &[0.0, 0.0]), Status::Error);
        assert!(
            last(&log).contains("illegal call in state Terminated"),
            "{}",
            last(&log)
        );
        assert_eq!(i.reset(), Status::Ok);
        assert_eq!(i.state(), State3::Instantiated);
    }

    #[test]
    fn refusals_name_the_fmi3_function_and_variable() {
        let (mut i, log) = instance(Form::Arrays);
        let mut v = [0.0; 2];
        assert_eq!(i.get_float64(&[3], &mut v[..1]), Status::Error);
        assert!(last(&log).contains("fmi3GetFloat64: unknown value reference 3: it is inside the array x (vr 2, 2 values)"), "{}", last(&log));
        let (mut i, log) = instance(Form::Arrays);
        assert_eq!(
            i.get_float64(&[0], &mut v[..1]),
            Status::Error,
            "no start value in Instantiated"
        );
        assert!(
            last(&log).contains("y (vr 0) has no start value"),
            "{}",
            last(&log)
        );
        let (mut i, log) = instance(Form::Arrays);
        assert_eq!(i.set_int64(&[5], &[3]), Status::Error);
        assert!(
            last(&log).contains("fmi3SetInt64: mode (vr 5): 3 is not an item of Mode"),
            "{}",
            last(&log)
        );
        let (mut i, log) = instance(Form::Arrays);
        assert_eq!(i.set_int64(&[5], &[1 << 40]), Status::Error);
        assert!(
            last(&log).contains("1099511627776 is not a value"),
            "{}",
            last(&log)
        );
        let (mut i, log) = instance(Form::Arrays);
        assert_eq!(i.set_float64(&[5], &[1.0]), Status::Error);
        assert!(
            last(&log)
                .contains("mode (vr 5) is a Enumeration variable, not Float64 (use fmi3SetInt64)"),
            "{}",
            last(&log)
        );
        let (mut i, log) = instance(Form::Arrays);
        assert_eq!(i.set_float64(&[2], &[f64::NAN, 0.0]), Status::Error);
        assert!(
            last(&log).contains("fmi3SetFloat64: x[1] (vr 2): value NaN is not finite"),
            "{}",
            last(&log)
        );
        let (mut i, _) = instance(Form::Arrays);
        let mut m = [0i64];
        assert_eq!(i.get_int64(&[5], &mut m), Status::Ok);
        assert_eq!(m, [1]);
        assert_eq!(
            i.set_float64(&[6], &[1.0]),
            Status::Error,
            "time cannot be set"
        );
    }

    #[test]
    fn the_scalar_form_addresses_each_element() {
        let (mut i, _) = instance(Form::Scalars);
        assert_eq!(i.set_float64(&[3, 2], &[5.0, 1.0]), Status::Ok);
        let mut x = [0.0; 2];
        assert_eq!(i.get_float64(&[2, 3], &mut x), Status::Ok);
        assert_eq!(x, [1.0, 5.0]);
    }

    #[test]
    fn fmu_states_round_trip_and_refuse_corruption() {
        let (mut i, _) = instance(Form::Arrays);
        i.enter_initialization_mode(None, 0.0, None);
        i.exit_initialization_mode();
        i.set_float64(&[2], &[1.0, 0.0]);
        i.do_step(0.0, 1.0);
        let saved = i.snapshot();
        let bytes = {
            let mut b = vec![0; saved.serialized_size()];
            saved.serialize_into(7, &mut b).unwrap();
            b
        };
        i.do_step(1.0, 1.0);
        let read = Snapshot3::deserialize(&bytes, 7, i.value_count()).unwrap();
        assert_eq!(read, saved);
        assert_eq!(i.restore(&read), Ok(Status::Ok));
        let mut s = [0.0];
        i.get_float64(&[1], &mut s);
        assert_eq!(s, [1.0]);
        for k in 0..bytes.len() {
            let mut bad = bytes.clone();
            bad[k] ^= 0x10;
            assert!(
                Snapshot3::deserialize(&bad, 7, i.value_count()).is_err(),
                "byte {k}"
            );
        }
        assert!(Snapshot3::deserialize(&bytes[..bytes.len() - 1], 7, i.value_count()).is_err());
        assert!(Snapshot3::deserialize(&bytes, 8, i.value_count()).is_err());
        let mut forged = saved.clone();
        forged.state = State3::InitializationMode;
        assert!(i.restore(&forged).is_err());
        let mut forged = saved.clone();
        forged.clock = Some(Clock {
            k: 0,
            taken: false,
            active: false,
        });
        assert!(i.restore(&forged).is_err());
    }
}
