//! The binary inside every exported FMU: the FMI 2.0 functions over the shipped models (which
//! model an instance is comes from its `resources/design.toml`), and the direct C API.

fsmc_fmi_slave::export_fmu!(fsmc_models::AnyModel, fsmc_models::create_model);

pub use fsmc_capi::*;
