//! The FMI 2.0 functions over the shipped models, emitted into this test by the same macro
//! line as crates/fmu emits them into libfsmc.so, so that the tests call them in-process.
#![allow(dead_code, unused_imports, clippy::missing_safety_doc)]

pub use fsmc_fmi_slave::ffi::{
    FMI2_FALSE, FMI2_TRUE, Fmi2Boolean, Fmi2Byte, Fmi2CallbackAllocateMemory,
    Fmi2CallbackFreeMemory, Fmi2CallbackFunctions, Fmi2CallbackLogger, Fmi2Char, Fmi2Component,
    Fmi2ComponentEnvironment, Fmi2FmuState, Fmi2Integer, Fmi2Real, Fmi2Status, Fmi2StatusKind,
    Fmi2StepFinished, Fmi2String, Fmi2Type, Fmi2ValueReference,
};

fsmc_fmi_slave::export_fmu!(fsmc::models::AnyModel, fsmc::models::create_model);
