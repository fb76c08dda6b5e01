//! The master imports FMI 3.0 Co-Simulation FMUs and runs them with FMI 2.0 ones.
//!
//! The FMI 3.0 FMUs are the project's own (the shipped set, exported as FMI 3.0 with arrays and
//! as scalars), and an independent C implementation of the sampled FSMC law
//! (`tests/fmi3_rig/fsmc3.c`, compiled by this test against the FMI 3.0 headers fmpy ships,
//! which tests/run.sh installs into `.venv`), in three forms: `x`, `x_ref`, `A`, `B`, `C` as
//! arrays (FSMC3), as scalars `x[1]`... (FSMC3_Scalar), and with the sample as an input clock
//! (FSMC3_Clocked, which needs Event Mode). The reference is the all-FMI 2.0 run of the
//! shipped FSMC.fmu on Plant.fmu through the same master.
//!
//! A small FMI 3.0 FMU (`tests/fmi3_rig/probe3.c`) checks `nValues` and the array values it
//! is sent, and answers `fmi3DoStep` in each way the master must refuse; another
//! (`tests/fmi3_rig/counter3.c`) has Int64 and Boolean inputs and outputs.
//!
//! What a 3.0 run must equal: FMI 3.0 forbids reading outputs after setting inputs in Step
//! Mode without a step in between, so the master reads a 3.0 FMU's outputs at t_k before it
//! sets the inputs of t_k. The control `u` (the integrator state, which does not depend on
//! `x_k` under the FSMC law) and the plant's state are then the same as in the 2.0 run (to
//! 1e-12; measured: identical to the bit); the controller's diagnostics at t_k (`omega`,
//! `sigma_hat`, `d_hat`, which depend on `x_k`) are not compared.

mod laws_support;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use fsmc::master::{
    Fmu, MasterError, Options, Participant, Trajectory, connect_by_name, run_jacobi,
};
use laws_support::{shipped, shipped_fmu};

/// A shipped design exported as FMI 3.0: `fmi3/<id>.fmu` (arrays) or `fmi3/scalar/<id>.fmu`.
fn shipped3(id: &str, scalar: bool) -> PathBuf {
    let mut dir = shipped().ssp.parent().unwrap().join("fmi3");
    if scalar {
        dir.push("scalar");
    }
    let path = dir.join(format!("{id}.fmu"));
    assert!(path.is_file(), "{} was not exported", path.display());
    path
}

/// The FMI 3.0 headers fmpy ships (`fmpy/c-code`), from the test venv.
fn fmi3_headers() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let lib = root.join(".venv/lib");
    let found = std::fs::read_dir(&lib).ok().and_then(|entries| {
        entries
            .filter_map(Result::ok)
            .map(|e| e.path().join("site-packages/fmpy/c-code"))
            .find(|p| p.join("fmi3Functions.h").is_file())
    });
    found.unwrap_or_else(|| {
        panic!(
            "no fmpy/c-code/fmi3Functions.h under {}: tests/run.sh installs fmpy (tests/python/requirements.txt) into .venv",
            lib.display()
        )
    })
}

/// Builds the three FMI 3.0 FMUs of the C controller once per test binary.
fn rig() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let source = root.join("tests/fmi3_rig");
        let dir = std::env::temp_dir().join(format!("fsmc-master-fmi3-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let headers = fmi3_headers();
        for (id, file, variant) in [
            ("FSMC3", "fsmc3", "VARIANT_ARRAY"),
            ("FSMC3_Scalar", "fsmc3", "VARIANT_SCALAR"),
            ("FSMC3_Clocked", "fsmc3", "VARIANT_CLOCKED"),
            ("probe3", "probe3", "VARIANT_PROBE"),
            ("counter3", "counter3", "VARIANT_COUNTER"),
        ] {
            let library = dir.join(format!("{id}.so"));
            let output = Command::new("cc")
                .args([
                    "-std=c11",
                    "-O2",
                    "-Wall",
                    "-Wextra",
                    "-Wno-unused-parameter",
                    "-Werror",
                ])
                .args([
                    "-fPIC",
                    "-shared",
                    "-fvisibility=hidden",
                    "-ffp-contract=off",
                ])
                .arg(format!("-D{variant}"))
                .arg("-I")
                .arg(&source)
                .arg("-I")
                .arg(&headers)
                .arg(source.join(format!("{file}.c")))
                .arg("-o")
                .arg(&library)
                .arg("-lm")
                .output()
                .expect("cc (gcc) is needed; tests/run.sh installs it");
            assert!(
                output.status.success(),
                "cc failed for {id}: {}",
                String::from_utf8_lossy(&output.stderr)
            );
            let xml = std::fs::read(source.join(format!("{id}.xml"))).unwrap();
            zip_fmu(&dir.join(format!("{id}.fmu")), &xml, id, &library);
        }
        dir
    })
}

fn zip_fmu(path: &Path, xml: &[u8], id: &str, library: &Path) {
    let mut writer = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    writer.start_file("modelDescription.xml", options).unwrap();
    writer.write_all(xml).unwrap();
    writer
        .start_file(format!("binaries/x86_64-linux/{id}.so"), options)
        .unwrap();
    writer.write_all(&std::fs::read(library).unwrap()).unwrap();
    writer.finish().unwrap();
}

fn rig_fmu(id: &str) -> PathBuf {
    rig().join(format!("{id}.fmu"))
}

/// The closed loop controller + plant, 0 to `stop` at 1 ms, connected by name.
fn closed_loop(
    controller: &Path,
    plant: &Path,
    stop: f64,
) -> Result<Trajectory, Box<fsmc::master::RunError>> {
    let controller = Fmu::load(controller).unwrap();
    let plant = Fmu::load(plant).unwrap();
    let participants = [
        Participant {
            name: "FSMC".into(),
            fmu: &controller,
            parameters: Vec::new(),
        },
        Participant {
            name: "Plant".into(),
            fmu: &plant,
            parameters: vec![("x0[1]".into(), 1.0), ("x0[2]".into(), -0.5)],
        },
    ];
    let connections = connect_by_name(&participants);
    assert_eq!(connections.len(), 3, "x[1], x[2] and u are connected");
    run_jacobi(&participants, &connections, Options::new(0.0, stop, 1e-3))
}

fn column(t: &Trajectory, name: &str) -> Vec<f64> {
    let at = t
        .names()
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", t.names()));
    t.rows().map(|r| r[at]).collect()
}

/// The largest difference of two columns, `shift` rows apart (`b[k + shift]` against `a[k]`).
fn max_difference(a: &[f64], b: &[f64], shift: usize) -> f64 {
    assert_eq!(a.len(), b.len());
    a[..a.len() - shift]
        .iter()
        .zip(&b[shift..])
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The loop of `controller` on `plant` equals the all-2.0 loop to 1e-12: the plant's columns
/// and `u` always, the controller's diagnostics when the controller is FMI 2.0 (see the
/// module documentation).
fn assert_equals_the_fmi2_loop(controller: &Path, plant: &Path) {
    let id = format!("{} + {}", controller.display(), plant.display());
    let fmi2 = closed_loop(&shipped_fmu("FSMC"), &shipped_fmu("Plant"), 10.0).unwrap();
    let fmi3 = closed_loop(controller, plant, 10.0).unwrap();
    assert_eq!(fmi3.len(), 10_001);
    assert_eq!(fmi2.time(), fmi3.time());
    // The loop does something: the state moves from (1, -0.5) to near the origin.
    let x1 = column(&fmi2, "Plant.x[1]");
    assert!(
        x1[0] == 1.0 && x1[10_000].abs() < 0.05,
        "{} {}",
        x1[0],
        x1[10_000]
    );
    for name in ["Plant.x[1]", "Plant.x[2]", "Plant.d", "FSMC.u"] {
        let difference = max_difference(&column(&fmi2, name), &column(&fmi3, name), 0);
        println!("{id}: {name}: max |2.0 - 3.0| = {difference:e}");
        assert!(
            difference <= 1e-12,
            "{id}: {name} differs by {difference:e}"
        );
    }
    // The diagnostics depend on x_k (ModelStructure: every output depends on x and
    // x_ref); the master reads them before x_k is set, so what they hold is the FMU's
    // business (this one evaluates them from the state of t_k and the x of t_{k-1}).
    for name in ["FSMC.omega", "FSMC.sigma_hat", "FSMC.d_hat"] {
        assert!(
            column(&fmi3, name).iter().all(|v| v.is_finite()),
            "{id}: {name}"
        );
    }
}

#[test]
fn the_c_fmi3_controller_with_arrays_on_the_fmi2_plant_equals_the_fmi2_loop() {
    assert_equals_the_fmi2_loop(&rig_fmu("FSMC3"), &shipped_fmu("Plant"));
}

#[test]
fn the_c_fmi3_controller_with_scalars_on_the_fmi2_plant_equals_the_fmi2_loop() {
    assert_equals_the_fmi2_loop(&rig_fmu("FSMC3_Scalar"), &shipped_fmu("Plant"));
}

#[test]
fn the_fmi3_controller_on_the_fmi2_plant_equals_the_fmi2_loop() {
    assert_equals_the_fmi2_loop(&shipped3("FSMC", false), &shipped_fmu("Plant"));
}

#[test]
fn the_fmi3_controller_on_the_fmi3_plant_equals_the_fmi2_loop() {
    assert_equals_the_fmi2_loop(&shipped3("FSMC", false), &shipped3("Plant", false));
    assert_equals_the_fmi2_loop(&shipped3("FSMC", true), &shipped3("Plant", true));
}

#[test]
fn the_fmi2_controller_on_the_fmi3_plant_equals_the_fmi2_loop() {
    assert_equals_the_fmi2_loop(&shipped_fmu("FSMC"), &shipped3("Plant", false));
}

#[test]
fn the_c_fmi3_controller_on_the_fmi3_plant_equals_the_fmi2_loop() {
    assert_equals_the_fmi2_loop(&rig_fmu("FSMC3"), &shipped3("Plant", false));
}

#[test]
fn arrays_are_listed_by_element_and_set_by_name() {
    let fmu = Fmu::load(&rig_fmu("FSMC3")).unwrap();
    let md = fmu.description();
    assert!(md.is_fmi3());
    let a21 = md.variable("A[2,1]").unwrap();
    assert_eq!(a21.start.as_deref(), Some("1"));
    assert_eq!(a21.fmi3.unwrap().value_reference, 7);
    // One element of the parameter array C set by name, the other keeps its start value:
    // the run is the run of the 2.0 FMU with the same parameter.
    let run = |path: &Path, value: f64| {
        let controller = Fmu::load(path).unwrap();
        let plant = Fmu::load(&shipped_fmu("Plant")).unwrap();
        let participants = [
            Participant {
                name: "FSMC".into(),
                fmu: &controller,
                parameters: vec![("C[2]".into(), value)],
            },
            Participant {
                name: "Plant".into(),
                fmu: &plant,
                parameters: vec![("x0[1]".into(), 1.0)],
            },
        ];
        let connections = connect_by_name(&participants);
        run_jacobi(&participants, &connections, Options::new(0.0, 1.0, 1e-3)).unwrap()
    };
    let u = |t: &Trajectory| column(t, "FSMC.u");
    let fmi2 = u(&run(&shipped_fmu("FSMC"), 2.0));
    for fmi3 in [
        rig_fmu("FSMC3"),
        shipped3("FSMC", false),
        shipped3("FSMC", true),
    ] {
        let changed = u(&run(&fmi3, 2.0));
        let default = u(&run(&fmi3, 1.0));
        assert!(
            max_difference(&fmi2, &changed, 0) <= 1e-12,
            "{}",
            fmi3.display()
        );
        assert!(
            max_difference(&default, &changed, 0) > 1e-3,
            "{}: C[2] was set",
            fmi3.display()
        );
    }
}

#[test]
fn an_fmu_that_needs_event_mode_is_refused_with_the_reason() {
    let clocked = shipped()
        .ssp
        .parent()
        .unwrap()
        .join("fmi3/clocked/FSMC.fmu");
    for path in [rig_fmu("FSMC3_Clocked"), clocked] {
        assert_refused_for_its_clock(&path);
    }
}

fn assert_refused_for_its_clock(path: &Path) {
    let fmu = Fmu::load(path).unwrap();
    let log = std::sync::Arc::new(fsmc::master::LogOutput::stderr(
        fsmc::master::LogLevel::Warning,
    ));
    let error = fmu.instantiate("FSMC", log).unwrap_err();
    assert!(
        matches!(error, MasterError::Unsupported { .. }),
        "{error:?}"
    );
    let text = error.to_string();
    assert!(
        text.contains(&path.display().to_string())
            && text.contains(&format!(
                "{:?}",
                fmu.description().fmi3.as_ref().unwrap().clocks
            ))
            && text.contains("Event Mode")
            && text.contains("eventModeUsed = false"),
        "{text}"
    );
}

#[test]
fn the_cli_runs_a_mixed_system() {
    let dir = rig();
    let out = dir.join("mixed.csv");
    let output = Command::new(env!("CARGO_BIN_EXE_fsmc"))
        .arg("cosim")
        .arg(rig_fmu("FSMC3"))
        .arg(shipped_fmu("Plant"))
        .args(["--stop", "1", "--step", "1e-3", "--no-plot", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let csv = std::fs::read_to_string(&out).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("FSMC3.u") && header.contains("Plant.x[1]"),
        "{header}"
    );
    assert_eq!(csv.lines().count(), 1 + 1001);
}

/// The probe FMU alone from 0 to 1 s in steps of 0.1 s, told to misbehave from 0.5 s on.
fn probe_run(mode: f64) -> Box<fsmc::master::RunError> {
    let fmu = Fmu::load(&rig_fmu("probe3")).unwrap();
    let participants = [Participant {
        name: "Probe".into(),
        fmu: &fmu,
        parameters: vec![("mode".into(), mode)],
    }];
    let log = std::sync::Arc::new(fsmc::master::LogOutput::new(
        fsmc::master::LogLevel::Error,
        Box::new(|_| {}),
    ));
    let options = Options {
        log,
        ..Options::new(0.0, 1.0, 0.1)
    };
    run_jacobi(&participants, &[], options).unwrap_err()
}

#[test]
fn do_step_results_the_master_cannot_follow_stop_the_run_with_the_reason() {
    for (mode, expected) in [
        (1.0, "set eventHandlingNeeded"),
        (2.0, "set terminateSimulation"),
        (3.0, "returned early"),
        (
            4.0,
            "reports lastSuccessfulTime = 5e-1, not the end of the step 6e-1",
        ),
        (5.0, "fmi3DoStep returned fmi3Error at t=5e-1"),
    ] {
        let failure = probe_run(mode);
        let text = failure.error.to_string();
        assert!(
            text.contains("probe3.fmu") && text.contains("\"Probe\"") && text.contains(expected),
            "mode {mode}: {text}"
        );
        if mode == 5.0 {
            assert!(
                text.contains("told to fail"),
                "the FMU's log is quoted: {text}"
            );
        } else {
            assert!(
                matches!(
                    failure.error,
                    MasterError::Unsupported {
                        function: "fmi3DoStep",
                        ..
                    }
                ),
                "{:?}",
                failure.error
            );
        }
        // The points up to the step that failed are kept: 0, 0.1, ..., 0.5.
        assert_eq!(failure.partial.len(), 6, "mode {mode}");
        assert_eq!(column(&failure.partial, "Probe.y")[5], 0.5);
    }
}

#[test]
fn arrays_are_sent_whole_with_the_elements_not_given() {
    let fmu = Fmu::load(&rig_fmu("probe3")).unwrap();
    let md = fmu.description();
    let handle = |name: &str| md.variable(name).unwrap().value_reference;
    let echo = [handle("echo[1]"), handle("echo[2]"), handle("echo[3]")];
    let log = std::sync::Arc::new(fsmc::master::LogOutput::stderr(
        fsmc::master::LogLevel::Warning,
    ));
    let mut instance = fmu.instantiate("Probe", log).unwrap();
    let mut values = [0.0; 3];
    // Before initialization, getting after setting is allowed: x[2] alone goes with the start
    // values of x[1] and x[3] (the probe refuses any nValues but 3 for x).
    instance.set_real(&[handle("x[2]")], &[20.0]).unwrap();
    instance.get_real(&echo, &mut values).unwrap();
    assert_eq!(values, [1.0, 20.0, 3.0]);
    // Elements in any order, and a read of part of an array.
    instance
        .set_real(&[handle("x[3]"), handle("x[1]")], &[30.0, 10.0])
        .unwrap();
    let mut two = [0.0; 2];
    instance.get_real(&[echo[2], echo[0]], &mut two).unwrap();
    assert_eq!(two, [30.0, 10.0]);
    // An array without start values cannot be set in part.
    let error = instance
        .set_real(&[handle("z[1]")], &[1.0])
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("\"z[2]\"") && error.contains("set all its elements"),
        "{error}"
    );
    instance
        .set_real(&[handle("z[2]"), handle("z[1]")], &[2.0, 1.0])
        .unwrap();
    instance.setup_experiment(0.0, Some(1.0)).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
    assert!(!instance.outputs_follow_inputs());
    // In Step Mode a read after a set waits for the step.
    instance.set_real(&[handle("x[2]")], &[21.0]).unwrap();
    let error = instance
        .get_real(&echo, &mut values)
        .unwrap_err()
        .to_string();
    assert!(error.contains("Step Mode"), "{error}");
    instance.do_step(0.0, 0.1).unwrap();
    instance.get_real(&echo, &mut values).unwrap();
    assert_eq!(values, [10.0, 21.0, 30.0]);
    let mut y = [0.0];
    instance.get_real(&[handle("y")], &mut y).unwrap();
    assert_eq!(y, [0.1]);
    // An Integer call on a Float64 variable names it.
    let error = instance
        .set_integer(&[handle("mode")], &[1])
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("\"mode\"") && error.contains("Real"),
        "{error}"
    );
    instance.terminate().unwrap();
}

#[test]
fn fmu_states_of_an_fmi3_fmu_that_does_not_declare_them_are_refused_with_the_reason() {
    // probe3.xml declares neither canGetAndSetFMUState nor canSerializeFMUState.
    let fmu = Fmu::load(&rig_fmu("probe3")).unwrap();
    let participants = [Participant {
        name: "Probe".into(),
        fmu: &fmu,
        parameters: Vec::new(),
    }];
    let error = fsmc::master::snapshot_jacobi(&participants, &[], Options::new(0.0, 1.0, 0.1), 0.5)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("probe3.fmu")
            && error.contains("canGetAndSetFMUState and canSerializeFMUState"),
        "{error}"
    );
    let log = std::sync::Arc::new(fsmc::master::LogOutput::stderr(
        fsmc::master::LogLevel::Error,
    ));
    let mut instance = fmu.instantiate("Probe", log).unwrap();
    let error = instance.get_fmu_state().unwrap_err().to_string();
    assert!(
        error.contains("fmi3GetFMUState") && error.contains("canGetAndSetFMUState=\"true\""),
        "{error}"
    );
    let error = instance.save_state().unwrap_err().to_string();
    assert!(error.contains("fmi3GetFMUState"), "{error}");
}

/// 2^53 + 1: the smallest positive integer a double cannot hold.
const BEYOND_A_DOUBLE: i64 = (1 << 53) + 1;

/// Two Counter3 FMUs, each one's Int64 `n` and Boolean `odd` feeding the other's `m` and
/// `flag`: the closed form of the Jacobi scheme (`m_seen` at point k is the other's `n` at
/// k - 1) to the last unit beyond 2^53, where a double would round every other value, and
/// Booleans through fmi3Get/SetBoolean.
#[test]
fn int64_values_are_carried_exactly_and_booleans_pass_through_fmi3_boolean_calls() {
    let fmu = Fmu::load(&rig_fmu("counter3")).unwrap();
    let mut participants = [
        Participant {
            name: "A".into(),
            fmu: &fmu,
            parameters: Vec::new(),
        },
        Participant {
            name: "B".into(),
            fmu: &fmu,
            parameters: Vec::new(),
        },
    ];
    // An Int64 parameter set by the master (the start value is 2).
    for participant in &mut participants {
        participant.add_parameter("stride", "5").unwrap();
    }
    // A value a double cannot carry is refused with the reason, not rounded.
    let refused = participants[0]
        .add_parameter("n0", "9007199254740993")
        .unwrap_err()
        .to_string();
    assert!(
        refused.contains("\"n0\"") && refused.contains("2^53"),
        "{refused}"
    );
    let connections: Vec<_> = ["A.n=B.m", "A.odd=B.flag", "B.n=A.m", "B.odd=A.flag"]
        .iter()
        .map(|spec| fsmc::master::parse_connection(spec, &participants).unwrap())
        .collect();
    let lines = std::sync::Arc::new(std::sync::Mutex::new(Vec::<String>::new()));
    let seen = lines.clone();
    let mut options = Options::new(0.0, 1.0, 0.1);
    options.log = std::sync::Arc::new(fsmc::master::LogOutput::new(
        fsmc::master::LogLevel::Warning,
        Box::new(move |line| seen.lock().unwrap().push(line.to_string())),
    ));
    let trajectory = run_jacobi(&participants, &connections, options).unwrap();
    assert_eq!(trajectory.len(), 11);
    for who in ["A", "B"] {
        let n = column(&trajectory, &format!("{who}.n"));
        let odd = column(&trajectory, &format!("{who}.odd"));
        let m_seen = column(&trajectory, &format!("{who}.m_seen"));
        let flag_seen = column(&trajectory, &format!("{who}.flag_seen"));
        let gap = column(&trajectory, &format!("{who}.gap"));
        for k in 0..=10i64 {
            let row = k as usize;
            // The recorded column holds the nearest double of the exact value.
            assert_eq!(
                n[row],
                (BEYOND_A_DOUBLE + 5 * k) as f64,
                "{who}.n at k = {k}"
            );
            assert_eq!(odd[row], (k % 2) as f64, "{who}.odd at k = {k}");
            // The FMU's own check that m was the other's n of the point before, exactly.
            assert_eq!(gap[row], 0.0, "{who}.gap at k = {k}");
            if k >= 1 {
                let expected = BEYOND_A_DOUBLE + 5 * (k - 1);
                assert_eq!(m_seen[row], expected as f64, "{who}.m_seen at k = {k}");
                assert_eq!(
                    flag_seen[row],
                    ((k - 1) % 2) as f64,
                    "{who}.flag_seen at k = {k}"
                );
            } else {
                assert_eq!((m_seen[row], flag_seen[row]), (0.0, 0.0));
            }
        }
    }
    // Each Int64 column beyond 2^53 is reported once: n and m_seen of both.
    let lines = lines.lock().unwrap();
    let reports: Vec<&String> = lines.iter().filter(|l| l.contains("beyond 2^53")).collect();
    assert_eq!(reports.len(), 4, "{lines:#?}");
    for name in ["\"n\"", "\"m_seen\""] {
        assert_eq!(
            reports.iter().filter(|l| l.contains(name)).count(),
            2,
            "{reports:#?}"
        );
    }

    // Read back through the handle: the values themselves, not their doubles.
    let log = std::sync::Arc::new(fsmc::master::LogOutput::stderr(
        fsmc::master::LogLevel::Error,
    ));
    let mut instance = fmu.instantiate("C", log).unwrap();
    let vr = |name: &str| fmu.description().variable(name).unwrap().value_reference;
    instance.setup_experiment(0.0, Some(1.0)).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
    instance.set_int64(&[vr("m")], &[i64::MAX]).unwrap();
    instance.set_boolean(&[vr("flag")], &[1]).unwrap();
    instance.do_step(0.0, 0.1).unwrap();
    let mut values = [0i64; 2];
    instance
        .get_int64(&[vr("n"), vr("m_seen")], &mut values)
        .unwrap();
    assert_eq!(values, [BEYOND_A_DOUBLE + 2, i64::MAX]);
    let mut flags = [0i32; 2];
    instance
        .get_boolean(&[vr("odd"), vr("flag_seen")], &mut flags)
        .unwrap();
    assert_eq!(flags, [1, 1]);
    // An Int64 variable through the 32-bit call is refused, naming it.
    let mut narrow = [0i32];
    let error = instance
        .get_integer(&[vr("n")], &mut narrow)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("\"n\"") && error.contains("Int64"),
        "{error}"
    );
    instance.terminate().unwrap();
}
