//! The master's modelDescription.xml parser on arbitrary text: an error or a description,
//! never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    let _ = fsmc::master::ModelDescription::parse(text, "fuzz/modelDescription.xml");
});
