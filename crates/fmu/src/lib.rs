//! The binary inside every exported FMU: the FMI 2.0 and the FMI 3.0 functions over the
//! shipped models (which model an instance is comes from its `resources/design.toml`), and the
//! direct C API. One library serves both versions: the 2.0 and 3.0 FMUs carry the same binary
//! (the symbols of the two versions do not overlap: `fmi2*`, `fmi3*`).

fsmc_fmi_slave::export_fmu!(fsmc_models::AnyModel, fsmc_models::create_model);
fsmc_fmi_slave::export_fmu3!(fsmc_models::AnyModel, fsmc_models::create_model);

pub use fsmc_capi::*;
