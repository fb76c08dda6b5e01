//! Warm start: a study whose runs share a trim phase runs it once, serializes every FMU's state
//! there and continues each run from it. Checked here: the master's snapshot continued without
//! changes equals the uninterrupted run bit for bit; the warm-started study
//! (studies/remus_warm.toml) equals cold runs, driven here through the FMI calls of the
//! master's `InstanceHandle` one by one, in which the set point changes at the warm start's time
//! (to 1e-12: restoring an FMU state is exact); the table is the same on 1 and 2 threads,
//! from merged shards and resumed; a fixed parameter varied under warm start, a metric window before it
//! and an FMU without canSerializeFMUstate are refused with the file, the field and the reason.
//! The same with the FMI 3.0 exports of both FMUs (`fmi3/`): the snapshot continued unchanged,
//! and the warm study against cold runs in the order a strict FMI 3.0 host keeps.

mod laws_support;

use fsmc::master::{
    Fmu, InstanceHandle, LogLevel, LogOutput, Options, Participant, parse_connection, run_jacobi,
    run_jacobi_from, snapshot_jacobi,
};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;

const DEG: f64 = 57.29577951308232;
const STEP: f64 = 0.01;
const UNTIL: f64 = 20.0;
const STOP: f64 = 40.0;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fsmc-warm-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn fmu_dir() -> PathBuf {
    laws_support::shipped_fmu("FSMC_Heading")
        .parent()
        .unwrap()
        .to_path_buf()
}

/// studies/remus_warm.toml with 8 samples, its FMUs those exported for the tests (or
/// `fmus`), edited by `edit`.
fn warm_study(dir: &Path, fmus: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("studies/remus_warm.toml")).unwrap();
    let text = text
        .replace("\"../target/fmu/", &format!("\"{}/", fmus.display()))
        .replace("samples = 200", "samples = 8");
    let path = dir.join("study.toml");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

fn sweep(study: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fsmc"))
        .args(["sweep", study.to_str().unwrap(), "--out"])
        .arg(out)
        .arg("--no-progress")
        .args(extra)
        .output()
        .unwrap()
}

fn ok(output: Output) -> Output {
    assert!(
        output.status.success(),
        "fsmc sweep failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn refused(output: Output) -> String {
    assert!(!output.status.success(), "fsmc sweep should have failed");
    String::from_utf8_lossy(&output.stderr).into_owned()
}

const CONNECTIONS: [&str; 4] = [
    "FSMC_Heading.u=RemusSteering.rudder",
    "RemusSteering.x[1]=FSMC_Heading.x[1]",
    "RemusSteering.x[2]=FSMC_Heading.x[2]",
    "RemusSteering.x[3]=FSMC_Heading.x[3]",
];

/// The study's participants with its fixed values.
fn participants<'a>(controller: &'a Fmu, plant: &'a Fmu) -> Vec<Participant<'a>> {
    vec![
        Participant {
            name: "FSMC_Heading".into(),
            fmu: controller,
            parameters: vec![("x_ref[3]".into(), 0.0), ("sample_period".into(), 0.01)],
        },
        Participant {
            name: "RemusSteering".into(),
            fmu: plant,
            parameters: vec![
                ("U".into(), 1.5),
                ("psi0".into(), 0.5),
                ("sway_force".into(), 2.0),
                ("yaw_moment".into(), 0.5),
            ],
        },
    ]
}

fn quiet_options(start: f64, stop: f64) -> Options {
    let mut options = Options::new(start, stop, STEP);
    options.log = Arc::new(LogOutput::stderr(LogLevel::Error));
    options
}

#[test]
fn a_snapshot_continued_unchanged_equals_the_uninterrupted_run_in_both_versions() {
    // The FMI 2.0 FMUs, and their FMI 3.0 exports.
    for dir in [fmu_dir(), fmu3_dir()] {
        let controller = Fmu::load(&dir.join("FSMC_Heading.fmu")).unwrap();
        let plant = Fmu::load(&dir.join("RemusSteering.fmu")).unwrap();
        let participants = participants(&controller, &plant);
        let connections: Vec<_> = CONNECTIONS
            .iter()
            .map(|c| parse_connection(c, &participants).unwrap())
            .collect();
        let cold = run_jacobi(&participants, &connections, quiet_options(0.0, STOP)).unwrap();
        let (before, snapshot) =
            snapshot_jacobi(&participants, &connections, quiet_options(0.0, STOP), UNTIL).unwrap();
        assert_eq!(snapshot.index, 2000);
        assert_eq!(snapshot.time, 20.0);
        // The rows before the snapshot's time are the cold run's.
        assert_eq!(before.len(), 2000);
        for k in 0..before.len() {
            assert_eq!(before.row(k), cold.row(k), "row {k}");
        }
        // Taken twice, the same bytes (what every thread, shard and worker relies on).
        let (_, again) =
            snapshot_jacobi(&participants, &connections, quiet_options(0.0, STOP), UNTIL).unwrap();
        assert_eq!(again, snapshot);
        let changes = vec![Vec::new(), Vec::new()];
        let warm = run_jacobi_from(
            &participants,
            &connections,
            &snapshot,
            &changes,
            quiet_options(0.0, STOP),
        )
        .unwrap();
        assert_eq!(warm.len(), cold.len() - 2000);
        for k in 0..warm.len() {
            assert_eq!(warm.time()[k].to_bits(), cold.time()[k + 2000].to_bits());
            let (w, c) = (warm.row(k), cold.row(k + 2000));
            assert!(
                w.iter().zip(c).all(|(a, b)| a.to_bits() == b.to_bits()),
                "row at {} s: {w:?} != {c:?}",
                warm.time()[k]
            );
        }
        // The state through bytes on a fresh instance: the same bytes again.
        let log = Arc::new(LogOutput::stderr(LogLevel::Error));
        let mut instance = controller.instantiate("again", log).unwrap();
        instance.setup_experiment(0.0, Some(STOP)).unwrap();
        instance.enter_initialization_mode().unwrap();
        instance.exit_initialization_mode().unwrap();
        let bytes = &snapshot.states[0].2;
        instance.restore_state(bytes).unwrap();
        assert_eq!(&instance.save_state().unwrap(), bytes);
        instance.terminate().unwrap();
        // A fixed parameter cannot be changed at the snapshot's time.
        let changes = vec![Vec::new(), vec![("U".to_string(), 1.2)]];
        let error = run_jacobi_from(
            &participants,
            &connections,
            &snapshot,
            &changes,
            quiet_options(0.0, STOP),
        )
        .unwrap_err()
        .to_string();
        assert!(
            error.contains("U") && error.contains("fixed parameter"),
            "{error}"
        );
        // Nor a snapshot time off the grid.
        let error = snapshot_jacobi(
            &participants,
            &connections,
            quiet_options(0.0, STOP),
            20.005,
        )
        .unwrap_err()
        .to_string();
        assert!(error.contains("not a communication point"), "{error}");
    }
}

fn vr(instance: &InstanceHandle, name: &str) -> u32 {
    instance
        .fmu()
        .description()
        .variable(name)
        .unwrap()
        .value_reference
}

/// The study's two FMUs instantiated with its fixed values and initialized, ready to step.
fn started<'a>(controller: &'a Fmu, plant: &'a Fmu) -> (InstanceHandle<'a>, InstanceHandle<'a>) {
    let log = Arc::new(LogOutput::stderr(LogLevel::Error));
    let mut c = controller.instantiate("FSMC_Heading", log.clone()).unwrap();
    let mut p = plant.instantiate("RemusSteering", log).unwrap();
    for (instance, values) in [
        (&mut c, &[("x_ref[3]", 0.0), ("sample_period", 0.01)][..]),
        (
            &mut p,
            &[
                ("U", 1.5),
                ("psi0", 0.5),
                ("sway_force", 2.0),
                ("yaw_moment", 0.5),
            ][..],
        ),
    ] {
        instance.setup_experiment(0.0, Some(STOP)).unwrap();
        for (name, value) in values {
            let vr = vr(instance, name);
            instance.set_real(&[vr], &[*value]).unwrap();
        }
        instance.enter_initialization_mode().unwrap();
        instance.exit_initialization_mode().unwrap();
    }
    (c, p)
}

/// (final heading, max |rudder command|) in degrees over [20 s, 40 s] of a cold run, driven
/// call by call, whose set point steps to `set_point` at 20 s.
fn cold_run(controller: &Fmu, plant: &Fmu, set_point: f64) -> (f64, f64) {
    let (mut c, mut p) = started(controller, plant);
    let x_in: Vec<u32> = ["x[1]", "x[2]", "x[3]"].map(|n| vr(&c, n)).to_vec();
    let x_out: Vec<u32> = ["x[1]", "x[2]", "x[3]"].map(|n| vr(&p, n)).to_vec();
    let (u_out, rudder_in, x_ref) = (vr(&c, "u"), vr(&p, "rudder"), vr(&c, "x_ref[3]"));
    let steps = (STOP / STEP).round() as u64;
    let k_until = (UNTIL / STEP).round() as u64;
    let (mut final_heading, mut max_rudder) = (f64::NAN, 0.0f64);
    for k in 0..=steps {
        let t = k as f64 * STEP;
        if k == k_until {
            c.set_real(&[x_ref], &[set_point]).unwrap();
        }
        // Exchange until nothing changes: the plant's outputs do not feed through, the
        // controller's may (it samples at t).
        let mut x = [0.0; 3];
        let mut u = [0.0];
        for _ in 0..3 {
            p.get_real(&x_out, &mut x).unwrap();
            c.get_real(&[u_out], &mut u).unwrap();
            c.set_real(&x_in, &x).unwrap();
            p.set_real(&[rudder_in], &u).unwrap();
        }
        p.get_real(&x_out, &mut x).unwrap();
        c.get_real(&[u_out], &mut u).unwrap();
        if k >= k_until {
            final_heading = x[2] * DEG;
            max_rudder = max_rudder.max((u[0] * DEG).abs());
        }
        if k == steps {
            break;
        }
        c.do_step(t, STEP).unwrap();
        p.do_step(t, STEP).unwrap();
    }
    (final_heading, max_rudder)
}

/// Each warm row (set point, final heading, max rudder) equals the cold run `cold` of its set
/// point to 1e-12, and the runs differ (the set point took effect).
fn assert_rows_equal_cold_runs(rows: &[Vec<String>], cold: impl Fn(f64) -> (f64, f64)) {
    let mut spread = Vec::new();
    for row in rows {
        assert_eq!(row[6], "ok", "{row:?}");
        let set_point: f64 = row[1].parse().unwrap();
        let (final_heading, max_rudder) = cold(set_point);
        let (warm_heading, warm_rudder): (f64, f64) =
            (row[2].parse().unwrap(), row[3].parse().unwrap());
        assert!(
            (warm_heading - final_heading).abs() <= 1e-12 * final_heading.abs().max(1.0),
            "run {}: final heading warm {warm_heading:e} cold {final_heading:e}",
            row[0]
        );
        assert!(
            (warm_rudder - max_rudder).abs() <= 1e-12 * max_rudder.max(1.0),
            "run {}: max rudder warm {warm_rudder:e} cold {max_rudder:e}",
            row[0]
        );
        spread.push(final_heading);
    }
    assert!(spread.iter().any(|h| (h - spread[0]).abs() > 1.0));
}

fn table(out: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(out.join("table.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

#[test]
fn a_warm_started_study_equals_cold_runs_that_step_the_set_point_at_until() {
    let dir = scratch("equal");
    let study = warm_study(&dir, &fmu_dir(), |t| t);
    let one = dir.join("one");
    ok(sweep(&study, &one, &["--threads", "1"]));
    let rows = table(&one);
    assert_eq!(rows.len(), 8);
    let fmus = fmu_dir();
    let controller = Fmu::load(&fmus.join("FSMC_Heading.fmu")).unwrap();
    let plant = Fmu::load(&fmus.join("RemusSteering.fmu")).unwrap();
    assert_rows_equal_cold_runs(&rows, |set_point| cold_run(&controller, &plant, set_point));

    // The same table on 2 threads and from two merged shards.
    let two = dir.join("two");
    ok(sweep(&study, &two, &["--threads", "2"]));
    let (a, b, merged) = (dir.join("a"), dir.join("b"), dir.join("merged"));
    ok(sweep(&study, &a, &["--runs", "0..3"]));
    ok(sweep(&study, &b, &["--runs", "3..8", "--threads", "2"]));
    ok(sweep(
        &study,
        &merged,
        &["--merge", a.to_str().unwrap(), b.to_str().unwrap()],
    ));
    // Resumed: a directory holding runs 0..3 already computes the other five only.
    let resumed = dir.join("resumed");
    ok(sweep(&study, &resumed, &["--runs", "0..3"]));
    let journal = std::fs::read_to_string(resumed.join("runs.csv")).unwrap();
    assert_eq!(journal.lines().count(), 1 + 3);
    ok(sweep(&study, &resumed, &[]));
    let journal = std::fs::read_to_string(resumed.join("runs.csv")).unwrap();
    assert_eq!(journal.lines().count(), 1 + 8, "each run once: {journal}");
    let reference = std::fs::read(one.join("table.csv")).unwrap();
    assert_eq!(std::fs::read(two.join("table.csv")).unwrap(), reference);
    assert_eq!(std::fs::read(merged.join("table.csv")).unwrap(), reference);
    assert_eq!(std::fs::read(resumed.join("table.csv")).unwrap(), reference);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_fixed_parameter_or_an_early_metric_window_is_refused_under_warm_start() {
    let dir = scratch("refused");
    let study = warm_study(&dir, &fmu_dir(), |t| {
        t + "\n[[vary]]\nvariable = \"RemusSteering.U\"\nuniform = [1.0, 2.0]\n"
    });
    let message = refused(sweep(&study, &dir.join("out"), &[]));
    for needed in [
        study.to_str().unwrap(),
        "vary[1].variable",
        "RemusSteering.U",
        "fixed parameter",
        "cannot change after the shared transient",
    ] {
        assert!(message.contains(needed), "{needed:?} missing: {message}");
    }
    let study = warm_study(&dir, &fmu_dir(), |t| {
        t.replacen("from = 20.0", "from = 5.0", 1)
    });
    let message = refused(sweep(&study, &dir.join("out"), &[]));
    for needed in [
        study.to_str().unwrap(),
        "metric[0].from",
        "5e0",
        "warm_start.until",
    ] {
        assert!(message.contains(needed), "{needed:?} missing: {message}");
    }
    let study = warm_study(&dir, &fmu_dir(), |t| {
        t.replace("until = 20.0", "until = 20.005")
    });
    let message = refused(sweep(&study, &dir.join("out"), &[]));
    assert!(
        message.contains("warm_start.until") && message.contains("not a communication point"),
        "{message}"
    );
    assert!(!dir.join("out").join("runs.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A copy of `fmu` whose model description says `canSerializeFMUstate="false"`.
fn without_serialization(fmu: &Path, to: &Path) {
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut writer = zip::ZipWriter::new(std::fs::File::create(to).unwrap());
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        if entry.is_dir() {
            continue;
        }
        let name = entry.name().unwrap().to_string();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        if name == "modelDescription.xml" {
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.contains("canSerializeFMUstate=\"true\""));
            bytes = text
                .replace(
                    "canSerializeFMUstate=\"true\"",
                    "canSerializeFMUstate=\"false\"",
                )
                .into_bytes();
        }
        writer
            .start_file(name, zip::write::SimpleFileOptions::default())
            .unwrap();
        writer.write_all(&bytes).unwrap();
    }
    writer.finish().unwrap();
}

#[test]
fn an_fmu_that_cannot_serialize_its_state_is_refused() {
    let dir = scratch("no-serialize");
    let fmus = dir.join("fmus");
    std::fs::create_dir_all(&fmus).unwrap();
    std::fs::copy(
        fmu_dir().join("FSMC_Heading.fmu"),
        fmus.join("FSMC_Heading.fmu"),
    )
    .unwrap();
    without_serialization(
        &fmu_dir().join("RemusSteering.fmu"),
        &fmus.join("RemusSteering.fmu"),
    );
    let study = warm_study(&dir, &fmus, |t| t);
    let message = refused(sweep(&study, &dir.join("out"), &[]));
    for needed in [
        study.to_str().unwrap(),
        "warm_start",
        "RemusSteering",
        "canSerializeFMUstate",
    ] {
        assert!(message.contains(needed), "{needed:?} missing: {message}");
    }
    // The master refuses it too, naming the FMU file and the function.
    let plant = Fmu::load(&fmus.join("RemusSteering.fmu")).unwrap();
    let mut instance = plant
        .instantiate("p", Arc::new(LogOutput::stderr(LogLevel::Error)))
        .unwrap();
    instance.setup_experiment(0.0, None).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
    let error = instance.save_state().unwrap_err().to_string();
    assert!(
        error.contains("RemusSteering.fmu")
            && error.contains("fmi2SerializedFMUstateSize")
            && error.contains("canSerializeFMUstate"),
        "{error}"
    );
    // Getting and setting (without serializing) still works: it is declared.
    let state = instance.get_fmu_state().unwrap();
    instance.set_fmu_state(&state).unwrap();
    instance.free_fmu_state(state).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

/// The study's FMUs exported as FMI 3.0 (`fmi3/` beside the 2.0 ones).
fn fmu3_dir() -> PathBuf {
    fmu_dir().join("fmi3")
}

/// `cold_run` in the order a strict FMI 3.0 host keeps in Step Mode (no read after a set
/// before the step): at each point the outputs are read first, then the set point (at 20 s)
/// and the inputs are set, then both step.
fn cold_run3(controller: &Fmu, plant: &Fmu, set_point: f64) -> (f64, f64) {
    let (mut c, mut p) = started(controller, plant);
    let x_in: Vec<u32> = ["x[1]", "x[2]", "x[3]"].map(|n| vr(&c, n)).to_vec();
    let x_out: Vec<u32> = ["x[1]", "x[2]", "x[3]"].map(|n| vr(&p, n)).to_vec();
    let (u_out, rudder_in, x_ref) = (vr(&c, "u"), vr(&p, "rudder"), vr(&c, "x_ref[3]"));
    let steps = (STOP / STEP).round() as u64;
    let k_until = (UNTIL / STEP).round() as u64;
    let (mut final_heading, mut max_rudder) = (f64::NAN, 0.0f64);
    for k in 0..=steps {
        let t = k as f64 * STEP;
        let mut x = [0.0; 3];
        let mut u = [0.0];
        p.get_real(&x_out, &mut x).unwrap();
        c.get_real(&[u_out], &mut u).unwrap();
        if k >= k_until {
            final_heading = x[2] * DEG;
            max_rudder = max_rudder.max((u[0] * DEG).abs());
        }
        if k == steps {
            break;
        }
        if k == k_until {
            c.set_real(&[x_ref], &[set_point]).unwrap();
        }
        c.set_real(&x_in, &x).unwrap();
        p.set_real(&[rudder_in], &u).unwrap();
        c.do_step(t, STEP).unwrap();
        p.do_step(t, STEP).unwrap();
    }
    (final_heading, max_rudder)
}

#[test]
fn a_warm_started_study_of_fmi3_fmus_equals_cold_runs_in_the_fmi3_call_order() {
    let dir = scratch("equal3");
    let study = warm_study(&dir, &fmu3_dir(), |t| {
        t.replace("samples = 8", "samples = 4")
    });
    let out = dir.join("out");
    ok(sweep(&study, &out, &["--threads", "2"]));
    let rows = table(&out);
    assert_eq!(rows.len(), 4);
    let controller = Fmu::load(&fmu3_dir().join("FSMC_Heading.fmu")).unwrap();
    let plant = Fmu::load(&fmu3_dir().join("RemusSteering.fmu")).unwrap();
    assert_rows_equal_cold_runs(&rows, |set_point| cold_run3(&controller, &plant, set_point));
    let _ = std::fs::remove_dir_all(&dir);
}
