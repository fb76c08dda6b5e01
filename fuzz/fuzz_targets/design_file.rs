//! The design-file parser (resources/design.toml) on arbitrary text, and the model built from
//! what it accepts: an error or a model, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    if let Ok(design) = fsmc::models::DesignFile::parse(text, "fuzz/design.toml") {
        let _ = fsmc::models::build_model(&design);
    }
});
