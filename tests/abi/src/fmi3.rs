//! The same compile-time proof for the FMI 3.0 functions `export_fmu3!` emits (the 75 of
//! `fmi3Functions.h`, all in libfsmc.so beside the 2.0 ones): each coerces to the official
//! `fmi_sys::fmi3::fmi3XxxTYPE` that bindgen reads from the standard's `fmi3FunctionTypes.h`,
//! so a drifting parameter or result type (`fmi3Boolean` is C99 `bool`, `fmi3Status` the
//! C enum's `unsigned int`, `nValues` a `size_t` ...) fails the build. FMI 3.0 has no struct
//! in any signature (the callbacks are plain function pointers), so the signatures and the
//! typedefs are the whole ABI.

use fmi_sys::fmi3 as official;
use std::marker::PhantomData;

/// The FMI 3.0 types and functions of the FMU binary, emitted by the same macro line as in
/// crates/fmu.
mod ours {
    pub use fsmc_fmi_slave::ffi3::*;
    fsmc_fmi_slave::export_fmu3!(fsmc_models::AnyModel, fsmc_models::create_model);
}

/// Asserts `$ours` coerces to the official `fmi3<name>TYPE` (an `Option<unsafe extern "C" fn>`).
macro_rules! same_signature {
    ($($name:ident => $official:ident),* $(,)?) => {
        $( const _: official::$official = Some(ours::$name); )*
        /// The names checked, for the count test below.
        pub const CHECKED: &[&str] = &[$(stringify!($name)),*];
    };
}

same_signature! {
    fmi3ActivateModelPartition => fmi3ActivateModelPartitionTYPE,
    fmi3CompletedIntegratorStep => fmi3CompletedIntegratorStepTYPE,
    fmi3DeserializeFMUState => fmi3DeserializeFMUStateTYPE,
    fmi3DoStep => fmi3DoStepTYPE,
    fmi3EnterConfigurationMode => fmi3EnterConfigurationModeTYPE,
    fmi3EnterContinuousTimeMode => fmi3EnterContinuousTimeModeTYPE,
    fmi3EnterEventMode => fmi3EnterEventModeTYPE,
    fmi3EnterInitializationMode => fmi3EnterInitializationModeTYPE,
    fmi3EnterStepMode => fmi3EnterStepModeTYPE,
    fmi3EvaluateDiscreteStates => fmi3EvaluateDiscreteStatesTYPE,
    fmi3ExitConfigurationMode => fmi3ExitConfigurationModeTYPE,
    fmi3ExitInitializationMode => fmi3ExitInitializationModeTYPE,
    fmi3FreeFMUState => fmi3FreeFMUStateTYPE,
    fmi3FreeInstance => fmi3FreeInstanceTYPE,
    fmi3GetAdjointDerivative => fmi3GetAdjointDerivativeTYPE,
    fmi3GetBinary => fmi3GetBinaryTYPE,
    fmi3GetBoolean => fmi3GetBooleanTYPE,
    fmi3GetClock => fmi3GetClockTYPE,
    fmi3GetContinuousStateDerivatives => fmi3GetContinuousStateDerivativesTYPE,
    fmi3GetContinuousStates => fmi3GetContinuousStatesTYPE,
    fmi3GetDirectionalDerivative => fmi3GetDirectionalDerivativeTYPE,
    fmi3GetEventIndicators => fmi3GetEventIndicatorsTYPE,
    fmi3GetFMUState => fmi3GetFMUStateTYPE,
    fmi3GetFloat32 => fmi3GetFloat32TYPE,
    fmi3GetFloat64 => fmi3GetFloat64TYPE,
    fmi3GetInt16 => fmi3GetInt16TYPE,
    fmi3GetInt32 => fmi3GetInt32TYPE,
    fmi3GetInt64 => fmi3GetInt64TYPE,
    fmi3GetInt8 => fmi3GetInt8TYPE,
    fmi3GetIntervalDecimal => fmi3GetIntervalDecimalTYPE,
    fmi3GetIntervalFraction => fmi3GetIntervalFractionTYPE,
    fmi3GetNominalsOfContinuousStates => fmi3GetNominalsOfContinuousStatesTYPE,
    fmi3GetNumberOfContinuousStates => fmi3GetNumberOfContinuousStatesTYPE,
    fmi3GetNumberOfEventIndicators => fmi3GetNumberOfEventIndicatorsTYPE,
    fmi3GetNumberOfVariableDependencies => fmi3GetNumberOfVariableDependenciesTYPE,
    fmi3GetOutputDerivatives => fmi3GetOutputDerivativesTYPE,
    fmi3GetShiftDecimal => fmi3GetShiftDecimalTYPE,
    fmi3GetShiftFraction => fmi3GetShiftFractionTYPE,
    fmi3GetString => fmi3GetStringTYPE,
    fmi3GetUInt16 => fmi3GetUInt16TYPE,
    fmi3GetUInt32 => fmi3GetUInt32TYPE,
    fmi3GetUInt64 => fmi3GetUInt64TYPE,
    fmi3GetUInt8 => fmi3GetUInt8TYPE,
    fmi3GetVariableDependencies => fmi3GetVariableDependenciesTYPE,
    fmi3GetVersion => fmi3GetVersionTYPE,
    fmi3InstantiateCoSimulation => fmi3InstantiateCoSimulationTYPE,
    fmi3InstantiateModelExchange => fmi3InstantiateModelExchangeTYPE,
    fmi3InstantiateScheduledExecution => fmi3InstantiateScheduledExecutionTYPE,
    fmi3Reset => fmi3ResetTYPE,
    fmi3SerializeFMUState => fmi3SerializeFMUStateTYPE,
    fmi3SerializedFMUStateSize => fmi3SerializedFMUStateSizeTYPE,
    fmi3SetBinary => fmi3SetBinaryTYPE,
    fmi3SetBoolean => fmi3SetBooleanTYPE,
    fmi3SetClock => fmi3SetClockTYPE,
    fmi3SetContinuousStates => fmi3SetContinuousStatesTYPE,
    fmi3SetDebugLogging => fmi3SetDebugLoggingTYPE,
    fmi3SetFMUState => fmi3SetFMUStateTYPE,
    fmi3SetFloat32 => fmi3SetFloat32TYPE,
    fmi3SetFloat64 => fmi3SetFloat64TYPE,
    fmi3SetInt16 => fmi3SetInt16TYPE,
    fmi3SetInt32 => fmi3SetInt32TYPE,
    fmi3SetInt64 => fmi3SetInt64TYPE,
    fmi3SetInt8 => fmi3SetInt8TYPE,
    fmi3SetIntervalDecimal => fmi3SetIntervalDecimalTYPE,
    fmi3SetIntervalFraction => fmi3SetIntervalFractionTYPE,
    fmi3SetShiftDecimal => fmi3SetShiftDecimalTYPE,
    fmi3SetShiftFraction => fmi3SetShiftFractionTYPE,
    fmi3SetString => fmi3SetStringTYPE,
    fmi3SetTime => fmi3SetTimeTYPE,
    fmi3SetUInt16 => fmi3SetUInt16TYPE,
    fmi3SetUInt32 => fmi3SetUInt32TYPE,
    fmi3SetUInt64 => fmi3SetUInt64TYPE,
    fmi3SetUInt8 => fmi3SetUInt8TYPE,
    fmi3Terminate => fmi3TerminateTYPE,
    fmi3UpdateDiscreteStates => fmi3UpdateDiscreteStatesTYPE,
}

/// Asserts that two types are the same type.
macro_rules! same_type {
    ($($ours:ty = $official:ty),* $(,)?) => {
        $( const _: PhantomData<$ours> = PhantomData::<$official>; )*
    };
}

// Every typedef of the FMI 3.0 shell is the official one (the enums included: `unsigned int`).
same_type! {
    ours::Fmi3Instance = official::fmi3Instance,
    ours::Fmi3InstanceEnvironment = official::fmi3InstanceEnvironment,
    ours::Fmi3FmuState = official::fmi3FMUState,
    ours::Fmi3ValueReference = official::fmi3ValueReference,
    ours::Fmi3Float64 = official::fmi3Float64,
    ours::Fmi3Float32 = official::fmi3Float32,
    ours::Fmi3Boolean = official::fmi3Boolean,
    ours::Fmi3Clock = official::fmi3Clock,
    ours::Fmi3Char = official::fmi3Char,
    ours::Fmi3String = official::fmi3String,
    ours::Fmi3Byte = official::fmi3Byte,
    ours::Fmi3Binary = official::fmi3Binary,
    ours::Fmi3Status = official::fmi3Status,
    ours::Fmi3DependencyKind = official::fmi3DependencyKind,
    ours::Fmi3IntervalQualifier = official::fmi3IntervalQualifier,
    ours::Fmi3LogMessageCallback = official::fmi3LogMessageCallback,
    ours::Fmi3IntermediateUpdateCallback = official::fmi3IntermediateUpdateCallback,
    ours::Fmi3ClockUpdateCallback = official::fmi3ClockUpdateCallback,
    ours::Fmi3PreemptionCallback = official::fmi3LockPreemptionCallback,
    ours::Fmi3PreemptionCallback = official::fmi3UnlockPreemptionCallback,
}

#[cfg(test)]
mod tests {
    /// The proof is the compilation; this counts that all 75 functions are covered, and that
    /// they are the names the slave layer lists (what the exporter checks in a binary).
    #[test]
    fn all_75_fmi3_functions_are_checked() {
        let mut names: Vec<&str> = super::CHECKED.to_vec();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), 75, "{names:?}");
        let mut listed = fsmc_fmi_slave::ffi3::FMI3_FUNCTIONS.to_vec();
        listed.sort();
        assert_eq!(names, listed);
    }

    /// The official constants agree with the values fsmc uses.
    #[test]
    fn status_values_match() {
        use fmi_sys::fmi3 as o;
        assert_eq!(o::fmi3Status_fmi3OK, fsmc_fmi::Status::Ok as u32);
        assert_eq!(o::fmi3Status_fmi3Warning, fsmc_fmi::Status::Warning as u32);
        assert_eq!(o::fmi3Status_fmi3Discard, fsmc_fmi::Status::Discard as u32);
        assert_eq!(o::fmi3Status_fmi3Error, fsmc_fmi::Status::Error as u32);
        assert_eq!(o::fmi3Status_fmi3Fatal, fsmc_fmi::Status::Fatal as u32);
    }
}
