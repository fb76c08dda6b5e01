//! Shared by the `laws_*` tests: the shipped FMUs exported once per test binary into a
//! temporary directory, and runs of them through the project's master.
#![allow(dead_code)]

use fsmc::control::Law;
use fsmc::export::{export_fmu, find_library};
use fsmc::models::DesignFile;
use fsmc::report::{Case, Disturbance, Signals};
use std::path::PathBuf;
use std::sync::OnceLock;

/// `(controller, plant)` FMU paths, exported from `fmu/*.toml` with the freshly built
/// `libfsmc.so`.
pub fn fmus() -> &'static (PathBuf, PathBuf) {
    static FMUS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    FMUS.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let library = find_library().expect("libfsmc.so (cargo build --release first)");
        // One directory per test binary (its name carries cargo's hash), reused by later runs
        // of it: the export writes a temporary file and renames it into place.
        let exe = std::env::current_exe().unwrap();
        let stem = exe.file_stem().unwrap().to_string_lossy().into_owned();
        let dir = std::env::temp_dir().join(format!("fsmc-{stem}"));
        std::fs::create_dir_all(&dir).unwrap();
        let export = |name: &str| {
            let design = DesignFile::load(&root.join(format!("fmu/{name}.toml"))).unwrap();
            export_fmu(&design, &library, &dir.join(format!("{name}.fmu")))
                .unwrap()
                .path
        };
        (export("FSMC"), export("Plant"))
    })
}

pub const COS_2T: Disturbance = fsmc::report::DISTURBANCES[1];

/// One run through the FMUs and the master.
pub fn run(law: Law, disturbance: Disturbance, step: f64, x0: Option<(f64, f64)>) -> Signals {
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
