//! The FMI 3.0 Co-Simulation state machine: the states and, for every function that takes
//! an instance, the states in which the standard allows the call (FMI 3.0.1, "Common State
//! Machine" and the Co-Simulation state machine). A call outside them returns fmi3Error, and
//! every fmi3Error leaves the instance in Terminated.

use fsmc_fmi::BaseType3;

/// The states of a Co-Simulation instance, as bits. ConfigurationMode, ReconfigurationMode
/// and IntermediateUpdateMode exist in the standard; these FMUs never enter them (no
/// structural parameters, no intermediate update), but the function masks name them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State3 {
    Instantiated = 1 << 0,
    ConfigurationMode = 1 << 1,
    InitializationMode = 1 << 2,
    EventMode = 1 << 3,
    StepMode = 1 << 4,
    ReconfigurationMode = 1 << 5,
    IntermediateUpdateMode = 1 << 6,
    Terminated = 1 << 7,
}

impl State3 {
    pub const ALL: [State3; 8] = [
        State3::Instantiated,
        State3::ConfigurationMode,
        State3::InitializationMode,
        State3::EventMode,
        State3::StepMode,
        State3::ReconfigurationMode,
        State3::IntermediateUpdateMode,
        State3::Terminated,
    ];

    pub fn name(self) -> &'static str {
        match self {
            State3::Instantiated => "Instantiated",
            State3::ConfigurationMode => "ConfigurationMode",
            State3::InitializationMode => "InitializationMode",
            State3::EventMode => "EventMode",
            State3::StepMode => "StepMode",
            State3::ReconfigurationMode => "ReconfigurationMode",
            State3::IntermediateUpdateMode => "IntermediateUpdateMode",
            State3::Terminated => "Terminated",
        }
    }

    /// The state of a bit pattern written by `state as u8`.
    pub fn from_bits(bits: u8) -> Option<State3> {
        State3::ALL.into_iter().find(|s| *s as u8 == bits)
    }
}

const INST: u8 = State3::Instantiated as u8;
const CONF: u8 = State3::ConfigurationMode as u8;
const INIT: u8 = State3::InitializationMode as u8;
const EVENT: u8 = State3::EventMode as u8;
const STEP: u8 = State3::StepMode as u8;
const RECONF: u8 = State3::ReconfigurationMode as u8;
const IUM: u8 = State3::IntermediateUpdateMode as u8;
const TERM: u8 = State3::Terminated as u8;
const ALL: u8 = INST | CONF | INIT | EVENT | STEP | RECONF | IUM | TERM;

/// Every FMI 3.0 function that takes an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function3 {
    SetDebugLogging,
    FreeInstance,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    GetClock,
    SetClock,
    GetNumberOfVariableDependencies,
    GetVariableDependencies,
    GetFMUState,
    SetFMUState,
    FreeFMUState,
    SerializedFMUStateSize,
    SerializeFMUState,
    DeserializeFMUState,
    GetDirectionalDerivative,
    GetAdjointDerivative,
    EnterConfigurationMode,
    ExitConfigurationMode,
    GetIntervalDecimal,
    GetIntervalFraction,
    GetShiftDecimal,
    GetShiftFraction,
    SetIntervalDecimal,
    SetIntervalFraction,
    SetShiftDecimal,
    SetShiftFraction,
    EvaluateDiscreteStates,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStateDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetNumberOfEventIndicators,
    GetNumberOfContinuousStates,
    EnterStepMode,
    GetOutputDerivatives,
    DoStep,
    ActivateModelPartition,
    /// `fmi3Get<type>` (an Enumeration is read with Int64).
    Get(BaseType3),
    /// `fmi3Set<type>`.
    Set(BaseType3),
}

impl Function3 {
    /// Every function, the typed ones once per type with a Get/Set function.
    pub fn all() -> Vec<Function3> {
        let mut all = vec![
            Function3::SetDebugLogging,
            Function3::FreeInstance,
            Function3::EnterInitializationMode,
            Function3::ExitInitializationMode,
            Function3::EnterEventMode,
            Function3::Terminate,
            Function3::Reset,
            Function3::GetClock,
            Function3::SetClock,
            Function3::GetNumberOfVariableDependencies,
            Function3::GetVariableDependencies,
            Function3::GetFMUState,
            Function3::SetFMUState,
            Function3::FreeFMUState,
            Function3::SerializedFMUStateSize,
            Function3::SerializeFMUState,
            Function3::DeserializeFMUState,
            Function3::GetDirectionalDerivative,
            Function3::GetAdjointDerivative,
            Function3::EnterConfigurationMode,
            Function3::ExitConfigurationMode,
            Function3::GetIntervalDecimal,
            Function3::GetIntervalFraction,
            Function3::GetShiftDecimal,
            Function3::GetShiftFraction,
            Function3::SetIntervalDecimal,
            Function3::SetIntervalFraction,
            Function3::SetShiftDecimal,
            Function3::SetShiftFraction,
            Function3::EvaluateDiscreteStates,
            Function3::UpdateDiscreteStates,
            Function3::EnterContinuousTimeMode,
            Function3::CompletedIntegratorStep,
            Function3::SetTime,
            Function3::SetContinuousStates,
            Function3::GetContinuousStateDerivatives,
            Function3::GetEventIndicators,
            Function3::GetContinuousStates,
            Function3::GetNominalsOfContinuousStates,
            Function3::GetNumberOfEventIndicators,
            Function3::GetNumberOfContinuousStates,
            Function3::EnterStepMode,
            Function3::GetOutputDerivatives,
            Function3::DoStep,
            Function3::ActivateModelPartition,
        ];
        for t in BaseType3::ALL {
            if !matches!(t, BaseType3::Enumeration | BaseType3::Clock) {
                all.push(Function3::Get(t));
                all.push(Function3::Set(t));
            }
        }
        all
    }

    pub fn name(self) -> &'static str {
        match self {
            Function3::SetDebugLogging => "fmi3SetDebugLogging",
            Function3::FreeInstance => "fmi3FreeInstance",
            Function3::EnterInitializationMode => "fmi3EnterInitializationMode",
            Function3::ExitInitializationMode => "fmi3ExitInitializationMode",
            Function3::EnterEventMode => "fmi3EnterEventMode",
            Function3::Terminate => "fmi3Terminate",
            Function3::Reset => "fmi3Reset",
            Function3::GetClock => "fmi3GetClock",
            Function3::SetClock => "fmi3SetClock",
            Function3::GetNumberOfVariableDependencies => "fmi3GetNumberOfVariableDependencies",
            Function3::GetVariableDependencies => "fmi3GetVariableDependencies",
            Function3::GetFMUState => "fmi3GetFMUState",
            Function3::SetFMUState => "fmi3SetFMUState",
            Function3::FreeFMUState => "fmi3FreeFMUState",
            Function3::SerializedFMUStateSize => "fmi3SerializedFMUStateSize",
            Function3::SerializeFMUState => "fmi3SerializeFMUState",
            Function3::DeserializeFMUState => "fmi3DeserializeFMUState",
            Function3::GetDirectionalDerivative => "fmi3GetDirectionalDerivative",
            Function3::GetAdjointDerivative => "fmi3GetAdjointDerivative",
            Function3::EnterConfigurationMode => "fmi3EnterConfigurationMode",
            Function3::ExitConfigurationMode => "fmi3ExitConfigurationMode",
            Function3::GetIntervalDecimal => "fmi3GetIntervalDecimal",
            Function3::GetIntervalFraction => "fmi3GetIntervalFraction",
            Function3::GetShiftDecimal => "fmi3GetShiftDecimal",
            Function3::GetShiftFraction => "fmi3GetShiftFraction",
            Function3::SetIntervalDecimal => "fmi3SetIntervalDecimal",
            Function3::SetIntervalFraction => "fmi3SetIntervalFraction",
            Function3::SetShiftDecimal => "fmi3SetShiftDecimal",
            Function3::SetShiftFraction => "fmi3SetShiftFraction",
            Function3::EvaluateDiscreteStates => "fmi3EvaluateDiscreteStates",
            Function3::UpdateDiscreteStates => "fmi3UpdateDiscreteStates",
            Function3::EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
            Function3::CompletedIntegratorStep => "fmi3CompletedIntegratorStep",
            Function3::SetTime => "fmi3SetTime",
            Function3::SetContinuousStates => "fmi3SetContinuousStates",
            Function3::GetContinuousStateDerivatives => "fmi3GetContinuousStateDerivatives",
            Function3::GetEventIndicators => "fmi3GetEventIndicators",
            Function3::GetContinuousStates => "fmi3GetContinuousStates",
            Function3::GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates",
            Function3::GetNumberOfEventIndicators => "fmi3GetNumberOfEventIndicators",
            Function3::GetNumberOfContinuousStates => "fmi3GetNumberOfContinuousStates",
            Function3::EnterStepMode => "fmi3EnterStepMode",
            Function3::GetOutputDerivatives => "fmi3GetOutputDerivatives",
            Function3::DoStep => "fmi3DoStep",
            Function3::ActivateModelPartition => "fmi3ActivateModelPartition",
            Function3::Get(BaseType3::Float32) => "fmi3GetFloat32",
            Function3::Set(BaseType3::Float32) => "fmi3SetFloat32",
            Function3::Get(BaseType3::Float64) => "fmi3GetFloat64",
            Function3::Set(BaseType3::Float64) => "fmi3SetFloat64",
            Function3::Get(BaseType3::Int8) => "fmi3GetInt8",
            Function3::Set(BaseType3::Int8) => "fmi3SetInt8",
            Function3::Get(BaseType3::UInt8) => "fmi3GetUInt8",
            Function3::Set(BaseType3::UInt8) => "fmi3SetUInt8",
            Function3::Get(BaseType3::Int16) => "fmi3GetInt16",
            Function3::Set(BaseType3::Int16) => "fmi3SetInt16",
            Function3::Get(BaseType3::UInt16) => "fmi3GetUInt16",
            Function3::Set(BaseType3::UInt16) => "fmi3SetUInt16",
            Function3::Get(BaseType3::Int32) => "fmi3GetInt32",
            Function3::Set(BaseType3::Int32) => "fmi3SetInt32",
            Function3::Get(BaseType3::UInt32) => "fmi3GetUInt32",
            Function3::Set(BaseType3::UInt32) => "fmi3SetUInt32",
            Function3::Get(BaseType3::Int64) => "fmi3GetInt64",
            Function3::Set(BaseType3::Int64) => "fmi3SetInt64",
            Function3::Get(BaseType3::UInt64) => "fmi3GetUInt64",
            Function3::Set(BaseType3::UInt64) => "fmi3SetUInt64",
            Function3::Get(BaseType3::Boolean) => "fmi3GetBoolean",
            Function3::Set(BaseType3::Boolean) => "fmi3SetBoolean",
            Function3::Get(BaseType3::String) => "fmi3GetString",
            Function3::Set(BaseType3::String) => "fmi3SetString",
            Function3::Get(BaseType3::Binary) => "fmi3GetBinary",
            Function3::Set(BaseType3::Binary) => "fmi3SetBinary",
            Function3::Get(BaseType3::Enumeration) => "fmi3GetInt64",
            Function3::Set(BaseType3::Enumeration) => "fmi3SetInt64",
            Function3::Get(BaseType3::Clock) => "fmi3GetClock",
            Function3::Set(BaseType3::Clock) => "fmi3SetClock",
        }
    }

    /// The states in which the standard allows the call.
    #[inline]
    pub fn allowed_states(self) -> u8 {
        match self {
            Function3::SetDebugLogging => ALL,
            Function3::FreeInstance => ALL & !IUM,
            Function3::EnterInitializationMode => INST,
            Function3::ExitInitializationMode => INIT,
            Function3::EnterEventMode => STEP,
            Function3::Terminate => EVENT | STEP | RECONF,
            Function3::Reset => ALL & !IUM,
            Function3::GetClock => EVENT,
            Function3::SetClock => EVENT,
            Function3::GetNumberOfVariableDependencies => ALL,
            Function3::GetVariableDependencies => ALL,
            Function3::GetFMUState => ALL,
            Function3::SetFMUState => ALL,
            Function3::FreeFMUState => ALL,
            Function3::SerializedFMUStateSize => ALL,
            Function3::SerializeFMUState => ALL,
            Function3::DeserializeFMUState => ALL,
            Function3::GetDirectionalDerivative => INIT | EVENT | STEP | TERM,
            Function3::GetAdjointDerivative => INIT | EVENT | STEP | TERM,
            Function3::EnterConfigurationMode => INST | EVENT | STEP,
            Function3::ExitConfigurationMode => CONF | RECONF,
            Function3::GetIntervalDecimal => INIT | EVENT,
            Function3::GetIntervalFraction => INIT | EVENT,
            Function3::GetShiftDecimal => INIT,
            Function3::GetShiftFraction => INIT,
            Function3::SetIntervalDecimal => CONF | INIT | EVENT | RECONF,
            Function3::SetIntervalFraction => CONF | INIT | EVENT | RECONF,
            Function3::SetShiftDecimal => CONF | INIT | EVENT | RECONF,
            Function3::SetShiftFraction => CONF | INIT | EVENT | RECONF,
            Function3::EvaluateDiscreteStates => EVENT,
            Function3::UpdateDiscreteStates => EVENT,
            Function3::EnterContinuousTimeMode => 0,
            Function3::CompletedIntegratorStep => 0,
            Function3::SetTime => 0,
            Function3::SetContinuousStates => 0,
            Function3::GetContinuousStateDerivatives => 0,
            Function3::GetEventIndicators => 0,
            Function3::GetContinuousStates => 0,
            Function3::GetNominalsOfContinuousStates => 0,
            Function3::GetNumberOfEventIndicators => 0,
            Function3::GetNumberOfContinuousStates => 0,
            Function3::EnterStepMode => EVENT,
            Function3::GetOutputDerivatives => STEP | IUM | TERM,
            Function3::DoStep => STEP,
            Function3::ActivateModelPartition => 0,
            // Start values in Instantiated, structural parameters in the configuration
            // modes, values for debugging in Terminated.
            Function3::Get(_) => ALL,
            Function3::Set(_) => ALL & !TERM,
        }
    }

    /// Is the call allowed in `state`?
    #[inline]
    pub fn allowed_in(self, state: State3) -> bool {
        self.allowed_states() & state as u8 != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_c_names() {
        let all = Function3::all();
        assert_eq!(all.len(), 45 + 26);
        let mut names: Vec<&str> = all.iter().map(|f| f.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), all.len(), "every name once");
        assert_eq!(Function3::Get(BaseType3::Float64).name(), "fmi3GetFloat64");
        assert_eq!(
            Function3::DeserializeFMUState.name(),
            "fmi3DeserializeFMUState"
        );
        assert!(Function3::DoStep.allowed_in(State3::StepMode));
        assert!(!Function3::DoStep.allowed_in(State3::EventMode));
        assert!(Function3::Get(BaseType3::Float64).allowed_in(State3::Terminated));
        assert!(!Function3::Set(BaseType3::Float64).allowed_in(State3::Terminated));
        assert_eq!(Function3::SetTime.allowed_states(), 0);
    }
}
