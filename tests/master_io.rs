//! What the master records: Integer, Enumeration and Boolean outputs beside Real ones, a
//! chosen set of variables (`--record`), an output interval longer than the step
//! (`--output-interval`), and Integer and Boolean start values. The FMU is a counter like the
//! Reference FMUs' `Stair` (`tests/master_io/stair.c`, compiled here); every expected value is
//! its closed form: after n steps counter = start_count + n / every (+ the Integer input
//! offset), odd = (counter is odd) XOR invert (XOR the Boolean input flip), time = n·h,
//! steps = n.

use fsmc::master::{LoadOptions, System};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const FSMC: &str = env!("CARGO_BIN_EXE_fsmc");

const STAIR_XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Stair" guid="{stair-guid}">
  <CoSimulation modelIdentifier="Stair" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration><Item name="slow" value="1"/><Item name="fast" value="3"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="counter" valueReference="0" causality="output"><Integer/></ScalarVariable>
    <ScalarVariable name="odd" valueReference="0" causality="output"><Boolean/></ScalarVariable>
    <ScalarVariable name="time" valueReference="0" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="1" causality="local"><Real/></ScalarVariable>
    <ScalarVariable name="start_count" valueReference="1" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="every" valueReference="2" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
    <ScalarVariable name="invert" valueReference="1" causality="parameter" variability="fixed"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="fixed"><String start="x"/></ScalarVariable>
    <ScalarVariable name="offset" valueReference="3" causality="input"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="flip" valueReference="2" causality="input"><Boolean start="false"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
"#;

/// A scratch directory with the Stair FMU in it.
struct Scratch {
    dir: PathBuf,
    fmu: PathBuf,
}

impl Scratch {
    fn new(name: &str) -> Scratch {
        let base =
            option_env!("CARGO_TARGET_TMPDIR").map_or_else(std::env::temp_dir, PathBuf::from);
        let dir = base.join(format!("master-io-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("tmp")).unwrap();
        let source = dir.join("stair.c");
        std::fs::write(&source, include_str!("master_io/stair.c")).unwrap();
        let library = dir.join("stair.so");
        let output = Command::new("cc")
            .args(["-shared", "-fPIC", "-O2", "-o"])
            .arg(&library)
            .arg(&source)
            .output()
            .expect("cc (gcc) is needed for the master's tests; tests/run.sh installs it");
        assert!(
            output.status.success(),
            "cc failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        let fmu = dir.join("Stair.fmu");
        let mut writer = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
        let options = zip::write::SimpleFileOptions::default();
        writer.start_file("modelDescription.xml", options).unwrap();
        writer.write_all(STAIR_XML.as_bytes()).unwrap();
        writer
            .start_file("binaries/linux64/Stair.so", options)
            .unwrap();
        writer.write_all(&std::fs::read(&library).unwrap()).unwrap();
        writer.finish().unwrap();
        Scratch { dir, fmu }
    }

    fn run(&self, args: &[&str]) -> Output {
        self.run_fmus(1, args)
    }

    /// `fsmc cosim` of `count` instances of the FMU (Stair, Stair_2, ...).
    fn run_fmus(&self, count: usize, args: &[&str]) -> Output {
        Command::new(FSMC)
            .arg("cosim")
            .args(std::iter::repeat_n(&self.fmu, count))
            .args(["--no-plot", "-o"])
            .arg(self.dir.join("out.csv"))
            .args(args)
            .env("TMPDIR", self.dir.join("tmp"))
            .output()
            .unwrap()
    }

    /// The header and the rows of the CSV written.
    fn csv(&self) -> (Vec<String>, Vec<Vec<f64>>) {
        read(&self.dir.join("out.csv"))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn read(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(|n| n.trim_matches('"').to_string())
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn text(output: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        output.status.code(),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// The closed form after `n` steps: (counter, odd).
fn stair(n: i64, start_count: i64, every: i64, invert: bool) -> (f64, f64) {
    let counter = start_count + n / every;
    let odd = (counter.rem_euclid(2) == 1) != invert;
    (counter as f64, f64::from(u8::from(odd)))
}

#[test]
fn integer_and_boolean_outputs_are_recorded() {
    let s = Scratch::new("outputs");
    let output = s.run(&[]);
    assert!(output.status.success(), "{}", text(&output));
    let (header, rows) = s.csv();
    // Every output, in modelDescription order; the String parameter and the local are not
    // outputs.
    assert_eq!(header, ["time", "Stair.counter", "Stair.odd", "Stair.time"]);
    // DefaultExperiment: 0 to 2 s by 0.1 s.
    assert_eq!(rows.len(), 21);
    for (n, row) in rows.iter().enumerate() {
        let (counter, odd) = stair(n as i64, 1, 1, false);
        assert_eq!((row[1], row[2]), (counter, odd), "row {n}: {row:?}");
        assert!((row[3] - row[0]).abs() < 1e-12, "row {n}: {row:?}");
    }
    // Written as integers: "0,1,1,0" then "0.1,2,0,0.1".
    let csv = std::fs::read_to_string(s.dir.join("out.csv")).unwrap();
    assert_eq!(csv.lines().nth(1), Some("0,1,1,0"), "{csv}");
    assert_eq!(csv.lines().nth(2), Some("0.1,2,0,0.1"), "{csv}");
}

#[test]
fn integer_enumeration_and_boolean_start_values_are_set() {
    let s = Scratch::new("parameters");
    let output = s.run(&[
        "--param",
        "Stair.start_count=-4",
        "--param",
        "Stair.every=fast",
        "--param",
        "Stair.invert=true",
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let (_, rows) = s.csv();
    for (n, row) in rows.iter().enumerate() {
        assert_eq!(
            (row[1], row[2]),
            stair(n as i64, -4, 3, true),
            "row {n}: {row:?}"
        );
    }
    for (value, reason) in [
        (
            "Stair.invert=2",
            "is not a Boolean value (true, false, 1 or 0)",
        ),
        ("Stair.start_count=1.5", "is not an integer"),
        ("Stair.every=2", "is not the value of an item of Mode"),
        ("Stair.label=y", "is a String variable"),
    ] {
        let output = s.run(&["--param", value]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            !output.status.success() && stderr.contains(value) && stderr.contains(reason),
            "{value}: {}",
            text(&output)
        );
    }
}

#[test]
fn a_chosen_set_of_variables_at_an_output_interval() {
    let s = Scratch::new("record");
    // A local, a Boolean output and an Integer parameter, in this order; every 0.3 s
    // (3 steps of 0.1 s) and the stop time 2 s.
    let output = s.run(&[
        "--record",
        "Stair.steps,Stair.odd",
        "--record",
        "Stair.every",
        "--output-interval",
        "0.3",
        "--param",
        "Stair.every=3",
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let (header, rows) = s.csv();
    assert_eq!(header, ["time", "Stair.steps", "Stair.odd", "Stair.every"]);
    let points: Vec<i64> = (0..=20).filter(|n| n % 3 == 0 || *n == 20).collect();
    assert_eq!(rows.len(), points.len(), "{rows:?}");
    for (row, &n) in rows.iter().zip(&points) {
        assert!((row[0] - n as f64 * 0.1).abs() < 1e-12, "{row:?}");
        assert_eq!(row[1], n as f64, "{row:?}");
        assert_eq!(row[2], stair(n, 1, 3, false).1, "{row:?}");
        assert_eq!(row[3], 3.0, "{row:?}");
    }
    // The last row is the stop time exactly.
    assert_eq!(rows.last().unwrap()[0], 2.0);

    for (args, reasons) in [
        (
            &["--output-interval", "0.25"][..],
            &[
                "output interval: 2.5e-1 s is not a whole number of communication steps of 1e-1 s",
                "e.g. 2e-1 s or 3e-1 s",
            ][..],
        ),
        (
            &["--output-interval", "-1"],
            &["output interval: -1e0 s must be positive and finite"],
        ),
        (
            &["--record", "Stair.nope"],
            &["\"Stair.nope\"", "Stair.fmu) has no variable \"nope\""],
        ),
        (
            &["--record", "Other.counter"],
            &["no participant named \"Other\" (participants: Stair)"],
        ),
        (
            &["--record", "Stair.label"],
            &["\"Stair.label\": is a String variable"],
        ),
        (&["--record", "Stair.odd,Stair.odd"], &["is named twice"]),
    ] {
        let output = s.run(args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            !output.status.success() && reasons.iter().all(|r| stderr.contains(r)),
            "{args:?}: {}",
            text(&output)
        );
    }
}

/// The library API a study uses: a System loaded once, start values replaced between runs,
/// the recorded variables and the output interval in the options.
#[test]
fn a_system_runs_again_with_other_start_values() {
    let s = Scratch::new("system");
    let mut system = System::from_fmus(std::slice::from_ref(&s.fmu), &LoadOptions::default())
        .expect("the Stair FMU loads");
    assert_eq!(system.names(), ["Stair"]);
    for start_count in [1, 6, -3] {
        system
            .set_parameter("Stair", "start_count", &start_count.to_string())
            .unwrap();
        let mut options = system.options(None, Some(1.0), None);
        options.record = Some(vec!["Stair.counter".into()]);
        options.output_interval = Some(0.5);
        let run = system.run(options).expect("a run");
        assert_eq!(run.names(), ["Stair.counter"]);
        assert_eq!(run.time(), [0.0, 0.5, 1.0]);
        let counters: Vec<f64> = run.rows().map(|r| r[0]).collect();
        let expected: Vec<f64> = [0, 5, 10]
            .iter()
            .map(|&n| stair(n, start_count, 1, false).0)
            .collect();
        assert_eq!(counters, expected, "start_count {start_count}");
    }
    // One entry per variable: the last value replaced the earlier ones.
    assert_eq!(system.parameters(0), [("start_count".to_string(), -3.0)]);
}

#[test]
fn integer_and_boolean_outputs_feed_inputs_of_another_fmu() {
    let s = Scratch::new("connections");
    // Stair_2.offset = Stair.counter, Stair_2.flip = Stair.odd.
    let output = s.run_fmus(
        2,
        &[
            "--connect",
            "Stair.counter=Stair_2.offset",
            "--connect",
            "Stair.odd=Stair_2.flip",
            "--param",
            "Stair_2.start_count=10",
        ],
    );
    assert!(output.status.success(), "{}", text(&output));
    let (header, rows) = s.csv();
    assert_eq!(
        header,
        [
            "time",
            "Stair.counter",
            "Stair.odd",
            "Stair.time",
            "Stair_2.counter",
            "Stair_2.odd",
            "Stair_2.time"
        ]
    );
    for (n, row) in rows.iter().enumerate() {
        let n = n as i64;
        let (counter, odd) = stair(n, 1, 1, false);
        // The second counter passes its offset straight through (direct feedthrough), so it
        // holds the first counter of the same communication point.
        let (counter_2, odd_2) = stair(n, 10 + counter as i64, 1, false);
        let odd_2 = f64::from(u8::from((odd_2 == 1.0) != (odd == 1.0)));
        assert_eq!(
            (row[1], row[2], row[4], row[5]),
            (counter, odd, counter_2, odd_2),
            "row {n}: {row:?}"
        );
    }
    let output = s.run_fmus(2, &["--connect", "Stair.counter=Stair_2.flip"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success()
            && stderr.contains(
                "the source \"counter\" is Integer and the destination \"flip\" is Boolean"
            ),
        "{}",
        text(&output)
    );
}

#[test]
fn a_system_can_be_shared_between_threads() {
    fn shared<T: Send + Sync>() {}
    shared::<System>();
}
