//! The C model `lin.c` as FMUs for the master's tests (the unit tests of `crates/master` include
//! this file too): compiled with `cc`, zipped with a modelDescription.xml written here.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The C source.
pub const MODEL_C: &str = include_str!("lin.c");

/// modelDescription.xml of the C model with the input named `input` and the output `output`.
/// `variable_steps`: its canHandleVariableCommunicationStepSize.
pub fn model_xml_with(input: &str, output: &str, variable_steps: bool) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Lin" guid="{{lin-guid}}">
  <CoSimulation modelIdentifier="lin" canHandleVariableCommunicationStepSize="{variable_steps}"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="{input}" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="{output}" valueReference="1" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="a" valueReference="2" causality="parameter" variability="tunable"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="b" valueReference="3" causality="parameter" variability="tunable"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="4" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="time" valueReference="5" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="6" causality="parameter" variability="tunable"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="flag" valueReference="0" causality="output"><Boolean/></ScalarVariable>
    <ScalarVariable name="live" valueReference="7" causality="local"><Real/></ScalarVariable>
    <ScalarVariable name="log_bytes" valueReference="8" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="nan_at" valueReference="9" causality="parameter" variability="fixed"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="warn_every" valueReference="10" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="fail_terminate" valueReference="11" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="hang_at" valueReference="12" causality="parameter" variability="fixed"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="exit_at" valueReference="13" causality="parameter" variability="fixed"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="sleep_ms" valueReference="14" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="last_step" valueReference="15" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
"#
    )
}

/// [`model_xml_with`], variable steps allowed.
pub fn model_xml(input: &str, output: &str) -> String {
    model_xml_with(input, output, true)
}

/// Compiles the C model into `dir/<name>.so`. Panics when `cc` is missing: the test command
/// installs it (tests/setup/needs.sh), so a missing compiler is a broken machine.
pub fn compile(dir: &Path, name: &str, defines: &[&str]) -> PathBuf {
    let source = dir.join(format!("{name}.c"));
    std::fs::write(&source, MODEL_C).unwrap();
    let library = dir.join(format!("{name}.so"));
    let output = Command::new("cc")
        .args(["-shared", "-fPIC", "-O2", "-ffp-contract=off", "-o"])
        .arg(&library)
        .arg(&source)
        .args(defines)
        .arg("-lm")
        .output()
        .expect("cc (gcc) is needed for the master's tests; tests/run.sh installs it");
    assert!(
        output.status.success(),
        "cc failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    library
}

/// Zips an FMU with this description and, if given, the library as binaries/linux64/lin.so.
pub fn make_fmu(dir: &Path, file: &str, xml: &str, library: Option<&Path>) -> PathBuf {
    let path = dir.join(file);
    let mut writer = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    writer.start_file("modelDescription.xml", options).unwrap();
    writer.write_all(xml.as_bytes()).unwrap();
    writer.add_directory("resources/", options).unwrap();
    if let Some(library) = library {
        writer
            .start_file("binaries/linux64/lin.so", options)
            .unwrap();
        writer.write_all(&std::fs::read(library).unwrap()).unwrap();
    }
    writer.finish().unwrap();
    path
}
