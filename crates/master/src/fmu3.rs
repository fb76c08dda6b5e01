//! The FMI 3.0 side of [`InstanceHandle`]: instantiation, and the mapping of the master's scalar
//! calls onto FMI 3.0's whole-variable calls.
//!
//! The master addresses scalars by their position in [`ModelDescription::variables`] (an
//! array's elements are listed one by one). `fmi3Get/SetFloat64` address declared variables:
//! an array is read and written whole, `nValues` counting its elements, row-major. So a call
//! is planned once per list of scalars (which variables, where each scalar sits in the packed
//! values) and the plan is kept for the next call with the same list, which in a run is every
//! step. Setting some elements of an array sends the others as they were last set (at first
//! their start values): the FMU sees the whole array every time.

use super::*;
use crate::model_description::VariableKind;

/// How many plans an instance keeps per direction (a run uses one or two of each).
const PLANS: usize = 8;

/// Which FMI 3.0 variables one call with a given list of scalars touches.
struct Plan {
    /// The master's numbers of the scalars asked for (the key of the plan).
    handles: Vec<u32>,
    /// The FMI value references, one per declared variable, in the order of first use.
    vrs: Vec<u32>,
    /// The scalars of all elements of those variables, in the order of the packed values.
    elements: Vec<u32>,
    /// For each scalar asked for, its position in the packed values.
    positions: Vec<usize>,
}

/// What an FMI 3.0 instance needs beyond the function table.
pub(super) struct State {
    /// Start and stop time for `fmi3EnterInitializationMode`.
    experiment: (f64, Option<f64>),
    /// After `fmi3ExitInitializationMode`: in Step Mode.
    in_step_mode: bool,
    /// Whether a variable was set in Step Mode since the last `fmi3DoStep`.
    set_since_step: bool,
    /// The value last set, or the start value, of every Float64 scalar (None: neither).
    shadow: Vec<Option<f64>>,
    get_plans: Vec<Plan>,
    set_plans: Vec<Plan>,
    buffer: Vec<f64>,
}

/// The start values of the Float64 scalars of `description`.
fn start_values(description: &ModelDescription) -> Vec<Option<f64>> {
    description
        .variables
        .iter()
        .map(|v| {
            (v.kind == VariableKind::Real)
                .then(|| v.start.as_deref()?.trim().parse::<f64>().ok())
                .flatten()
        })
        .collect()
}

/// The kinds one family of FMI 3.0 calls reads and writes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Family {
    Float64,
    Int32,
    Int64,
    Boolean,
}

impl Family {
    fn of(kind: VariableKind) -> Option<Family> {
        match kind {
            VariableKind::Real => Some(Family::Float64),
            VariableKind::Integer => Some(Family::Int32),
            VariableKind::Int64 | VariableKind::Enumeration => Some(Family::Int64),
            VariableKind::Boolean => Some(Family::Boolean),
            _ => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Family::Float64 => "Float64",
            Family::Int32 => "Int32",
            Family::Int64 => "Int64",
            Family::Boolean => "Boolean",
        }
    }
}

impl Fmu {
    /// `fmi3InstantiateCoSimulation`: see [`Fmu::instantiate`].
    pub(super) fn instantiate3(
        &self,
        functions: fmi3_api::Functions,
        instance_name: &str,
        log: Arc<LogOutput>,
    ) -> Result<InstanceHandle<'_>, MasterError> {
        let description = self.description();
        let fmi3 = description.fmi3.as_ref().expect("an FMI 3.0 description");
        if !fmi3.clocks.is_empty() {
            return Err(MasterError::Unsupported {
                fmu: self.path.clone(),
                instance: instance_name.to_string(),
                function: "fmi3InstantiateCoSimulation",
                message: format!(
                    "the FMU declares the clocks {:?}, which need Event Mode; the master runs FMI 3.0 Co-Simulation without it (eventModeUsed = false)",
                    fmi3.clocks
                ),
            });
        }
        let name = c_string(instance_name, "instance name", &self.path)?;
        let token = c_string(&description.guid, "instantiation token", &self.path)?;
        // A native path with a trailing separator, not a URI (FMI 3.0).
        let mut resources = self.directory.path().join("resources").into_os_string();
        resources.push(std::path::MAIN_SEPARATOR_STR);
        let resources = c_string(&resources.to_string_lossy(), "resource path", &self.path)?;
        let logging_on = log.level() == LogLevel::Info;
        let mut environment = Box::new(LogEnvironment::new(log));
        environment.instance_name = instance_name.to_string();
        let environment_pointer = &*environment as *const LogEnvironment as *mut c_void;
        // SAFETY: fmi3InstantiateCoSimulation with valid NUL-terminated strings that live for
        // the call, no required intermediate variables (NULL, 0), and an environment that is
        // boxed in the returned `InstanceHandle` (or dropped after the call if it fails), so it
        // outlives the FMU instance; the log callback matches fmi3LogMessageCallback.
        let instance = unsafe {
            (functions.instantiate_co_simulation)(
                name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                logging_on,
                false,
                false,
                std::ptr::null(),
                0,
                environment_pointer,
                Some(fmi3_api::log_message),
                None,
            )
        };
        let Some(component) = NonNull::new(instance) else {
            return Err(MasterError::Instantiate {
                fmu: self.path.clone(),
                instance: instance_name.to_string(),
                function: "fmi3InstantiateCoSimulation",
                log: environment.messages(),
            });
        };
        Ok(InstanceHandle {
            fmu: self,
            api: Api::Fmi3(functions),
            component,
            name: instance_name.to_string(),
            _callbacks: None,
            environment,
            warnings: 0,
            warnings_are_errors: false,
            fmi3: Some(Box::new(State {
                experiment: (0.0, None),
                in_step_mode: false,
                set_since_step: false,
                shadow: start_values(description),
                get_plans: Vec::new(),
                set_plans: Vec::new(),
                buffer: Vec::new(),
            })),
        })
    }
}

impl InstanceHandle<'_> {
    fn functions3(&self) -> fmi3_api::Functions {
        match self.api {
            Api::Fmi3(functions) => functions,
            Api::Fmi2(_) => unreachable!("an FMI 3.0 call on an FMI 2.0 instance"),
        }
    }

    fn state3(&mut self) -> &mut State {
        self.fmi3.as_mut().expect("an FMI 3.0 instance")
    }

    fn origin(&self) -> String {
        format!("{}: instance {:?}", self.fmu.path.display(), self.name)
    }

    /// The plan for the scalars `handles`, all of `family`, or what is wrong with them.
    fn plan(&self, handles: &[u32], family: Family, function: &str) -> Result<Plan, MasterError> {
        let description = self.fmu.description();
        let declared = &description.fmi3.as_ref().expect("FMI 3.0").declared;
        let mut offsets: HashMap<usize, usize> = HashMap::new();
        let mut plan = Plan {
            handles: handles.to_vec(),
            vrs: Vec::new(),
            elements: Vec::new(),
            positions: Vec::with_capacity(handles.len()),
        };
        for &handle in handles {
            let Some(variable) = description.variables.get(handle as usize) else {
                return Err(MasterError::Variable {
                    origin: self.origin(),
                    variable: format!("<variable number {handle}>"),
                    message: format!(
                        "{function}: the FMU lists only {} scalars",
                        description.variables.len()
                    ),
                });
            };
            let element = variable.fmi3.expect("an FMI 3.0 variable");
            if Family::of(variable.kind) != Some(family) {
                return Err(MasterError::Variable {
                    origin: self.origin(),
                    variable: variable.name.clone(),
                    message: format!(
                        "is {:?}, which {function} does not access (it takes {} variables)",
                        variable.kind,
                        family.name()
                    ),
                });
            }
            let whole = &declared[element.declared];
            let offset = *offsets.entry(element.declared).or_insert_with(|| {
                let offset = plan.elements.len();
                plan.vrs.push(whole.value_reference);
                plan.elements
                    .extend((whole.first..whole.first + whole.count).map(|k| k as u32));
                offset
            });
            plan.positions.push(offset + element.index);
        }
        Ok(plan)
    }

    /// The kept plan for `handles`, made and kept if there is none.
    fn planned(
        &mut self,
        handles: &[u32],
        setting: bool,
        function: &str,
    ) -> Result<usize, MasterError> {
        let state = self.fmi3.as_ref().expect("FMI 3.0");
        let plans = if setting {
            &state.set_plans
        } else {
            &state.get_plans
        };
        if let Some(at) = plans.iter().position(|p| p.handles == handles) {
            return Ok(at);
        }
        let plan = self.plan(handles, Family::Float64, function)?;
        let state = self.state3();
        let plans = if setting {
            &mut state.set_plans
        } else {
            &mut state.get_plans
        };
        if plans.len() == PLANS {
            plans.remove(0);
        }
        plans.push(plan);
        Ok(plans.len() - 1)
    }

    pub(super) fn setup_experiment3(
        &mut self,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), MasterError> {
        self.state3().experiment = (start, stop);
        Ok(())
    }

    pub(super) fn enter_initialization_mode3(&mut self) -> Result<(), MasterError> {
        let functions = self.functions3();
        let (start, stop) = self.state3().experiment;
        // SAFETY: a live instance of this library; plain values only.
        let status = unsafe {
            (functions.enter_initialization_mode)(
                self.component(),
                false,
                0.0,
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi3EnterInitializationMode", status, || {
            format!(" (startTime={start:e})")
        })
    }

    pub(super) fn exit_initialization_mode3(&mut self) -> Result<(), MasterError> {
        let functions = self.functions3();
        // SAFETY: a live instance of this library.
        let status = unsafe { (functions.exit_initialization_mode)(self.component()) };
        self.check("fmi3ExitInitializationMode", status, String::new)?;
        let state = self.state3();
        state.in_step_mode = true;
        state.set_since_step = false;
        Ok(())
    }

    pub(super) fn get_real3(
        &mut self,
        handles: &[u32],
        values: &mut [f64],
    ) -> Result<(), MasterError> {
        self.check_lengths("fmi3GetFloat64", handles.len(), values.len())?;
        let state = self.fmi3.as_ref().expect("FMI 3.0");
        if state.in_step_mode && state.set_since_step {
            return Err(MasterError::Unsupported {
                fmu: self.fmu.path.clone(),
                instance: self.name.clone(),
                function: "fmi3GetFloat64",
                message: "FMI 3.0 does not allow getting values after setting them in Step Mode without an fmi3DoStep in between".into(),
            });
        }
        let at = self.planned(handles, false, "fmi3GetFloat64")?;
        let functions = self.functions3();
        let component = self.component();
        let state = self.state3();
        let State {
            get_plans, buffer, ..
        } = state;
        let plan = &get_plans[at];
        buffer.resize(plan.elements.len(), 0.0);
        // SAFETY: `plan.vrs` lives for the call and `buffer` has room for the
        // `plan.elements.len()` values of those variables, the nValues passed.
        let status = unsafe {
            (functions.get_float64)(
                component,
                plan.vrs.as_ptr(),
                plan.vrs.len(),
                buffer.as_mut_ptr(),
                buffer.len(),
            )
        };
        for (value, &position) in values.iter_mut().zip(&plan.positions) {
            *value = buffer[position];
        }
        let fmu = self.fmu;
        self.check("fmi3GetFloat64", status, || {
            format!(" for the variables {}", names(fmu, handles))
        })
    }

    pub(super) fn set_real3(&mut self, handles: &[u32], values: &[f64]) -> Result<(), MasterError> {
        self.check_lengths("fmi3SetFloat64", handles.len(), values.len())?;
        let at = self.planned(handles, true, "fmi3SetFloat64")?;
        let functions = self.functions3();
        let component = self.component();
        let description = self.fmu.description();
        let state = self.state3();
        let State {
            set_plans,
            buffer,
            shadow,
            ..
        } = state;
        let plan = &set_plans[at];
        buffer.clear();
        buffer.extend(
            plan.elements
                .iter()
                .map(|&e| shadow[e as usize].unwrap_or(f64::NAN)),
        );
        for (&position, &value) in plan.positions.iter().zip(values) {
            buffer[position] = value;
        }
        // An element neither given nor known would go to the FMU as a made-up value.
        if let Some(unknown) = plan
            .elements
            .iter()
            .enumerate()
            .find(|&(k, &e)| shadow[e as usize].is_none() && !plan.positions.contains(&k))
        {
            let name = description.variables[*unknown.1 as usize].name.clone();
            return Err(MasterError::Variable {
                origin: self.origin(),
                variable: name,
                message: "has no start value and was not set: an FMI 3.0 array is set whole, so set all its elements".into(),
            });
        }
        // SAFETY: `plan.vrs` lives for the call and `buffer` holds the
        // `plan.elements.len()` values of those variables, the nValues passed.
        let status = unsafe {
            (functions.set_float64)(
                component,
                plan.vrs.as_ptr(),
                plan.vrs.len(),
                buffer.as_ptr(),
                buffer.len(),
            )
        };
        if status == fmi3_api::FMI3_OK || status == fmi3_api::FMI3_WARNING {
            for (&handle, &value) in handles.iter().zip(values) {
                shadow[handle as usize] = Some(value);
            }
            state.set_since_step = state.in_step_mode;
        }
        let fmu = self.fmu;
        self.check("fmi3SetFloat64", status, || {
            format!(" for the variables {}", names(fmu, handles))
        })
    }
}

/// The names of these scalars, for messages.
fn names(fmu: &Fmu, handles: &[u32]) -> String {
    {
        let variables = &fmu.description().variables;
        let names: Vec<&str> = handles
            .iter()
            .map(|&h| variables.get(h as usize).map_or("?", |v| v.name.as_str()))
            .collect();
        format!("{names:?}")
    }
}

impl InstanceHandle<'_> {
    /// `fmi3Get{Type}` of the variables of `plan`: their values, packed (arrays whole).
    fn get_packed<C: Copy + Default>(
        &mut self,
        function: &'static str,
        entry: Option<fmi3_api::Getter<C>>,
        plan: &Plan,
    ) -> Result<Vec<C>, MasterError> {
        let entry = entry.ok_or_else(|| self.missing(function))?;
        let mut packed = vec![C::default(); plan.elements.len()];
        // SAFETY: `plan.vrs` lives for the call; `packed` has room for the nValues passed;
        // `C` is the C type of `entry`'s values (fmi3.rs).
        let status = unsafe {
            entry(
                self.component(),
                plan.vrs.as_ptr(),
                plan.vrs.len(),
                packed.as_mut_ptr(),
                packed.len(),
            )
        };
        let fmu = self.fmu;
        self.check(function, status, || {
            format!(" for the variables {}", names(fmu, &plan.handles))
        })?;
        Ok(packed)
    }

    /// `fmi3Set{Type}` of the variables of `plan` to `values` (one per scalar asked for). An
    /// FMI 3.0 array is set whole, so every element of it must be among them.
    fn set_packed<C: Copy>(
        &mut self,
        function: &'static str,
        entry: Option<fmi3_api::Setter<C>>,
        plan: &Plan,
        values: impl Iterator<Item = C>,
    ) -> Result<(), MasterError> {
        let entry = entry.ok_or_else(|| self.missing(function))?;
        let mut packed: Vec<Option<C>> = vec![None; plan.elements.len()];
        for (&position, value) in plan.positions.iter().zip(values) {
            packed[position] = Some(value);
        }
        if let Some(k) = packed.iter().position(Option::is_none) {
            return Err(MasterError::Variable {
                origin: self.origin(),
                variable: self.fmu.description().variables[plan.elements[k] as usize]
                    .name
                    .clone(),
                message: format!(
                    "was not given: {function} sets an FMI 3.0 array whole, so set all its elements"
                ),
            });
        }
        let packed: Vec<C> = packed.into_iter().flatten().collect();
        // SAFETY: `plan.vrs` and `packed` (the nValues passed) live for the call; `C` is the
        // C type of `entry`'s values (fmi3.rs).
        let status = unsafe {
            entry(
                self.component(),
                plan.vrs.as_ptr(),
                plan.vrs.len(),
                packed.as_ptr(),
                packed.len(),
            )
        };
        if status == fmi3_api::FMI3_OK || status == fmi3_api::FMI3_WARNING {
            let state = self.state3();
            state.set_since_step = state.in_step_mode;
        }
        let fmu = self.fmu;
        self.check(function, status, || {
            format!(" for the variables {}", names(fmu, &plan.handles))
        })
    }

    /// Splits `handles` into the Int32 ones and the Enumeration ones (`fmi3Get/SetInt64`):
    /// the positions in `handles` of each.
    fn integer_families(
        &self,
        handles: &[u32],
        function: &str,
    ) -> Result<[Vec<usize>; 2], MasterError> {
        let variables = &self.fmu.description().variables;
        let mut families = [Vec::new(), Vec::new()];
        for (k, &handle) in handles.iter().enumerate() {
            match variables.get(handle as usize).map(|v| v.kind) {
                Some(VariableKind::Integer) => families[0].push(k),
                Some(VariableKind::Enumeration) => families[1].push(k),
                // `plan` names the variable and says what is wrong.
                _ => {
                    self.plan(&[handle], Family::Int32, function)?;
                }
            }
        }
        Ok(families)
    }

    pub(super) fn get_integer3(
        &mut self,
        handles: &[u32],
        values: &mut [i32],
    ) -> Result<(), MasterError> {
        self.check_lengths("fmi3GetInt32/fmi3GetInt64", handles.len(), values.len())?;
        let functions = self.functions3();
        let [int32, enumerations] = self.integer_families(handles, "fmi3GetInt32/fmi3GetInt64")?;
        if !int32.is_empty() {
            let subset: Vec<u32> = int32.iter().map(|&k| handles[k]).collect();
            let plan = self.plan(&subset, Family::Int32, "fmi3GetInt32")?;
            let packed = self.get_packed("fmi3GetInt32", functions.get_int32, &plan)?;
            for (&k, &position) in int32.iter().zip(&plan.positions) {
                values[k] = packed[position];
            }
        }
        if !enumerations.is_empty() {
            let subset: Vec<u32> = enumerations.iter().map(|&k| handles[k]).collect();
            let plan = self.plan(&subset, Family::Int64, "fmi3GetInt64")?;
            let packed = self.get_packed("fmi3GetInt64", functions.get_int64, &plan)?;
            for (&k, &position) in enumerations.iter().zip(&plan.positions) {
                // The items of an enumeration type are 32-bit (the reader refuses others).
                values[k] = i32::try_from(packed[position]).map_err(|_| MasterError::Variable {
                    origin: self.origin(),
                    variable: self.fmu.description().variables[handles[k] as usize]
                        .name
                        .clone(),
                    message: format!(
                        "fmi3GetInt64 gave {}, which is not the value of any item of its enumeration type (they are 32-bit integers)",
                        packed[position]
                    ),
                })?;
            }
        }
        Ok(())
    }

    pub(super) fn set_integer3(
        &mut self,
        handles: &[u32],
        values: &[i32],
    ) -> Result<(), MasterError> {
        self.check_lengths("fmi3SetInt32/fmi3SetInt64", handles.len(), values.len())?;
        let functions = self.functions3();
        let [int32, enumerations] = self.integer_families(handles, "fmi3SetInt32/fmi3SetInt64")?;
        if !int32.is_empty() {
            let subset: Vec<u32> = int32.iter().map(|&k| handles[k]).collect();
            let plan = self.plan(&subset, Family::Int32, "fmi3SetInt32")?;
            let given = int32.iter().map(|&k| values[k]);
            self.set_packed("fmi3SetInt32", functions.set_int32, &plan, given)?;
        }
        if !enumerations.is_empty() {
            let subset: Vec<u32> = enumerations.iter().map(|&k| handles[k]).collect();
            let plan = self.plan(&subset, Family::Int64, "fmi3SetInt64")?;
            let given = enumerations.iter().map(|&k| i64::from(values[k]));
            self.set_packed("fmi3SetInt64", functions.set_int64, &plan, given)?;
        }
        Ok(())
    }

    /// `fmi3GetInt64` of Int64 (and Enumeration) variables, the values exact.
    pub(super) fn get_int64_3(
        &mut self,
        handles: &[u32],
        values: &mut [i64],
    ) -> Result<(), MasterError> {
        self.check_lengths("fmi3GetInt64", handles.len(), values.len())?;
        let plan = self.plan(handles, Family::Int64, "fmi3GetInt64")?;
        let packed = self.get_packed("fmi3GetInt64", self.functions3().get_int64, &plan)?;
        for (value, &position) in values.iter_mut().zip(&plan.positions) {
            *value = packed[position];
        }
        Ok(())
    }

    /// `fmi3SetInt64` of Int64 (and Enumeration) variables; an array is set whole.
    pub(super) fn set_int64_3(
        &mut self,
        handles: &[u32],
        values: &[i64],
    ) -> Result<(), MasterError> {
        self.check_lengths("fmi3SetInt64", handles.len(), values.len())?;
        let plan = self.plan(handles, Family::Int64, "fmi3SetInt64")?;
        let set = self.functions3().set_int64;
        self.set_packed("fmi3SetInt64", set, &plan, values.iter().copied())
    }

    /// `fmi3GetBoolean`, the values as 0 and 1 (as `fmi2Boolean`).
    pub(super) fn get_boolean3(
        &mut self,
        handles: &[u32],
        values: &mut [i32],
    ) -> Result<(), MasterError> {
        self.check_lengths("fmi3GetBoolean", handles.len(), values.len())?;
        let plan = self.plan(handles, Family::Boolean, "fmi3GetBoolean")?;
        let packed = self.get_packed("fmi3GetBoolean", self.functions3().get_boolean, &plan)?;
        for (value, &position) in values.iter_mut().zip(&plan.positions) {
            *value = i32::from(packed[position]);
        }
        Ok(())
    }

    /// `fmi3SetBoolean` (any value but 0 is true); an array is set whole.
    pub(super) fn set_boolean3(
        &mut self,
        handles: &[u32],
        values: &[i32],
    ) -> Result<(), MasterError> {
        self.check_lengths("fmi3SetBoolean", handles.len(), values.len())?;
        let plan = self.plan(handles, Family::Boolean, "fmi3SetBoolean")?;
        let set = self.functions3().set_boolean;
        self.set_packed("fmi3SetBoolean", set, &plan, values.iter().map(|&v| v != 0))
    }

    pub(super) fn do_step3(&mut self, t: f64, h: f64) -> Result<(), MasterError> {
        let functions = self.functions3();
        let mut event_handling_needed = false;
        let mut terminate_simulation = false;
        let mut early_return = false;
        let mut last_successful_time = f64::NAN;
        // SAFETY: a live instance of this library; the four out-pointers point to locals that
        // live for the call.
        let status = unsafe {
            (functions.do_step)(
                self.component(),
                t,
                h,
                true,
                &mut event_handling_needed,
                &mut terminate_simulation,
                &mut early_return,
                &mut last_successful_time,
            )
        };
        self.check("fmi3DoStep", status, || format!(" at t={t:e} (step {h:e})"))?;
        self.state3().set_since_step = false;
        let refuse = |message: String| MasterError::Unsupported {
            fmu: self.fmu.path.clone(),
            instance: self.name.clone(),
            function: "fmi3DoStep",
            message,
        };
        if event_handling_needed {
            return Err(refuse(format!(
                "the step from t = {t:e} (step {h:e}) set eventHandlingNeeded (at t = {last_successful_time:e}): the FMU needs Event Mode, which the master does not use (it instantiates with eventModeUsed = false), and it must not ask for it then"
            )));
        }
        if terminate_simulation {
            return Err(refuse(format!(
                "the step from t = {t:e} (step {h:e}) set terminateSimulation (at t = {last_successful_time:e}): the FMU asks to stop the run"
            )));
        }
        if early_return {
            return Err(refuse(format!(
                "the step from t = {t:e} (step {h:e}) returned early at t = {last_successful_time:e}, although the master did not allow early returns"
            )));
        }
        let end = t + h;
        // Rounding, not a shorter step: as for the time grid.
        let tolerance = 1e-6 * h + 4.0 * f64::EPSILON * end.abs().max(t.abs());
        // NaN is not within it either.
        let within = (last_successful_time - end).abs() <= tolerance;
        if !within {
            return Err(refuse(format!(
                "the step from t = {t:e} (step {h:e}) reports lastSuccessfulTime = {last_successful_time:e}, not the end of the step {end:e}, without an early return"
            )));
        }
        Ok(())
    }

    pub(super) fn terminate3(&mut self) -> Result<(), MasterError> {
        let functions = self.functions3();
        // SAFETY: a live instance of this library.
        let status = unsafe { (functions.terminate)(self.component()) };
        self.state3().in_step_mode = false;
        self.check("fmi3Terminate", status, String::new)
    }

    pub(super) fn reset3(&mut self) -> Result<(), MasterError> {
        let functions = self.functions3();
        // SAFETY: a live instance of this library.
        let status = unsafe { (functions.reset)(self.component()) };
        self.check("fmi3Reset", status, String::new)?;
        let starts = start_values(self.fmu.description());
        let state = self.state3();
        state.in_step_mode = false;
        state.set_since_step = false;
        state.shadow = starts;
        Ok(())
    }
}
