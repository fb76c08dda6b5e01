//! The FMI 2.0 Co-Simulation state machine: its states and, for every function that takes
//! an instance, the states in which the standard allows the call. Version-independent
//! vocabulary for the instance; the lifecycle that moves between the states is in
//! `instance.rs`.

/// The states of the FMI 2.0 Co-Simulation state machine, as bits so that each function
/// can say in which states it may be called.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepInProgress = 1 << 3,
    StepFailed = 1 << 4,
    StepCanceled = 1 << 5,
    Terminated = 1 << 6,
    Error = 1 << 7,
    Fatal = 1 << 8,
}

impl State {
    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepInProgress => "StepInProgress",
            State::StepFailed => "StepFailed",
            State::StepCanceled => "StepCanceled",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::Fatal => "Fatal",
        }
    }
}

const INSTANTIATED: u16 = State::Instantiated as u16;
const INIT: u16 = State::InitializationMode as u16;
const STEP_COMPLETE: u16 = State::StepComplete as u16;
const STEP_IN_PROGRESS: u16 = State::StepInProgress as u16;
const STEP_FAILED: u16 = State::StepFailed as u16;
const STEP_CANCELED: u16 = State::StepCanceled as u16;
const TERMINATED: u16 = State::Terminated as u16;
const ERROR: u16 = State::Error as u16;

/// Every function of the FMI 2.0 common and Co-Simulation API that takes an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeSerializeFmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Function {
    pub fn name(self) -> &'static str {
        match self {
            Function::SetDebugLogging => "fmi2SetDebugLogging",
            Function::FreeInstance => "fmi2FreeInstance",
            Function::SetupExperiment => "fmi2SetupExperiment",
            Function::EnterInitializationMode => "fmi2EnterInitializationMode",
            Function::ExitInitializationMode => "fmi2ExitInitializationMode",
            Function::Terminate => "fmi2Terminate",
            Function::Reset => "fmi2Reset",
            Function::GetReal => "fmi2GetReal",
            Function::GetInteger => "fmi2GetInteger",
            Function::GetBoolean => "fmi2GetBoolean",
            Function::GetString => "fmi2GetString",
            Function::SetReal => "fmi2SetReal",
            Function::SetInteger => "fmi2SetInteger",
            Function::SetBoolean => "fmi2SetBoolean",
            Function::SetString => "fmi2SetString",
            Function::GetFmuState => "fmi2GetFMUstate",
            Function::SetFmuState => "fmi2SetFMUstate",
            Function::FreeFmuState => "fmi2FreeFMUstate",
            Function::SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            Function::SerializeFmuState => "fmi2SerializeFMUstate",
            Function::DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            Function::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Function::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Function::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Function::DoStep => "fmi2DoStep",
            Function::CancelStep => "fmi2CancelStep",
            Function::GetStatus => "fmi2GetStatus",
            Function::GetRealStatus => "fmi2GetRealStatus",
            Function::GetIntegerStatus => "fmi2GetIntegerStatus",
            Function::GetBooleanStatus => "fmi2GetBooleanStatus",
            Function::GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// The states in which the standard allows the call (FMI 2.0.4, section 4.2.4).
    /// `#[inline]`: checked on every call of the hot path, from another crate.
    #[inline]
    pub fn allowed_states(self) -> u16 {
        let free =
            INSTANTIATED | INIT | STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
        let get = INIT | STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
        match self {
            Function::SetDebugLogging => free | STEP_IN_PROGRESS,
            Function::FreeInstance | Function::Reset => free,
            Function::SetupExperiment | Function::EnterInitializationMode => INSTANTIATED,
            Function::ExitInitializationMode => INIT,
            Function::Terminate => STEP_COMPLETE | STEP_FAILED,
            Function::GetReal
            | Function::GetInteger
            | Function::GetBoolean
            | Function::GetString
            | Function::GetDirectionalDerivative => get,
            Function::SetReal => INSTANTIATED | INIT | STEP_COMPLETE,
            Function::SetInteger | Function::SetBoolean | Function::SetString => {
                INSTANTIATED | INIT | STEP_COMPLETE
            }
            Function::GetFmuState
            | Function::SetFmuState
            | Function::FreeFmuState
            | Function::SerializedFmuStateSize
            | Function::SerializeFmuState
            | Function::DeSerializeFmuState => free,
            Function::SetRealInputDerivatives => INSTANTIATED | INIT | STEP_COMPLETE,
            Function::GetRealOutputDerivatives => {
                STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR
            }
            Function::DoStep => STEP_COMPLETE,
            Function::CancelStep => STEP_IN_PROGRESS,
            Function::GetStatus
            | Function::GetRealStatus
            | Function::GetIntegerStatus
            | Function::GetBooleanStatus
            // Not in StepCanceled: the FMI 2.0 CS table has no fmi2Get*Status there (as the
            // FMU SDK's MASK_fmi2GetStatus, which implements that table).
            | Function::GetStringStatus => STEP_COMPLETE | STEP_IN_PROGRESS | STEP_FAILED | TERMINATED,
        }
    }
}
