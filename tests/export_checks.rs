//! The exporter checks at export what the FMU will check at run time (and refuses a binary
//! that is not an FMU binary), and the master loads the exporter's own large FMUs in linear
//! time.

use fsmc::export::{check_library, export_fmu, find_library};
use fsmc::master::{Fmu, Options, Participant, run_jacobi};
use fsmc::models::DesignFile;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn scratch(name: &str) -> PathBuf {
    let base = option_env!("CARGO_TARGET_TMPDIR").map_or_else(std::env::temp_dir, PathBuf::from);
    let dir = base.join(format!("export-checks-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu").join(name)).unwrap()
}

/// The files below `dir` (none if it does not exist).
fn fmus_below(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for entry in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                todo.push(path);
            } else {
                found.push(path);
            }
        }
    }
    found
}

/// Exports `design` (TOML text) to `dir/out.fmu`: the error, if refused.
fn export_text(dir: &Path, design: &str) -> Result<PathBuf, String> {
    let design = DesignFile::parse(design, "design.toml").map_err(|e| e.to_string())?;
    let out = dir.join("out.fmu");
    export_fmu(&design, &find_library()?, &out)?;
    Ok(out)
}

#[test]
fn parameters_the_fmu_would_refuse_at_run_time_are_refused_at_export() {
    let dir = scratch("parameters");
    // The plant's exact step: with A[1,1] = 1e6, exp(A·1 ms) = e^1000 overflows, so every
    // fmi2DoStep of the experiment's 1 ms is refused.
    let plant = shipped("Plant.toml").replace("A = [[2.0, 0.0]", "A = [[1e6, 0.0]");
    assert_ne!(plant, shipped("Plant.toml"));
    let err = export_text(&dir, &plant).unwrap_err();
    assert!(
        err.contains("the FMU would fail at every run: fmi2DoStep") && err.contains("exact step"),
        "{err}"
    );
    assert!(!dir.join("out.fmu").exists(), "nothing written");
    // A faster plant whose step is still finite (e^0.1 per step) passes, as the FMU does.
    let fine = shipped("Plant.toml").replace("A = [[2.0, 0.0]", "A = [[100.0, 0.0]");
    assert_ne!(fine, shipped("Plant.toml"));
    export_text(&dir, &fine).unwrap();
    // REMUS with the same kind of substep.
    let remus =
        shipped("RemusSteering.toml").replace("internal_step = 1e-3", "internal_step = 1e-300");
    assert_ne!(remus, shipped("RemusSteering.toml"));
    let err = export_text(&dir, &remus).unwrap_err();
    assert!(
        err.contains("the FMU would fail at every run: fmi2DoStep"),
        "{err}"
    );
}

/// lambda = 1e300 passes the design check (every row the law uses is finite, and so is the
/// law at its set point), but the controller's outputs overflow at any state of size 1: the
/// trial step away from the set point refuses it.
#[test]
fn the_controller_with_an_absurd_lambda_is_refused_at_export() {
    let dir = scratch("lambda");
    let fsmc = shipped("FSMC.toml").replace("lambda = 2.0", "lambda = 1e300");
    assert_ne!(fsmc, shipped("FSMC.toml"));
    let err = export_text(&dir, &fsmc).unwrap_err();
    assert!(
        err.contains("the FMU would fail at every run")
            && err.contains("inputs 1 to 4 in value-reference order"),
        "{err}"
    );
    assert!(!dir.join("out.fmu").exists());
    // Every shipped design passes both trial steps.
    for name in ["FSMC", "Plant", "RemusSteering", "FSMC_Heading"] {
        export_text(&dir, &shipped(&format!("{name}.toml")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn descriptions_and_identifiers_the_fmu_cannot_carry_are_refused() {
    let dir = scratch("text");
    let control = shipped("FSMC.toml").replace(
        "description = \"Filtered",
        "description = \"Bell \\u0007 Filtered",
    );
    let err = export_text(&dir, &control).unwrap_err();
    assert!(
        err.contains("description") && err.contains("U+0007"),
        "{err}"
    );
    let long = shipped("FSMC.toml").replace(
        "model_identifier = \"FSMC\"",
        &format!("model_identifier = \"{}\"", "F".repeat(300)),
    );
    let err = export_text(&dir, &long).unwrap_err();
    assert!(
        err.contains("model_identifier") && err.contains("300 characters"),
        "{err}"
    );
}

#[test]
fn a_library_that_is_not_an_fmi2_shared_object_is_refused() {
    let err = check_library(
        Path::new("/etc/passwd"),
        &std::fs::read("/etc/passwd").unwrap(),
    )
    .unwrap_err();
    assert!(
        err.contains("/etc/passwd") && err.contains("not an object file"),
        "{err}"
    );
    let library = find_library().unwrap();
    check_library(&library, &std::fs::read(&library).unwrap()).unwrap();
    // A shared object without the FMI functions.
    let dir = scratch("library");
    let source = dir.join("f.c");
    std::fs::write(&source, "int fmi2DoStep(void) { return 0; }\n").unwrap();
    let so = dir.join("f.so");
    let built = Command::new("cc")
        .args(["-shared", "-fPIC", "-o"])
        .arg(&so)
        .arg(&source)
        .status()
        .expect("cc (gcc) is needed; tests/run.sh installs it");
    assert!(built.success());
    let err = check_library(&so, &std::fs::read(&so).unwrap()).unwrap_err();
    assert!(
        err.contains("does not export 33 of the 34") && err.contains("fmi2Instantiate"),
        "{err}"
    );
    // An executable is not a shared object.
    let exe = Path::new(env!("CARGO_BIN_EXE_fsmc"));
    let err = check_library(exe, &std::fs::read(exe).unwrap()).unwrap_err();
    assert!(err.contains("not a shared object"), "{err}");
    // And through the command line.
    let out = dir.join("x.fmu");
    let run = Command::new(exe)
        .args(["export", "--design"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu/Plant.toml"))
        .args(["--library", "/etc/passwd", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!run.status.success() && !out.exists());
    assert!(String::from_utf8_lossy(&run.stderr).contains("not an object file"));
}

/// `fsmc export --platforms` with aarch64-linux: named in an FMI 2.0 export it is refused
/// (FMI 2.0 has no folder for it); in an FMI 3.0 export its binary must be an AArch64 ELF.
#[test]
fn aarch64_linux_is_refused_by_fmi2_and_checked_by_fmi3() {
    let dir = scratch("aarch64");
    let library = find_library().unwrap();
    let tree = dir.join("binaries");
    for platform in ["linux64", "aarch64-linux"] {
        std::fs::create_dir_all(tree.join(platform)).unwrap();
        // The x86-64 library in both folders: right for linux64, wrong for aarch64-linux.
        std::fs::copy(&library, tree.join(platform).join("libfsmc.so")).unwrap();
    }
    let export = |extra: &[&str], out: &Path| {
        Command::new(env!("CARGO_BIN_EXE_fsmc"))
            .args(["export", "--design"])
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu/FSMC.toml"))
            .arg("--library-dir")
            .arg(&tree)
            .args(extra)
            .arg("-o")
            .arg(out)
            .output()
            .unwrap()
    };
    let out = dir.join("fmi2.fmu");
    let run = export(&["--platforms", "linux64,aarch64-linux"], &out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success() && !out.exists(), "{stderr}");
    assert!(
        stderr.contains("aarch64-linux: FMI 2.0 has no folder for aarch64 Linux")
            && stderr.contains("--fmi 3"),
        "{stderr}"
    );
    let out = dir.join("fmi3.fmu");
    let run = export(
        &["--fmi", "3", "--platforms", "linux64,aarch64-linux"],
        &out,
    );
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success() && !out.exists(), "{stderr}");
    assert!(
        stderr.contains("aarch64-linux/libfsmc.so is built for X86_64")
            && stderr.contains("binaries/aarch64-linux needs a 64-bit AArch64 ELF"),
        "{stderr}"
    );
    // The shipped set (both versions) takes it for its FMI 3.0 FMUs, and says so.
    let run = Command::new(env!("CARGO_BIN_EXE_fsmc"))
        .args([
            "export",
            "--platforms",
            "linux64,aarch64-linux",
            "--library-dir",
        ])
        .arg(&tree)
        .arg("--out-dir")
        .arg(dir.join("shipped"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("note: aarch64-linux goes into the FMI 3.0 FMUs only")
            && stderr.contains("is built for X86_64"),
        "{stderr}"
    );
    assert!(!run.status.success());
    // Refused before anything is written: not even the FMI 2.0 FMUs, which need no
    // aarch64 binary.
    let written = fmus_below(&dir.join("shipped"));
    assert!(
        written.is_empty(),
        "written before the refusal: {written:?}"
    );
    // linux64 alone is fine for both versions.
    for fmi in ["2", "3"] {
        let out = dir.join(format!("linux64-{fmi}.fmu"));
        let run = export(&["--fmi", fmi, "--platforms", "linux64"], &out);
        assert!(
            run.status.success() && out.is_file(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
}

/// The exporter's own plant at n = 200 (a modelDescription of about 8 MB with 40 000 entries
/// of A): exported, loaded and run for 10 steps. A parser quadratic in the size took
/// minutes to load it; the bound is generous for a shared machine.
#[test]
fn the_exporters_own_plant_at_n_200_loads_in_linear_time() {
    let dir = scratch("n200");
    let n = 200;
    let mut design = String::from("kind = \"plant\"\nmodel_identifier = \"Big\"\n[plant]\nA = [\n");
    for i in 0..n {
        let row: Vec<String> = (0..n)
            .map(|j| if i == j { "-1.0".into() } else { "0.0".into() })
            .collect();
        let _ = writeln!(design, "[{}],", row.join(", "));
    }
    let _ = writeln!(design, "]\nB = [{}]", vec!["1.0"; n].join(", "));
    design.push_str("[experiment]\nstart = 0.0\nstop = 0.01\nstep = 0.001\n");
    let fmu = export_text(&dir, &design).unwrap();
    let started = Instant::now();
    let loaded = Fmu::load(&fmu).unwrap();
    let seconds = started.elapsed().as_secs_f64();
    let xml_bytes = std::fs::metadata(loaded.directory().join("modelDescription.xml"))
        .unwrap()
        .len();
    assert!(xml_bytes > 5_000_000, "{xml_bytes} bytes");
    // A hang detector, not a benchmark: the quadratic loader took 586 s for 7.9 MB, the linear
    // one well under a second; 30 s leaves room for a loaded machine.
    assert!(
        seconds < 30.0,
        "loading {xml_bytes} bytes took {seconds:.2} s"
    );
    assert!(loaded.description().variables.len() > n * n);
    let participants = [Participant {
        name: "Big".into(),
        fmu: &loaded,
        parameters: Vec::new(),
    }];
    let run = run_jacobi(&participants, &[], Options::new(0.0, 0.01, 0.001)).unwrap();
    assert_eq!(run.len(), 11);
}

/// `fsmc export | head -0`: a reader that closes the pipe ends the CLI as it ends a C tool,
/// by SIGPIPE (status 141 in a shell), with nothing on stderr; not with a panic about a
/// broken pipe.
#[test]
fn a_closed_stdout_ends_the_cli_quietly() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let dir = scratch("pipe");
    let mut child = Command::new(env!("CARGO_BIN_EXE_fsmc"))
        .args(["export", "--out-dir"])
        .arg(&dir)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before the first line (the export takes a while to write it).
    drop(child.stdout.take());
    let run = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    const SIGPIPE: i32 = 13;
    assert_eq!(
        run.status.signal(),
        Some(SIGPIPE),
        "{:?}: {stderr}",
        run.status
    );
    assert!(stderr.is_empty(), "{stderr}");
}

/// A failing command whose stderr reader has gone still ends with its error status (1), not
/// with the panic of `eprintln!` (status 101) when the message cannot be written.
#[test]
fn a_closed_stderr_keeps_the_error_status() {
    use std::process::Stdio;
    let dir = scratch("closed-stderr");
    let design = dir.join("broken.toml");
    std::fs::write(&design, "garbage = [\n").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_fsmc"))
        .args(["export", "--design"])
        .arg(&design)
        .arg("-o")
        .arg(dir.join("broken.fmu"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(1), "{status:?}");
    assert!(!dir.join("broken.fmu").exists());
}
