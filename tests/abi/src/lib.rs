//! Compile-time proof that every `fmi2*` function `export_fmu!` emits (as in libfsmc.so) has exactly the type
//! of the official FMI 2.0 prototype: `fmi_sys::fmi2::fmi2XxxTYPE` is what bindgen reads from
//! the standard's `fmi2FunctionTypes.h` (shipped in fmi-sys). A function pointer coerces to
//! such a type only if every parameter and the result are the same types, so this crate does
//! not compile if one signature drifts. (The only freedom coercion allows is a safe `extern
//! "C" fn` standing for an `unsafe` one, which is not part of the C ABI.)
//!
//! `fmi2Instantiate` takes `const fmi2CallbackFunctions*`, a struct that fsmc declares itself
//! (the main build must not need bindgen): for it, every other parameter is checked against the
//! official prototype's parameter types, and the struct is checked field by field (same field
//! types, same offsets, same size and alignment).

#![allow(non_snake_case)]

pub mod fmi3;

use fmi_sys::fmi2 as official;
use std::marker::PhantomData;

/// The FMI types and the functions of the FMU binary, emitted here by the same macro line as
/// in crates/fmu.
mod ours {
    pub use fsmc_fmi_slave::ffi::*;
    fsmc_fmi_slave::export_fmu!(fsmc_models::AnyModel, fsmc_models::create_model);
}
use std::mem::{align_of, offset_of, size_of};

/// Asserts `$ours` coerces to the official `fmi2<name>TYPE` (an `Option<unsafe extern "C" fn>`).
macro_rules! same_signature {
    ($($name:ident => $official:ident),* $(,)?) => {
        $( const _: official::$official = Some(ours::$name); )*
        /// The names checked, for the count test below.
        pub const CHECKED: &[&str] = &[$(stringify!($name)),*];
    };
}

same_signature! {
    fmi2GetTypesPlatform => fmi2GetTypesPlatformTYPE,
    fmi2GetVersion => fmi2GetVersionTYPE,
    fmi2SetDebugLogging => fmi2SetDebugLoggingTYPE,
    fmi2FreeInstance => fmi2FreeInstanceTYPE,
    fmi2SetupExperiment => fmi2SetupExperimentTYPE,
    fmi2EnterInitializationMode => fmi2EnterInitializationModeTYPE,
    fmi2ExitInitializationMode => fmi2ExitInitializationModeTYPE,
    fmi2Terminate => fmi2TerminateTYPE,
    fmi2Reset => fmi2ResetTYPE,
    fmi2GetReal => fmi2GetRealTYPE,
    fmi2GetInteger => fmi2GetIntegerTYPE,
    fmi2GetBoolean => fmi2GetBooleanTYPE,
    fmi2GetString => fmi2GetStringTYPE,
    fmi2SetReal => fmi2SetRealTYPE,
    fmi2SetInteger => fmi2SetIntegerTYPE,
    fmi2SetBoolean => fmi2SetBooleanTYPE,
    fmi2SetString => fmi2SetStringTYPE,
    fmi2GetFMUstate => fmi2GetFMUstateTYPE,
    fmi2SetFMUstate => fmi2SetFMUstateTYPE,
    fmi2FreeFMUstate => fmi2FreeFMUstateTYPE,
    fmi2SerializedFMUstateSize => fmi2SerializedFMUstateSizeTYPE,
    fmi2SerializeFMUstate => fmi2SerializeFMUstateTYPE,
    fmi2DeSerializeFMUstate => fmi2DeSerializeFMUstateTYPE,
    fmi2GetDirectionalDerivative => fmi2GetDirectionalDerivativeTYPE,
    fmi2SetRealInputDerivatives => fmi2SetRealInputDerivativesTYPE,
    fmi2GetRealOutputDerivatives => fmi2GetRealOutputDerivativesTYPE,
    fmi2DoStep => fmi2DoStepTYPE,
    fmi2CancelStep => fmi2CancelStepTYPE,
    fmi2GetStatus => fmi2GetStatusTYPE,
    fmi2GetRealStatus => fmi2GetRealStatusTYPE,
    fmi2GetIntegerStatus => fmi2GetIntegerStatusTYPE,
    fmi2GetBooleanStatus => fmi2GetBooleanStatusTYPE,
    fmi2GetStringStatus => fmi2GetStringStatusTYPE,
}

// --- fmi2Instantiate -------------------------------------------------------------------------

/// The parameter and result types of a 7-parameter C function pointer type.
pub trait Signature7 {
    type Params;
    type Result;
}

impl<A, B, C, D, E, F, G, R> Signature7 for Option<unsafe extern "C" fn(A, B, C, D, E, F, G) -> R> {
    type Params = (A, B, C, D, E, F, G);
    type Result = R;
}

type OfficialInstantiate = <official::fmi2InstantiateTYPE as Signature7>::Params;
type OfficialInstantiateResult = <official::fmi2InstantiateTYPE as Signature7>::Result;

/// The official parameter list of fmi2Instantiate is exactly this one (checked below), with the
/// official struct pointer in fifth place.
const _: PhantomData<OfficialInstantiate> = PhantomData::<(
    official::fmi2String,
    official::fmi2Type,
    official::fmi2String,
    official::fmi2String,
    *const official::fmi2CallbackFunctions,
    official::fmi2Boolean,
    official::fmi2Boolean,
)>;
const _: PhantomData<OfficialInstantiateResult> = PhantomData::<official::fmi2Component>;

/// fsmc's fmi2Instantiate has that list with fsmc's struct pointer in fifth place.
const _: unsafe extern "C" fn(
    official::fmi2String,
    official::fmi2Type,
    official::fmi2String,
    official::fmi2String,
    *const ours::Fmi2CallbackFunctions,
    official::fmi2Boolean,
    official::fmi2Boolean,
) -> official::fmi2Component = ours::fmi2Instantiate;

/// Each field of fsmc's struct has the type of the official field of the same position.
const _: fn(&ours::Fmi2CallbackFunctions) -> &official::fmi2CallbackLogger = |s| &s.logger;
const _: fn(&ours::Fmi2CallbackFunctions) -> &official::fmi2CallbackAllocateMemory =
    |s| &s.allocate_memory;
const _: fn(&ours::Fmi2CallbackFunctions) -> &official::fmi2CallbackFreeMemory = |s| &s.free_memory;
const _: fn(&ours::Fmi2CallbackFunctions) -> &official::fmi2StepFinished = |s| &s.step_finished;
const _: fn(&ours::Fmi2CallbackFunctions) -> &official::fmi2ComponentEnvironment =
    |s| &s.component_environment;
/// Exhaustive: a field added to fsmc's struct breaks this destructuring.
const _: fn(ours::Fmi2CallbackFunctions) = |s| {
    let ours::Fmi2CallbackFunctions {
        logger: _,
        allocate_memory: _,
        free_memory: _,
        step_finished: _,
        component_environment: _,
    } = s;
};
const _: fn(official::fmi2CallbackFunctions) = |s| {
    let official::fmi2CallbackFunctions {
        logger: _,
        allocateMemory: _,
        freeMemory: _,
        stepFinished: _,
        componentEnvironment: _,
    } = s;
};

macro_rules! same_offset {
    ($($ours:ident = $official:ident),* $(,)?) => {
        $( const _: () = assert!(
            offset_of!(ours::Fmi2CallbackFunctions, $ours)
                == offset_of!(official::fmi2CallbackFunctions, $official)
        ); )*
    };
}
same_offset! {
    logger = logger,
    allocate_memory = allocateMemory,
    free_memory = freeMemory,
    step_finished = stepFinished,
    component_environment = componentEnvironment,
}
const _: () = assert!(
    size_of::<ours::Fmi2CallbackFunctions>() == size_of::<official::fmi2CallbackFunctions>()
);
const _: () = assert!(
    align_of::<ours::Fmi2CallbackFunctions>() == align_of::<official::fmi2CallbackFunctions>()
);

// --- the typedefs ----------------------------------------------------------------------------

/// Asserts that two types are the same type.
macro_rules! same_type {
    ($($ours:ty = $official:ty),* $(,)?) => {
        $( const _: PhantomData<$ours> = PhantomData::<$official>; )*
    };
}

// Every typedef of the header is the official one (the enums included: `unsigned int`).
same_type! {
    ours::Fmi2Component = official::fmi2Component,
    ours::Fmi2ComponentEnvironment = official::fmi2ComponentEnvironment,
    ours::Fmi2FmuState = official::fmi2FMUstate,
    ours::Fmi2ValueReference = official::fmi2ValueReference,
    ours::Fmi2Real = official::fmi2Real,
    ours::Fmi2Integer = official::fmi2Integer,
    ours::Fmi2Boolean = official::fmi2Boolean,
    ours::Fmi2Char = official::fmi2Char,
    ours::Fmi2String = official::fmi2String,
    ours::Fmi2Byte = official::fmi2Byte,
    ours::Fmi2Status = official::fmi2Status,
    ours::Fmi2Type = official::fmi2Type,
    ours::Fmi2StatusKind = official::fmi2StatusKind,
    ours::Fmi2CallbackLogger = official::fmi2CallbackLogger,
    ours::Fmi2CallbackAllocateMemory = official::fmi2CallbackAllocateMemory,
    ours::Fmi2CallbackFreeMemory = official::fmi2CallbackFreeMemory,
    ours::Fmi2StepFinished = official::fmi2StepFinished,
}

#[cfg(test)]
mod tests {
    /// The proof is the compilation; this counts that all 34 functions are covered.
    #[test]
    fn all_34_fmi2_functions_are_checked() {
        let mut names: Vec<&str> = super::CHECKED.to_vec();
        names.push("fmi2Instantiate");
        names.sort();
        names.dedup();
        assert_eq!(names.len(), 34, "{names:?}");
    }

    /// The official constants agree with the values fsmc uses.
    #[test]
    fn status_values_match() {
        use fmi_sys::fmi2 as o;
        assert_eq!(o::fmi2Status_fmi2OK, 0);
        assert_eq!(o::fmi2Status_fmi2Error, 3);
        assert_eq!(o::fmi2Type_fmi2CoSimulation, 1);
        assert_eq!(super::ours::FMI2_TRUE, 1);
    }
}
