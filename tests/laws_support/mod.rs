//! Shared by the `laws_*` tests: the shipped FMUs exported once per test binary into a
//! temporary directory, and runs of them through the project's master.
#![allow(dead_code)]

use fsmc::control::Law;
use fsmc::export::{Shipped, export_shipped, find_library};
use fsmc::report::{Case, CaseSignals, Disturbance};
use std::path::PathBuf;
use std::sync::OnceLock;

/// The shipped FMUs (`fmu/*.toml`), exported once per test binary with the freshly built
/// `libfsmc.so` into a directory of its own (its name carries cargo's hash), reused by later
/// runs of it: the export writes a temporary file and renames it into place.
pub fn shipped() -> &'static Shipped {
    static SHIPPED: OnceLock<Shipped> = OnceLock::new();
    SHIPPED.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let library = find_library().expect("libfsmc.so (cargo build --release first)");
        let exe = std::env::current_exe().unwrap();
        let stem = exe.file_stem().unwrap().to_string_lossy().into_owned();
        let dir = std::env::temp_dir().join(format!("fsmc-{stem}"));
        std::fs::create_dir_all(&dir).unwrap();
        export_shipped(&library, &root.join("fmu"), &dir).expect("export the shipped FMUs")
    })
}

/// The path of one shipped FMU by modelIdentifier.
pub fn shipped_fmu(id: &str) -> PathBuf {
    let e = shipped().fmus.iter().find(|e| e.model_identifier == id);
    e.unwrap_or_else(|| panic!("{id} is not shipped"))
        .path
        .clone()
}

/// `(controller, plant)`: FSMC.fmu and Plant.fmu.
pub fn fmus() -> &'static (PathBuf, PathBuf) {
    static FMUS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    FMUS.get_or_init(|| (shipped_fmu("FSMC"), shipped_fmu("Plant")))
}

pub const COS_2T: Disturbance = fsmc::report::DISTURBANCES[1];

/// One run through the FMUs and the master.
pub fn run(law: Law, disturbance: Disturbance, step: f64, x0: Option<(f64, f64)>) -> CaseSignals {
    let (controller, plant) = fmus();
    let case = Case {
        law,
        disturbance: Some(disturbance),
        step,
        x0,
    };
    let results = fsmc::report::run_cases(controller, plant, &[case], 10.0, false).unwrap();
    results.into_iter().next().unwrap().signals
}
