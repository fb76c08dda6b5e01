//! `unsafe` lives only in the FFI shells (README's code map): the FMU's `extern "C"` functions
//! (`crates/fmi-slave/src/ffi.rs`, FMI 3.0: `ffi3.rs`), the direct C API (`crates/capi/src/lib.rs` and where it
//! keeps controllers, `hosted.rs` or `embedded.rs`) and the master's calls into loaded FMUs
//! (`crates/master/src/fmi2_api.rs`, `crates/master/src/fmu.rs`; FMI 3.0: `fmi3_api.rs`, `fmu3.rs`).
//! The crates without FFI say `#![forbid(unsafe_code)]`; this test also reads every Rust file
//! under `src/` and `crates/` and fails on the word `unsafe` anywhere else, outside comments.

use std::path::{Path, PathBuf};

const FFI_SHELLS: [&str; 9] = [
    "crates/fmi-slave/src/ffi.rs",
    "crates/fmi-slave/src/ffi3.rs",
    "crates/capi/src/lib.rs",
    // Where the C API keeps its controllers: the heap (std) or a static pool (Cortex-M).
    "crates/capi/src/hosted.rs",
    "crates/capi/src/embedded.rs",
    "crates/master/src/fmi2_api.rs",
    "crates/master/src/fmu.rs",
    "crates/master/src/fmi3_api.rs",
    "crates/master/src/fmu3.rs",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Lines of `text` with the word `unsafe` in code (the part of a line before a `//`).
fn unsafe_lines(text: &str) -> Vec<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, line)| {
            let code = line.split("//").next().unwrap_or("");
            code.split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .any(|word| word == "unsafe")
        })
        .map(|(k, _)| k + 1)
        .collect()
}

#[test]
fn unsafe_only_in_the_ffi_shells() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    rust_files(&root.join("crates"), &mut files);
    let mut outside = Vec::new();
    let mut in_shells = 0;
    for file in &files {
        let relative = file
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let lines = unsafe_lines(&std::fs::read_to_string(file).unwrap());
        if FFI_SHELLS.contains(&relative.as_str()) {
            in_shells += lines.len();
        } else {
            outside.extend(lines.iter().map(|l| format!("{relative}:{l}")));
        }
    }
    assert!(
        outside.is_empty(),
        "`unsafe` outside the FFI shells {FFI_SHELLS:?}: {outside:?}"
    );
    // The scan sees the shells' unsafe code (a scan that found nothing would prove nothing).
    assert!(in_shells > 0, "no `unsafe` found in {FFI_SHELLS:?}");
}

#[test]
fn the_scan_finds_unsafe_in_code_and_not_in_comments() {
    let text = "fn a() {}\nlet x = unsafe { f() };\n// unsafe in a comment\n/// unsafe_code\n\
                #[unsafe(no_mangle)]\nlet unsafely = 1;\n";
    assert_eq!(unsafe_lines(text), vec![2, 5]);
}
