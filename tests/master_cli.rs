//! The `fsmc` command line against hostile inputs: outputs that would overwrite inputs, runs
//! that fail half-way, signals, NaN, warnings, zip bombs, references that compare nothing,
//! and exports that would give FMUs that cannot run. The misbehaving FMUs are the C model
//! `tests/master_fmu/lin.c`, compiled here.

mod master_fmu;

use master_fmu::{compile, make_fmu, model_xml, model_xml_with};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const FSMC: &str = env!("CARGO_BIN_EXE_fsmc");

/// A fresh directory for one test, with its own TMPDIR (for the extraction directories).
struct Scratch {
    dir: PathBuf,
}

impl Scratch {
    fn new(name: &str) -> Scratch {
        let base =
            option_env!("CARGO_TARGET_TMPDIR").map_or_else(std::env::temp_dir, PathBuf::from);
        let dir = base.join(format!("master-cli-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("tmp")).unwrap();
        Scratch { dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// The FMU of the C model with this description.
    fn fmu(&self, file: &str, xml: &str) -> PathBuf {
        let library = compile(&self.dir, &format!("{file}-lib"), &[]);
        make_fmu(&self.dir, file, xml, Some(&library))
    }

    /// `fsmc <args>` in this directory with TMPDIR inside it.
    fn command(&self, args: &[&str]) -> Command {
        let mut command = Command::new(FSMC);
        command
            .args(args)
            .current_dir(&self.dir)
            .env("TMPDIR", self.dir.join("tmp"))
            .stdin(Stdio::null());
        command
    }

    fn run(&self, args: &[&str]) -> Output {
        self.command(args).output().unwrap()
    }

    /// The extraction directories left in TMPDIR.
    fn extraction_dirs(&self) -> Vec<PathBuf> {
        std::fs::read_dir(self.dir.join("tmp"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                p.file_name()
                    .unwrap()
                    .to_string_lossy()
                    .starts_with("fsmc-fmu-")
            })
            .collect()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn text(output: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        output.status.code(),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

// ---- no command overwrites its own inputs, or one output another ----

#[test]
fn cosim_never_overwrites_its_reference_or_one_output_with_another() {
    let scratch = Scratch::new("overwrite");
    let fmu = scratch.fmu("lin.fmu", &model_xml("u", "y"));
    let reference = scratch.path("reference.csv");
    let good = scratch.run(&["cosim", s(&fmu), "--no-plot", "-o", s(&reference)]);
    assert!(good.status.success(), "{}", text(&good));
    let before = std::fs::read(&reference).unwrap();
    // --out X --reference X, also through a symlink and a hard link.
    let symlink = scratch.path("link.csv");
    std::os::unix::fs::symlink(&reference, &symlink).unwrap();
    let hardlink = scratch.path("hard.csv");
    std::fs::hard_link(&reference, &hardlink).unwrap();
    for out in [&reference, &symlink, &hardlink] {
        let run = scratch.run(&["cosim", s(&fmu), "-o", s(out), "--reference", s(&reference)]);
        assert!(!run.status.success(), "{}", text(&run));
        assert!(
            stderr(&run).contains("is the same file as --reference"),
            "{}",
            text(&run)
        );
        assert_eq!(std::fs::read(&reference).unwrap(), before);
    }
    // --out result.svg: the figure would replace the CSV.
    let run = scratch.run(&["cosim", s(&fmu), "-o", s(&scratch.path("result.svg"))]);
    assert!(
        !run.status.success()
            && stderr(&run).contains("the figure")
            && stderr(&run).contains("--out"),
        "{}",
        text(&run)
    );
    assert!(!scratch.path("result.svg").exists());
    // An FMU given as the output.
    let run = scratch.run(&["cosim", s(&fmu), "--no-plot", "-o", s(&fmu)]);
    assert!(
        !run.status.success() && stderr(&run).contains("the FMU"),
        "{}",
        text(&run)
    );
    assert!(
        std::fs::metadata(&fmu).unwrap().len() > 1000,
        "the FMU is intact"
    );
}

#[test]
fn export_never_replaces_its_design_or_library() {
    let scratch = Scratch::new("export-inputs");
    let design = scratch.path("design.toml");
    std::fs::copy(common_root().join("fmu/Plant.toml"), &design).unwrap();
    let before = std::fs::read(&design).unwrap();
    let run = scratch.run(&["export", "--design", s(&design), "-o", s(&design)]);
    assert!(
        !run.status.success()
            && stderr(&run).contains("--output")
            && stderr(&run).contains("--design"),
        "{}",
        text(&run)
    );
    assert_eq!(std::fs::read(&design).unwrap(), before);
    let library = scratch.path("libfsmc.so");
    std::fs::copy(library_path(), &library).unwrap();
    let run = scratch.run(&[
        "export",
        "--design",
        s(&design),
        "--library",
        s(&library),
        "-o",
        s(&library),
    ]);
    assert!(
        !run.status.success() && stderr(&run).contains("--library"),
        "{}",
        text(&run)
    );
    assert_eq!(
        std::fs::read(&library).unwrap(),
        std::fs::read(library_path()).unwrap()
    );
}

fn common_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The FMU binary beside the executable under test.
fn library_path() -> PathBuf {
    Path::new(FSMC).parent().unwrap().join("libfsmc.so")
}

// ---- a failed run keeps what it computed ----

#[test]
fn a_run_that_fails_half_way_writes_a_partial_csv_and_fails() {
    let scratch = Scratch::new("partial");
    let fmu = scratch.fmu("lin.fmu", &model_xml("u", "y"));
    let out = scratch.path("result.csv");
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--param",
        "lin.fail_at=0.35",
        "--param",
        "lin.x0=2",
        "-o",
        s(&out),
    ]);
    assert_eq!(run.status.code(), Some(1), "{}", text(&run));
    let message = stderr(&run);
    assert!(
        message.contains("failing as asked")
            && message.contains("result.partial.csv")
            && message.contains("result.csv was not written"),
        "{message}"
    );
    assert!(!out.exists());
    let partial = fsmc::regression::read_csv(&scratch.path("result.partial.csv")).unwrap();
    assert_eq!(partial.time(), [0.0, 0.1, 0.2, 0.30000000000000004, 0.4]);
    assert_eq!(partial.column("lin.y").unwrap(), [2.0; 5]);
    assert!(scratch.path("result.partial.svg").is_file());
    // A failure at fmi2Terminate, after every point was computed.
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--param",
        "lin.fail_terminate=1",
        "-o",
        s(&out),
        "--no-plot",
    ]);
    assert_eq!(run.status.code(), Some(1), "{}", text(&run));
    assert!(
        stderr(&run).contains("fmi2Terminate returned fmi2Error")
            && stderr(&run).contains("every communication point was computed"),
        "{}",
        text(&run)
    );
    let partial = fsmc::regression::read_csv(&scratch.path("result.partial.csv")).unwrap();
    assert_eq!(partial.len(), 11);
    // A complete run removes the stale partial result beside it.
    let run = scratch.run(&["cosim", s(&fmu), "-o", s(&out), "--no-plot"]);
    assert!(run.status.success(), "{}", text(&run));
    assert!(out.is_file() && !scratch.path("result.partial.csv").exists());
}

// ---- extraction directories: signals and stale ones ----

/// Waits until `scratch` has an extraction directory (the FMU is loaded).
fn wait_for_extraction(scratch: &Scratch) {
    let started = Instant::now();
    while scratch.extraction_dirs().is_empty() {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "no extraction directory appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn kill(pid: u32, signal: &str) {
    let status = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

#[test]
fn sigterm_stops_the_run_cleans_up_and_keeps_the_rows() {
    let scratch = Scratch::new("sigterm");
    let fmu = scratch.fmu("lin.fmu", &model_xml("u", "y"));
    let out = scratch.path("result.csv");
    // 10 ms per step, 1000 steps: 10 s unless stopped.
    let child = scratch
        .command(&[
            "cosim",
            s(&fmu),
            "--param",
            "lin.sleep_ms=10",
            "--stop",
            "10",
            "--step",
            "0.01",
            "-o",
            s(&out),
            "--no-plot",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_extraction(&scratch);
    std::thread::sleep(Duration::from_millis(300));
    let sent = Instant::now();
    kill(child.id(), "-TERM");
    let output = child.wait_with_output().unwrap();
    assert!(
        sent.elapsed() < Duration::from_secs(3),
        "{:?}",
        sent.elapsed()
    );
    // 128 + SIGTERM (15), the reason, and the rows so far.
    assert_eq!(output.status.code(), Some(143), "{}", text(&output));
    assert!(
        stderr(&output).contains("interrupted by a signal"),
        "{}",
        text(&output)
    );
    assert_eq!(scratch.extraction_dirs(), Vec::<PathBuf>::new());
    let partial = fsmc::regression::read_csv(&scratch.path("result.partial.csv")).unwrap();
    assert!(
        partial.len() > 5 && partial.len() < 1000,
        "{} rows",
        partial.len()
    );
}

#[test]
fn an_fmu_that_hangs_is_ended_after_the_grace_and_cleaned_up() {
    let scratch = Scratch::new("hang");
    let fmu = scratch.fmu("lin.fmu", &model_xml("u", "y"));
    let child = scratch
        .command(&[
            "cosim",
            s(&fmu),
            "--param",
            "lin.hang_at=0.2",
            "--no-plot",
            "-o",
            s(&scratch.path("r.csv")),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_extraction(&scratch);
    std::thread::sleep(Duration::from_millis(300));
    let sent = Instant::now();
    kill(child.id(), "-INT");
    let output = child.wait_with_output().unwrap();
    // The grace is 3 s; the FMU never returns, so the handler ends the process.
    assert!(
        sent.elapsed() < Duration::from_secs(10),
        "{:?}",
        sent.elapsed()
    );
    assert_eq!(output.status.code(), Some(130), "{}", text(&output));
    assert!(
        stderr(&output).contains("did not return"),
        "{}",
        text(&output)
    );
    assert_eq!(scratch.extraction_dirs(), Vec::<PathBuf>::new());
}

#[test]
fn directories_left_by_sigkill_or_exit_are_removed_at_the_next_start() {
    let scratch = Scratch::new("stale");
    let fmu = scratch.fmu("lin.fmu", &model_xml("u", "y"));
    let mut child = scratch
        .command(&["cosim", s(&fmu), "--param", "lin.hang_at=0.2", "--no-plot"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_extraction(&scratch);
    kill(child.id(), "-KILL");
    child.wait().unwrap();
    let left = scratch.extraction_dirs();
    assert_eq!(
        left.len(),
        1,
        "SIGKILL cannot be caught: the directory stays"
    );
    // An FMU that calls exit() ends the master where nothing can clean up either; that run
    // removed the directory of the killed one when it started.
    let run = scratch.run(&["cosim", s(&fmu), "--param", "lin.exit_at=0.2", "--no-plot"]);
    assert_eq!(run.status.code(), Some(3), "{}", text(&run));
    let after_exit = scratch.extraction_dirs();
    assert_eq!(after_exit.len(), 1);
    assert_ne!(after_exit, left);
    // The next run removes it (its process is gone) and its own at the end.
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--no-plot",
        "-o",
        s(&scratch.path("ok.csv")),
    ]);
    assert!(run.status.success(), "{}", text(&run));
    assert_eq!(scratch.extraction_dirs(), Vec::<PathBuf>::new());
}

// ---- NaN, fmi2Warning, logs ----

#[test]
fn nan_is_an_error_naming_fmu_variable_and_time_unless_let_through() {
    let scratch = Scratch::new("nan");
    let fmu = scratch.fmu("lin.fmu", &model_xml("u", "y"));
    let args = [
        "cosim",
        s(&fmu),
        "--param",
        "lin.nan_at=0.5",
        "--no-plot",
        "-o",
        "r.csv",
    ];
    let run = scratch.run(&args);
    assert_eq!(run.status.code(), Some(1), "{}", text(&run));
    assert!(
        stderr(&run).contains("lin.fmu: instance \"lin\": output \"y\" is NaN at t = 0.5"),
        "{}",
        text(&run)
    );
    let mut warn = args.to_vec();
    warn.extend(["--non-finite", "warn"]);
    let run = scratch.run(&warn);
    assert!(run.status.success(), "{}", text(&run));
    assert_eq!(
        stderr(&run).matches("is NaN").count(),
        1,
        "reported once: {}",
        text(&run)
    );
    let result = fsmc::regression::read_csv(&scratch.path("r.csv")).unwrap();
    assert!(
        result.column("lin.y").unwrap()[5..]
            .iter()
            .all(|v| v.is_nan())
    );
}

#[test]
fn fmi2_warning_is_printed_with_the_fmus_message() {
    let scratch = Scratch::new("warning");
    let fmu = scratch.fmu("lin.fmu", &model_xml("u", "y"));
    let run = scratch.run(&["cosim", s(&fmu), "--no-plot", "-o", "r.csv"]);
    assert!(run.status.success(), "{}", text(&run));
    let message = stderr(&run);
    assert!(
        message.contains("first step: 100% fine")
            && message.contains("fmi2DoStep returned fmi2Warning at t=0"),
        "{message}"
    );
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--no-plot",
        "-o",
        "r.csv",
        "--warnings-are-errors",
    ]);
    assert_eq!(run.status.code(), Some(1), "{}", text(&run));
    // Nothing printed at --log-level error but the error itself.
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--no-plot",
        "-o",
        "r.csv",
        "--log-level",
        "error",
    ]);
    assert!(
        run.status.success() && !stderr(&run).contains("fine"),
        "{}",
        text(&run)
    );
}

#[test]
fn fmu_logs_stream_to_a_file_by_level() {
    let scratch = Scratch::new("logfile");
    let fmu = scratch.fmu("lin.fmu", &model_xml("u", "y"));
    let log = scratch.path("fmu.log");
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--param",
        "lin.log_bytes=1024",
        "--stop",
        "20",
        "--step",
        "0.01",
        "--no-plot",
        "-o",
        "r.csv",
        "--log-level",
        "info",
        "--log-file",
        s(&log),
    ]);
    assert!(run.status.success(), "{}", text(&run));
    let written = std::fs::read_to_string(&log).unwrap();
    // 2000 steps of 1 KiB, the first warning and its report, "terminated".
    assert_eq!(
        written
            .lines()
            .filter(|l| l.contains(&"m".repeat(1024)))
            .count(),
        2000
    );
    assert!(written.contains("first step") && written.contains("terminated"));
    assert!(!stderr(&run).contains("mmmm"), "{}", text(&run));
}

// ---- the time grid from the command line ----

#[test]
fn the_run_ends_at_the_stop_time_and_starts_at_the_default_experiments_start() {
    let scratch = Scratch::new("grid");
    let xml = model_xml("u", "y").replace("startTime=\"0\"", "startTime=\"0.5\"");
    let fmu = scratch.fmu("lin.fmu", &xml);
    // DefaultExperiment: 0.5 to 1 by 0.1.
    let run = scratch.run(&["cosim", s(&fmu), "--no-plot", "-o", "r.csv"]);
    assert!(run.status.success(), "{}", text(&run));
    let result = fsmc::regression::read_csv(&scratch.path("r.csv")).unwrap();
    assert_eq!(result.time().first(), Some(&0.5));
    assert_eq!(result.time().last(), Some(&1.0));
    assert_eq!(result.len(), 6);
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--start",
        "0",
        "--stop",
        "1",
        "--step",
        "0.4",
        "--no-plot",
        "-o",
        "r.csv",
    ]);
    assert!(run.status.success(), "{}", text(&run));
    let result = fsmc::regression::read_csv(&scratch.path("r.csv")).unwrap();
    assert_eq!(result.time(), [0.0, 0.4, 0.8, 1.0]);
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--start",
        "0",
        "--stop",
        "0.001",
        "--step",
        "0.01",
        "--no-plot",
        "-o",
        "r.csv",
    ]);
    assert!(run.status.success(), "{}", text(&run));
    let result = fsmc::regression::read_csv(&scratch.path("r.csv")).unwrap();
    assert_eq!(result.time(), [0.0, 0.001]);
    let fixed = scratch.fmu("fixed.fmu", &model_xml_with("u", "y", false));
    let run = scratch.run(&[
        "cosim",
        s(&fixed),
        "--start",
        "0",
        "--stop",
        "1",
        "--step",
        "0.4",
        "--no-plot",
    ]);
    assert!(
        !run.status.success() && stderr(&run).contains("not a multiple of the step"),
        "{}",
        text(&run)
    );
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--start",
        "1e12",
        "--stop",
        "1.000000000001e12",
        "--step",
        "1e-6",
        "--no-plot",
    ]);
    assert!(
        !run.status.success() && stderr(&run).contains("below the resolution"),
        "{}",
        text(&run)
    );
}

// ---- references, tolerances, --param, names ----

#[test]
fn a_reference_without_rows_and_infinite_tolerances_are_refused() {
    let scratch = Scratch::new("reference");
    let fmu = scratch.fmu("lin.fmu", &model_xml("u", "y"));
    let header_only = scratch.path("header.csv");
    std::fs::write(&header_only, "\"time\",\"lin.y\"\n").unwrap();
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--no-plot",
        "-o",
        "r.csv",
        "--reference",
        s(&header_only),
    ]);
    assert!(
        !run.status.success() && stderr(&run).contains("no rows"),
        "{}",
        text(&run)
    );
    for (flag, value) in [("--rtol", "inf"), ("--atol", "-1"), ("--rtol", "nan")] {
        let run = scratch.run(&[
            "cosim",
            s(&fmu),
            "--no-plot",
            "-o",
            "r.csv",
            "--reference",
            s(&header_only),
            flag,
            value,
        ]);
        assert!(
            !run.status.success() && stderr(&run).contains("must be finite and not negative"),
            "{flag} {value}: {}",
            text(&run)
        );
        assert!(!scratch.path("r.csv").exists(), "refused before the run");
    }
}

#[test]
fn a_parameter_for_a_connected_input_is_an_error() {
    let scratch = Scratch::new("param");
    let a = scratch.fmu("a.fmu", &model_xml("u", "y"));
    let b = scratch.fmu("b.fmu", &model_xml("y", "u"));
    let run = scratch.run(&["cosim", s(&a), s(&b), "--param", "lin_2.y=5", "--no-plot"]);
    assert!(
        !run.status.success()
            && stderr(&run).contains("variable \"y\": is a connected input (fed by lin.y)"),
        "{}",
        text(&run)
    );
}

#[test]
fn variable_names_that_break_csv_round_trip() {
    let scratch = Scratch::new("names");
    // A line break (&#10;), quotes and a comma in the output's name.
    let xml = model_xml("u", "y&#10;&quot;q&quot;,z");
    let fmu = scratch.fmu("lin.fmu", &xml);
    let out = scratch.path("r.csv");
    let run = scratch.run(&["cosim", s(&fmu), "--no-plot", "-o", s(&out)]);
    assert!(run.status.success(), "{}", text(&run));
    let result = fsmc::regression::read_csv(&out).unwrap();
    assert_eq!(result.names()[0], "lin.y\n\"q\",z");
    assert_eq!(result.len(), 11);
    // And it is a reference that matches its own run.
    let run = scratch.run(&[
        "cosim",
        s(&fmu),
        "--no-plot",
        "-o",
        "again.csv",
        "--reference",
        s(&out),
    ]);
    assert!(
        run.status.success() && String::from_utf8_lossy(&run.stdout).contains("matches"),
        "{}",
        text(&run)
    );
}

// ---- zip bombs through the command line ----

#[test]
fn cosim_refuses_an_fmu_that_unpacks_beyond_the_limit() {
    let scratch = Scratch::new("bomb");
    let library = compile(&scratch.dir, "lin", &[]);
    let path = scratch.path("bomb.fmu");
    {
        use std::io::Write;
        let mut writer = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        writer.start_file("modelDescription.xml", options).unwrap();
        writer.write_all(model_xml("u", "y").as_bytes()).unwrap();
        writer
            .start_file("binaries/linux64/lin.so", options)
            .unwrap();
        writer.write_all(&std::fs::read(&library).unwrap()).unwrap();
        writer.start_file("resources/zeros", options).unwrap();
        let zeros = vec![0u8; 1 << 20];
        for _ in 0..40 {
            writer.write_all(&zeros).unwrap();
        }
        writer.finish().unwrap();
    }
    let run = scratch.run(&["cosim", s(&path), "--no-plot", "--max-entry-mib", "16"]);
    assert!(
        !run.status.success()
            && stderr(&run).contains("\"resources/zeros\"")
            && stderr(&run).contains("40.0 MiB"),
        "{}",
        text(&run)
    );
    assert_eq!(scratch.extraction_dirs(), Vec::<PathBuf>::new());
    let run = scratch.run(&["cosim", s(&path), "--no-plot", "--max-unpacked-mib", "20"]);
    assert!(
        !run.status.success() && stderr(&run).contains("20.0 MiB it may take in all"),
        "{}",
        text(&run)
    );
    let run = scratch.run(&["cosim", s(&path), "--no-plot", "-o", "r.csv"]);
    assert!(
        run.status.success(),
        "within the default limits: {}",
        text(&run)
    );
}

// ---- report --no-auv ----

#[test]
fn report_without_auv_writes_only_under_its_out_dir() {
    let scratch = Scratch::new("report");
    std::fs::create_dir(scratch.path("fmu")).unwrap();
    for name in ["FSMC", "Plant", "FSMC_Heading", "RemusSteering"] {
        std::fs::copy(
            common_root().join(format!("fmu/{name}.toml")),
            scratch.path(&format!("fmu/{name}.toml")),
        )
        .unwrap();
    }
    let before: Vec<_> = std::fs::read_dir(&scratch.dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    let run = scratch.run(&[
        "report",
        "--no-auv",
        "--out-dir",
        "out",
        "--grid",
        "0",
        "--steps",
        "0.01",
        "--laws",
        "fsmc",
        "--stop",
        "0.5",
        "--library",
        s(&library_path()),
    ]);
    assert!(run.status.success(), "{}", text(&run));
    let mut after: Vec<_> = std::fs::read_dir(&scratch.dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    after.retain(|n| !before.contains(n));
    assert_eq!(after, ["out"], "only --out-dir is new");
    let mut exported: Vec<_> = std::fs::read_dir(scratch.path("out/fmu"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    exported.sort();
    assert_eq!(exported, ["FSMC.fmu", "Plant.fmu"], "no AUV FMUs");
    assert!(scratch.path("out/report.md").is_file());
}

// ---- nowhere to write the log ----

/// An FMU that logs while stderr's reader has gone: the run still ends normally and writes
/// its CSV. (`eprintln!` in the master's logger callback would panic inside the FMU's call,
/// which aborts the process.)
#[test]
fn fmu_log_messages_to_a_closed_stderr_do_not_end_the_run() {
    let scratch = Scratch::new("closed-stderr");
    let fmu = scratch.fmu("lin.fmu", &model_xml("u", "y"));
    let out = scratch.path("result.csv");
    let mut child = scratch
        .command(&[
            "cosim",
            s(&fmu),
            "--log-level",
            "info",
            "--stop",
            "0.01",
            "--step",
            "0.001",
            "-o",
            s(&out),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "{status:?}");
    let csv = std::fs::read_to_string(&out).unwrap();
    assert_eq!(csv.lines().count(), 12, "{csv}");
}
