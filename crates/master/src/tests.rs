//! Tests of the connection helpers and the trajectory, and end-to-end tests with a tiny FMI 2.0
//! CS model written in C, compiled with `cc` (skipped with a note when `cc` is missing).

use std::sync::{Arc, Mutex};

use super::unzip::TempDir;
use super::*;

fn description(name: &str, variables: &[(&str, u32, &str, &str)]) -> ModelDescription {
    let mut xml = format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{name}\" guid=\"g\">\n\
         <CoSimulation modelIdentifier=\"{name}\"/>\n<ModelVariables>\n"
    );
    for (var, vr, causality, kind) in variables {
        xml.push_str(&format!(
            "<ScalarVariable name=\"{var}\" valueReference=\"{vr}\" causality=\"{causality}\"><{kind}/></ScalarVariable>\n"
        ));
    }
    xml.push_str("</ModelVariables>\n</fmiModelDescription>\n");
    ModelDescription::parse(&xml, name).unwrap()
}

fn plant_and_controller() -> (ModelDescription, ModelDescription) {
    let plant = description(
        "Plant",
        &[
            ("u", 0, "input", "Real"),
            ("x[1]", 1, "output", "Real"),
            ("x[2]", 2, "output", "Real"),
            ("n", 3, "output", "Integer"),
            ("k", 4, "parameter", "Real"),
        ],
    );
    let fsmc = description(
        "FSMC",
        &[
            ("x[1]", 10, "input", "Real"),
            ("x[2]", 11, "input", "Real"),
            ("n", 12, "input", "Integer"),
            ("u", 13, "output", "Real"),
            ("s", 14, "output", "Real"),
        ],
    );
    (plant, fsmc)
}

#[test]
fn connects_outputs_to_inputs_of_other_participants_by_name() {
    let (plant, fsmc) = plant_and_controller();
    let connections = connect_descriptions_by_name(&[&plant, &fsmc]);
    assert_eq!(
        connections,
        [
            Connection::real((0, 1), (1, 10)),
            Connection::real((0, 2), (1, 11)),
            // Integer to Integer, by name too.
            Connection {
                from: (0, 3),
                to: (1, 12),
                kind: VariableKind::Integer
            },
            Connection::real((1, 13), (0, 0)),
        ]
    );
    // Never to itself, and a second plant gets its own connection from the controller.
    let connections = connect_descriptions_by_name(&[&plant, &fsmc, &plant]);
    assert!(connections.iter().all(|c| c.from.0 != c.to.0));
    assert_eq!(connections.iter().filter(|c| c.from == (1, 13)).count(), 2);
}

#[test]
fn parses_connections() {
    let (plant, fsmc) = plant_and_controller();
    let table = [("Plant", &plant), ("FSMC", &fsmc)];
    assert_eq!(
        parse_connection_between("Plant.x[1]=FSMC.x[1]", &table).unwrap(),
        Connection::real((0, 1), (1, 10))
    );
    assert_eq!(
        parse_connection_between(" FSMC.u = Plant.u ", &table).unwrap(),
        Connection::real((1, 13), (0, 0))
    );
    assert_eq!(
        parse_connection_between("Plant.n=FSMC.n", &table)
            .unwrap()
            .kind,
        VariableKind::Integer
    );
    for (spec, expected) in [
        ("Plant.x[1]", "expected"),
        ("Plnt.x[1]=FSMC.x[1]", "no participant named \"Plnt\""),
        ("Plant.x[3]=FSMC.x[1]", "no variable \"x[3]\""),
        ("Plant.n=FSMC.x[1]", "only variables of one type"),
        ("FSMC.x[1]=Plant.u", "expected output"),
        ("Plant.x[1]=FSMC.u", "expected input"),
        ("Plant=FSMC.u", "Participant.variable"),
    ] {
        let err = parse_connection_between(spec, &table).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains(spec) && text.contains(expected),
            "{spec}: {text}"
        );
    }
}

#[test]
fn a_connection_between_different_units_is_refused() {
    let a = description(
        "A",
        &[
            ("w", 0, "output", "Real unit=\"rad/s\""),
            ("psi", 1, "output", "Real unit=\"rad\""),
            ("free", 2, "output", "Real"),
        ],
    );
    let b = description("B", &[("rudder", 5, "input", "Real unit=\"rad\"")]);
    let table = [("A", &a), ("B", &b)];
    let text = parse_connection_between("A.w=B.rudder", &table)
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("A.w=B.rudder") && text.contains("\"rad/s\"") && text.contains("in \"rad\""),
        "{text}"
    );
    // The same unit, or a side without one, connects.
    for spec in ["A.psi=B.rudder", "A.free=B.rudder"] {
        parse_connection_between(spec, &table).unwrap();
    }
}

#[test]
fn a_variable_name_may_contain_dots_and_equals() {
    let a = description("A", &[("b.c='=d'", 0, "output", "Real")]);
    let b = description("B", &[("in.x", 1, "input", "Real")]);
    let table = [("A", &a), ("B", &b)];
    assert_eq!(
        parse_connection_between("A.b.c='=d'=B.in.x", &table).unwrap(),
        Connection::real((0, 0), (1, 1))
    );
}

#[test]
fn parameter_values_are_numbers_or_enumeration_items() {
    let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="C" guid="g">
  <CoSimulation modelIdentifier="C"/>
  <TypeDefinitions>
    <SimpleType name="Law"><Enumeration>
      <Item name="fsmc" value="1"/><Item name="smc" value="2"/><Item name="inf" value="3"/>
    </Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="law" valueReference="0" causality="parameter">
      <Enumeration declaredType="Law"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="1" causality="parameter"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="2" causality="parameter"><Integer/></ScalarVariable>
    <ScalarVariable name="untyped" valueReference="3" causality="parameter">
      <Enumeration/></ScalarVariable>
    <ScalarVariable name="foreign" valueReference="4" causality="parameter">
      <Enumeration declaredType="Other"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;
    let md = ModelDescription::parse(xml, "C.xml").unwrap();
    let value = |variable: &str, text: &str| parameter_value(&md, variable, text);
    // Items by name (surrounding blanks ignored), values as numbers.
    assert_eq!(value("law", "smc"), Ok(2.0));
    assert_eq!(value("law", " fsmc "), Ok(1.0));
    assert_eq!(value("law", "2"), Ok(2.0));
    // An item name wins over the number it might also parse as.
    assert_eq!(value("law", "inf"), Ok(3.0));
    // A number must be an item's value, and an integer for Integer and Enumeration.
    assert_eq!(
        value("law", "7").unwrap_err(),
        "7 is not the value of an item of Law (fsmc = 1, smc = 2, inf = 3)"
    );
    assert!(value("law", "1.5").unwrap_err().contains("not an integer"));
    assert!(value("n", "2.5").unwrap_err().contains("not an integer"));
    assert!(value("n", "1e10").unwrap_err().contains("not an integer"));
    assert_eq!(value("n", "-4"), Ok(-4.0));
    // Without a declared type the items are unknown: the FMU decides.
    assert_eq!(value("untyped", "7"), Ok(7.0));
    assert_eq!(value("k", "1e-3"), Ok(1e-3));
    assert_eq!(value("k", "inf"), Ok(f64::INFINITY));
    assert_eq!(value("n", "3"), Ok(3.0));
    // Errors: unknown item (with the items), item names on other kinds, unknown variables.
    let unknown = value("law", "foo").unwrap_err();
    assert_eq!(
        unknown,
        "\"foo\" is not an item of Law (fsmc = 1, smc = 2, inf = 3), nor a number"
    );
    assert_eq!(
        value("law", "SMC").unwrap_err(),
        "\"SMC\" is not an item of Law (fsmc = 1, smc = 2, inf = 3), nor a number"
    );
    assert_eq!(
        value("k", "smc").unwrap_err(),
        "\"smc\" is not a number (the variable is Real)"
    );
    assert!(value("n", "smc").unwrap_err().contains("Integer"));
    assert!(
        value("untyped", "smc")
            .unwrap_err()
            .contains("declares no type")
    );
    assert!(value("foreign", "smc").unwrap_err().contains("\"Other\""));
    assert_eq!(
        value("nope", "1").unwrap_err(),
        "no such variable in the model description"
    );
}

#[test]
fn trajectory_csv_and_columns() {
    let mut trajectory = Trajectory::new(vec!["FSMC.u".into(), "Plant.x[1]".into()]);
    trajectory.push_row(0.0, &[1.0, -0.5]);
    trajectory.push_row(0.1, &[0.1 + 0.2, 1e-7]);
    trajectory.push_row(0.2, &[f64::NAN, 1e21]);
    let dir = TempDir::new("fsmc-csv-test-").unwrap();
    let path = dir.path().join("out.csv");
    trajectory.write_csv(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        text,
        "\"time\",\"FSMC.u\",\"Plant.x[1]\"\n\
         0,1,-0.5\n\
         0.1,0.30000000000000004,0.0000001\n\
         0.2,NaN,1000000000000000000000\n"
    );
    assert_eq!(trajectory.column("time").unwrap(), [0.0, 0.1, 0.2]);
    assert_eq!(trajectory.column("Plant.x[1]").unwrap(), [-0.5, 1e-7, 1e21]);
    assert!(trajectory.column("nope").is_none());
}

#[test]
fn trajectory_rows_are_flat_and_checked() {
    let mut trajectory =
        Trajectory::try_with_capacity(vec!["a".into(), "b".into(), "c".into()], 2).unwrap();
    assert!(trajectory.is_empty());
    trajectory.push_row(0.0, &[1.0, 2.0, 3.0]);
    trajectory.push_row(0.5, &[4.0, 5.0, 6.0]);
    assert_eq!((trajectory.len(), trajectory.is_empty()), (2, false));
    assert_eq!(trajectory.names(), ["a", "b", "c"]);
    assert_eq!(trajectory.time(), [0.0, 0.5]);
    assert_eq!(trajectory.row(1), [4.0, 5.0, 6.0]);
    let rows: Vec<&[f64]> = trajectory.rows().collect();
    assert_eq!(rows, [&[1.0, 2.0, 3.0][..], &[4.0, 5.0, 6.0][..]]);
    assert_eq!(trajectory.rows().next_back(), Some(&[4.0, 5.0, 6.0][..]));
    assert_eq!(trajectory.column("c").unwrap(), [3.0, 6.0]);
    let short = std::panic::catch_unwind(move || trajectory.clone().push_row(1.0, &[7.0]));
    assert!(short.is_err(), "a row of the wrong length is refused");

    // Without columns there are still rows (time points).
    let mut bare = Trajectory::new(Vec::new());
    bare.push_row(0.0, &[]);
    bare.push_row(1.0, &[]);
    assert_eq!(bare.len(), 2);
    assert_eq!(bare.rows().count(), 2);
    assert!(bare.row(1).is_empty());
}

// ---------------------------------------------------------------------------------------------
// End-to-end: a discrete linear model x⁺ = a·x + b·u, y = x, written in C.

/// A log output that drops everything (the tests read the instances' retained messages).
fn quiet() -> Arc<LogOutput> {
    Arc::new(LogOutput::new(LogLevel::Error, Box::new(|_| {})))
}

/// A log output at `level` that keeps what it is given, and the lines.
fn collecting(level: LogLevel) -> (Arc<LogOutput>, Arc<Mutex<Vec<String>>>) {
    let lines = Arc::new(Mutex::new(Vec::new()));
    let seen = lines.clone();
    let output = LogOutput::new(
        level,
        Box::new(move |line| seen.lock().unwrap().push(line.to_string())),
    );
    (Arc::new(output), lines)
}

#[path = "../../../tests/master_fmu/mod.rs"]
mod master_fmu;
use master_fmu::{compile, make_fmu, model_xml, model_xml_with};

#[test]
fn end_to_end_jacobi_with_a_c_model() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let library = compile(dir.path(), "lin", &[]);
    // The same binary twice, with swapped names so that connect_by_name couples them:
    // A.y -> B.y (input of B), B.u -> A.u (input of A).
    let fmu_a = make_fmu(dir.path(), "a.fmu", &model_xml("u", "y"), Some(&library));
    let fmu_b = make_fmu(dir.path(), "b.fmu", &model_xml("y", "u"), Some(&library));
    let a = Fmu::load(&fmu_a).unwrap();
    let b = Fmu::load(&fmu_b).unwrap();
    assert_ne!(a.directory(), b.directory());
    assert!(a.resource_uri().starts_with("file:///"));
    assert!(a.resource_uri().ends_with("/resources"));
    assert_eq!(a.description().model_identifier, "lin");

    let (aa, ba, xa0) = (0.9, 0.1, 1.0);
    let (ab, bb, xb0) = (0.5, -0.3, -2.0);
    // A's parameters as text, as on the command line; B's as numbers.
    let mut participant_a = Participant {
        name: "A".into(),
        fmu: &a,
        parameters: Vec::new(),
    };
    for (name, text) in [("a", "0.9"), ("b", " 0.1"), ("x0", "1")] {
        participant_a.add_parameter(name, text).unwrap();
    }
    assert_eq!(
        participant_a.parameters,
        [("a".into(), aa), ("b".into(), ba), ("x0".into(), xa0)]
    );
    let refused = participant_a.add_parameter("a", "fast").unwrap_err();
    assert_eq!(
        refused.to_string(),
        format!(
            "{} (participant A): variable \"a\": \"fast\" is not a number (the variable is Real)",
            fmu_a.display()
        )
    );
    assert_eq!(
        participant_a.parameters.len(),
        3,
        "nothing added on an error"
    );
    let participants = [
        participant_a,
        Participant {
            name: "B".into(),
            fmu: &b,
            parameters: vec![("a".into(), ab), ("b".into(), bb), ("x0".into(), xb0)],
        },
    ];
    let connections = connect_by_name(&participants);
    assert_eq!(
        connections,
        [
            Connection::real((0, 1), (1, 0)),
            Connection::real((1, 1), (0, 0))
        ]
    );
    assert_eq!(
        parse_connection("A.y=B.y", &participants).unwrap(),
        connections[0]
    );

    let fractions = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    let seen = fractions.clone();
    let (start, stop, step) = (0.5, 1.5, 0.01);
    let trajectory = run_jacobi(
        &participants,
        &connections,
        Options {
            progress: Some(Box::new(move |f| seen.borrow_mut().push(f))),
            ..Options::new(start, stop, step)
        },
    )
    .unwrap();
    assert_eq!(
        trajectory.names(),
        [
            "A.y",
            "A.time",
            "A.flag",
            "A.last_step",
            "B.u",
            "B.time",
            "B.flag",
            "B.last_step"
        ]
    );
    assert_eq!(trajectory.len(), 101);
    assert_eq!(fractions.borrow().len(), 101);
    assert_eq!(fractions.borrow().last(), Some(&1.0));

    // The Jacobi recurrence: both read the other's value from the previous point.
    let (mut xa, mut xb) = (xa0, xb0);
    for k in 0..=100 {
        assert_eq!(trajectory.time()[k], start + k as f64 * step);
        let row = trajectory.row(k);
        assert_eq!(row[0], xa, "A.y at k={k}");
        assert_eq!(row[4], xb, "B.u at k={k}");
        assert!((row[1] - trajectory.time()[k]).abs() < 1e-12);
        assert!((row[5] - trajectory.time()[k]).abs() < 1e-12);
        // The Boolean output flag = (x > 0), recorded as 1 or 0.
        assert_eq!(row[2], f64::from(u8::from(xa > 0.0)), "A.flag at k={k}");
        assert_eq!(row[6], f64::from(u8::from(xb > 0.0)), "B.flag at k={k}");
        // Every step has the same size: 1 is a multiple of 0.01.
        let expected_step = if k == 0 { 0.0 } else { step };
        assert_eq!((row[3], row[7]), (expected_step, expected_step), "k={k}");
        (xa, xb) = (aa * xa + ba * xb, ab * xb + bb * xa);
    }

    let csv = dir.path().join("out.csv");
    trajectory.write_csv(&csv).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "\"time\",\"A.y\",\"A.time\",\"A.flag\",\"A.last_step\",\"B.u\",\"B.time\",\"B.flag\",\"B.last_step\""
        )
    );
    assert_eq!(lines.next(), Some("0.5,1,0.5,1,0,-2,0.5,0,0"));
    assert_eq!(text.lines().count(), 102);
}

#[test]
fn end_to_end_instance_calls_and_errors() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let library = compile(dir.path(), "lin", &[]);
    let fmu_path = make_fmu(dir.path(), "lin.fmu", &model_xml("u", "y"), Some(&library));
    let fmu = Fmu::load(&fmu_path).unwrap();

    // Direct use of an instance; a warning passes and its message is kept with %% -> %.
    {
        let mut instance = fmu.instantiate("direct", quiet()).unwrap();
        instance.setup_experiment(0.0, None).unwrap();
        instance.set_real(&[2, 3, 4], &[2.0, 1.0, 3.0]).unwrap();
        instance.enter_initialization_mode().unwrap();
        instance.exit_initialization_mode().unwrap();
        instance.set_real(&[0], &[0.5]).unwrap();
        instance.do_step(0.0, 0.25).unwrap();
        let mut values = [0.0; 2];
        instance.get_real(&[1, 5], &mut values).unwrap();
        assert_eq!(values, [6.5, 0.25]);
        assert_eq!(
            instance.log_messages(),
            ["direct: fmi2Warning [logStatusWarning] first step: 100% fine"]
        );
        let err = instance.get_real(&[1], &mut values).unwrap_err();
        assert!(err.to_string().contains("1 value references"), "{err}");
        let err = instance.do_step(1.0, 0.25).unwrap_err().to_string();
        assert!(
            err.contains("lin.fmu")
                && err.contains("\"direct\"")
                && err.contains("fmi2DoStep returned fmi2Error at t=1")
                && err.contains("communication point mismatch"),
            "{err}"
        );
        instance.reset().unwrap();
        instance.terminate().unwrap();
        // A stop time before the start is refused by this model.
        let err = instance.setup_experiment(1.0, Some(0.0)).unwrap_err();
        assert!(err.to_string().contains("fmi2SetupExperiment"), "{err}");
    }

    // Two loads of the same FMU file are separate copies of the library (own statics).
    {
        let again = Fmu::load(&fmu_path).unwrap();
        assert_ne!(again.directory(), fmu.directory());
        let mut first = fmu.instantiate("one", quiet()).unwrap();
        let _second = fmu.instantiate("two", quiet()).unwrap();
        let mut other = again.instantiate("three", quiet()).unwrap();
        let mut live = [0.0];
        first.get_real(&[7], &mut live).unwrap();
        assert_eq!(live, [2.0]);
        other.get_real(&[7], &mut live).unwrap();
        assert_eq!(live, [1.0]);
        let directory = again.directory().to_path_buf();
        drop(other);
        drop(again);
        assert!(
            !directory.exists(),
            "the extraction directory is removed on drop"
        );
    }

    // An error in the loop names the function, the time and quotes the FMU's log.
    let participants = [Participant {
        name: "P".into(),
        fmu: &fmu,
        parameters: vec![("fail_at".into(), 0.3)],
    }];
    let err = run_jacobi(&participants, &[], Options::new(0.0, 1.0, 0.1))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("fmi2DoStep returned fmi2Error at t=0.30000000000000004")
            && err.contains("failing as asked")
            && err.contains("100% fine"),
        "{err}"
    );

    // Unknown parameters, and values a Boolean cannot hold.
    for (name, value, expected) in [
        ("nope", 1.0, "no such variable"),
        ("flag", 2.0, "neither 0 (false) nor 1 (true)"),
    ] {
        let participants = [Participant {
            name: "P".into(),
            fmu: &fmu,
            parameters: vec![(name.into(), value)],
        }];
        let options = Options::new(0.0, 1.0, 0.1);
        let err = run_jacobi(&participants, &[], options)
            .unwrap_err()
            .to_string();
        assert!(err.contains(name) && err.contains(expected), "{err}");
    }

    // Bad options.
    let err = run_jacobi(&participants, &[], Options::new(0.0, 1.0, 0.0)).unwrap_err();
    assert!(matches!(err.error, MasterError::Options { .. }), "{err}");

    // A run whose trajectory would not fit in memory is refused with its size, not aborted
    // by a failed allocation.
    let err = run_jacobi(&participants, &[], Options::new(0.0, 4e9, 1.0)).unwrap_err();
    let message = err.to_string();
    assert!(
        matches!(err.error, MasterError::Options { .. })
            && message.contains("4000000001 communication points")
            && message.contains("GiB")
            && message.contains("larger step"),
        "{message}"
    );

    // fmi2Instantiate returning NULL (wrong GUID): the error quotes the FMU's log.
    let bad_guid = make_fmu(
        dir.path(),
        "guid.fmu",
        &model_xml("u", "y").replace("{lin-guid}", "{other}"),
        Some(&library),
    );
    let fmu = Fmu::load(&bad_guid).unwrap();
    let err = fmu.instantiate("x", quiet()).unwrap_err().to_string();
    assert!(
        err.contains("guid.fmu")
            && err.contains("fmi2Instantiate returned NULL")
            && err.contains("refusing"),
        "{err}"
    );
}

#[test]
fn end_to_end_load_errors() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    // No binary at all.
    let no_binary = make_fmu(dir.path(), "nobin.fmu", &model_xml("u", "y"), None);
    let err = Fmu::load(&no_binary).unwrap_err().to_string();
    assert!(
        err.contains("nobin.fmu") && err.contains("binaries/linux64/lin.so"),
        "{err}"
    );
    // A broken model description names the entry inside the FMU and the line.
    let broken = make_fmu(
        dir.path(),
        "broken.fmu",
        &model_xml("u", "y").replace("valueReference=\"4\"", "valueReference=\"four\""),
        None,
    );
    let err = Fmu::load(&broken).unwrap_err().to_string();
    assert!(
        err.contains("broken.fmu!modelDescription.xml:10:") && err.contains("four"),
        "{err}"
    );
    // A missing file.
    let err = Fmu::load(&dir.path().join("missing.fmu"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.fmu"), "{err}");

    // A library without fmi2DoStep.
    let library = compile(dir.path(), "nostep", &["-DOMIT_DO_STEP"]);
    let fmu = make_fmu(
        dir.path(),
        "nostep.fmu",
        &model_xml("u", "y"),
        Some(&library),
    );
    let err = Fmu::load(&fmu).unwrap_err().to_string();
    assert!(
        err.contains("nostep.fmu") && err.contains("fmi2DoStep"),
        "{err}"
    );
    // Not a shared library at all.
    let not_elf = dir.path().join("junk.so");
    std::fs::write(&not_elf, b"junk").unwrap();
    let fmu = make_fmu(dir.path(), "junk.fmu", &model_xml("u", "y"), Some(&not_elf));
    let err = Fmu::load(&fmu).unwrap_err().to_string();
    assert!(
        err.contains("junk.fmu") && err.contains("cannot load"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------------------
// Hostile FMUs: logging, NaN, warnings, failures at the end, the time grid.

/// The C model loaded from `dir`, with this modelDescription.xml.
fn lin_fmu(dir: &TempDir, file: &str, xml: &str) -> Fmu {
    let library = compile(dir.path(), &format!("{file}-lib"), &[]);
    Fmu::load(&make_fmu(dir.path(), file, xml, Some(&library))).unwrap()
}

fn alone<'a>(fmu: &'a Fmu, parameters: &[(&str, f64)]) -> [Participant<'a>; 1] {
    [Participant {
        name: "P".into(),
        fmu,
        parameters: parameters
            .iter()
            .map(|(n, v)| (n.to_string(), *v))
            .collect(),
    }]
}

#[test]
fn an_fmu_that_logs_at_every_step_keeps_memory_bounded() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let fmu = lin_fmu(&dir, "log.fmu", &model_xml("u", "y"));
    // Counts the lines without keeping them.
    let count = Arc::new(Mutex::new((0u64, 0usize)));
    let seen = count.clone();
    let output = Arc::new(LogOutput::new(
        LogLevel::Info,
        Box::new(move |line| {
            let mut count = seen.lock().unwrap();
            count.0 += 1;
            count.1 = count.1.max(line.len());
        }),
    ));
    let mut instance = fmu.instantiate("logger", output.clone()).unwrap();
    instance.setup_experiment(0.0, None).unwrap();
    instance.set_real(&[8], &[1024.0]).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
    let steps = 50_000;
    for k in 0..steps {
        instance.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        if k % 10_000 == 0 {
            assert!(instance.retained_log_messages() <= 20, "at step {k}");
        }
    }
    // 50 MiB of messages went by; 20 of them are kept.
    assert_eq!(instance.retained_log_messages(), 20);
    assert_eq!(
        instance.log_count(),
        steps + 1,
        "a message per step and the first warning"
    );
    let (lines, longest) = *count.lock().unwrap();
    // Each message streamed as it came, plus the master's report of the warning status.
    assert_eq!(lines, steps + 2);
    assert!(longest > 1024, "{longest}");
    let kept = instance.log_messages();
    assert_eq!(kept.len(), 21);
    assert_eq!(
        kept[0],
        format!("({} earlier messages not kept)", steps + 1 - 20)
    );
    // At the warning level the fmi2OK messages are not written, the warnings are.
    let (output, lines) = collecting(LogLevel::Warning);
    let participants = alone(&fmu, &[("log_bytes", 1024.0)]);
    let trajectory = run_jacobi(
        &participants,
        &[],
        Options {
            log: output,
            ..Options::new(0.0, 1.0, 0.01)
        },
    )
    .unwrap();
    assert_eq!(trajectory.len(), 101);
    let lines = lines.lock().unwrap();
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert!(lines[0].contains("first step: 100% fine"), "{lines:?}");
    assert!(
        lines[1].starts_with("warning: ")
            && lines[1].contains("\"P\": fmi2DoStep returned fmi2Warning at t=0"),
        "{lines:?}"
    );
}

#[test]
fn nan_outputs_stop_the_run_or_are_reported() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let fmu = lin_fmu(&dir, "nan.fmu", &model_xml("u", "y"));
    let participants = alone(&fmu, &[("nan_at", 0.35), ("x0", 2.0)]);
    let err = run_jacobi(&participants, &[], Options::new(0.0, 1.0, 0.1)).unwrap_err();
    let MasterError::NonFinite {
        fmu: path,
        instance,
        variable,
        time,
        value,
    } = &err.error
    else {
        panic!("{err}");
    };
    assert_eq!((instance.as_str(), variable.as_str()), ("P", "y"));
    assert_eq!(path, fmu.path());
    assert!(value.is_nan());
    // The first point at or after 0.35.
    assert_eq!(*time, 0.4);
    let text = err.to_string();
    assert!(
        text.contains("nan.fmu") && text.contains("\"y\" is NaN at t = 0.4"),
        "{text}"
    );
    // The rows before are kept.
    assert_eq!(err.partial.time(), [0.0, 0.1, 0.2, 0.30000000000000004]);
    assert!(!err.completed);
    // Let through: recorded, and reported once.
    let (output, lines) = collecting(LogLevel::Warning);
    let trajectory = run_jacobi(
        &participants,
        &[],
        Options {
            non_finite: NonFinite::Warn,
            log: output,
            ..Options::new(0.0, 1.0, 0.1)
        },
    )
    .unwrap();
    let y = trajectory.column("P.y").unwrap();
    assert_eq!(&y[..4], [2.0; 4]);
    assert!(y[4..].iter().all(|v| v.is_nan()));
    let reports: Vec<_> = lines
        .lock()
        .unwrap()
        .iter()
        .filter(|l| l.contains("is NaN"))
        .cloned()
        .collect();
    assert_eq!(reports.len(), 1, "{reports:?}");
    assert!(
        reports[0].contains("instance \"P\": output \"y\" is NaN at t = 0.4"),
        "{reports:?}"
    );
}

#[test]
fn fmi2_warnings_are_reported_or_fatal() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let fmu = lin_fmu(&dir, "warn.fmu", &model_xml("u", "y"));
    let participants = alone(&fmu, &[("warn_every", 4.0)]);
    let (output, lines) = collecting(LogLevel::Warning);
    run_jacobi(
        &participants,
        &[],
        Options {
            log: output,
            ..Options::new(0.0, 1.0, 0.1)
        },
    )
    .unwrap();
    let lines = lines.lock().unwrap();
    // Steps 1, 4 and 8 warn: each with the FMU's message and the master's report.
    let statuses: Vec<_> = lines
        .iter()
        .filter(|l| l.contains("returned fmi2Warning"))
        .collect();
    assert_eq!(statuses.len(), 3, "{lines:?}");
    assert!(
        statuses[1].contains("at t=0.30000000000000004"),
        "{lines:?}"
    );
    assert_eq!(
        lines
            .iter()
            .filter(|l| l.contains("a warning as asked"))
            .count(),
        2
    );
    let err = run_jacobi(
        &participants,
        &[],
        Options {
            warnings_are_errors: true,
            log: quiet(),
            ..Options::new(0.0, 1.0, 0.1)
        },
    )
    .unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("fmi2DoStep returned fmi2Warning at t=0") && text.contains("100% fine"),
        "{text}"
    );
    assert_eq!(err.partial.len(), 1);
}

#[test]
fn a_failure_at_terminate_keeps_the_complete_trajectory() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let fmu = lin_fmu(&dir, "term.fmu", &model_xml("u", "y"));
    let participants = alone(&fmu, &[("fail_terminate", 1.0)]);
    let err = run_jacobi(
        &participants,
        &[],
        Options {
            log: quiet(),
            ..Options::new(0.0, 1.0, 0.1)
        },
    )
    .unwrap_err();
    assert!(err.completed);
    assert_eq!(err.partial.len(), 11);
    assert_eq!(err.partial.time().last(), Some(&1.0));
    assert!(
        err.to_string().contains("fmi2Terminate returned fmi2Error"),
        "{err}"
    );
}

#[test]
fn the_time_grid_ends_exactly_at_the_stop_time() {
    // t_k from the integer k: no accumulated rounding, the last point the stop time itself.
    let grid = TimeGrid::new(0.5, 1.5, 0.01, false).unwrap();
    assert_eq!((grid.steps(), grid.last_step), (100, None));
    for k in 0..100 {
        assert_eq!(grid.time(k), 0.5 + k as f64 * 0.01);
    }
    assert_eq!(grid.time(100), 1.5);
    // 0.3 / 0.1 = 2.9999999999999996: still three steps.
    let grid = TimeGrid::new(0.0, 0.3, 0.1, false).unwrap();
    assert_eq!((grid.steps(), grid.time(3)), (3, 0.3));
    // Not a multiple: a shorter last step, or a refusal that says why and what fits.
    let grid = TimeGrid::new(0.0, 1.0, 0.4, true).unwrap();
    assert_eq!(grid.steps(), 3);
    assert_eq!(
        [grid.time(0), grid.time(1), grid.time(2), grid.time(3)],
        [0.0, 0.4, 0.8, 1.0]
    );
    assert_eq!(grid.step_size(1), 0.4);
    assert!((grid.step_size(2) - 0.2).abs() < 1e-15);
    let err = TimeGrid::new(0.0, 1.0, 0.4, false).unwrap_err();
    assert!(
        err.contains("not a multiple of the step 4e-1 s")
            && err.contains("2 steps end at 8e-1 s")
            && err.contains("canHandleVariableCommunicationStepSize")
            && err.contains("3.333333333333333e-1 s (3 steps)"),
        "{err}"
    );
    // A run shorter than one step is one shorter step.
    let grid = TimeGrid::new(0.0, 0.001, 0.01, true).unwrap();
    assert_eq!(
        (grid.steps(), grid.time(1), grid.step_size(0)),
        (1, 0.001, 0.001)
    );
    // Steps below the resolution of t: at 1e12 s doubles are 1.2e-4 s apart.
    let err = TimeGrid::new(1e12, 1e12 + 1.0, 1e-6, true).unwrap_err();
    assert!(err.contains("below the resolution of the time"), "{err}");
    assert!(TimeGrid::new(1e12, 1e12 + 10.0, 0.5, true).is_ok());
    // Bad values, as numbers a person can read.
    let err = TimeGrid::new(0.0, 1e300, 1e-300, true).unwrap_err();
    assert!(err.contains("1e-300") && !err.contains("00000000"), "{err}");
    assert!(TimeGrid::new(0.0, 1.0, f64::NAN, true).is_err());
    assert!(
        TimeGrid::new(1.0, 0.0, 0.1, true)
            .unwrap_err()
            .contains("before")
    );
}

#[test]
fn the_master_takes_the_shorter_last_step_only_where_allowed() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let variable = lin_fmu(&dir, "var.fmu", &model_xml("u", "y"));
    let trajectory = run_jacobi(
        &alone(&variable, &[]),
        &[],
        Options {
            log: quiet(),
            ..Options::new(0.0, 1.0, 0.4)
        },
    )
    .unwrap();
    assert_eq!(trajectory.time(), [0.0, 0.4, 0.8, 1.0]);
    // The FMU's own clock and its last step agree (it refuses steps past its stop time).
    assert_eq!(trajectory.column("P.time").unwrap(), [0.0, 0.4, 0.8, 1.0]);
    let steps = trajectory.column("P.last_step").unwrap();
    assert_eq!(steps[1..3], [0.4, 0.4]);
    assert!((steps[3] - 0.2).abs() < 1e-15);
    let fixed = lin_fmu(&dir, "fixed.fmu", &model_xml_with("u", "y", false));
    let err = run_jacobi(&alone(&fixed, &[]), &[], Options::new(0.0, 1.0, 0.4)).unwrap_err();
    assert!(
        err.to_string().contains("fixed steps only: P") && err.partial.is_empty(),
        "{err}"
    );
}

#[test]
fn connection_errors_name_participants_and_variables() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let a = lin_fmu(&dir, "a.fmu", &model_xml("u", "y"));
    let b = lin_fmu(&dir, "b.fmu", &model_xml("y", "u"));
    let participants = [
        Participant {
            name: "A".into(),
            fmu: &a,
            parameters: Vec::new(),
        },
        Participant {
            name: "B".into(),
            fmu: &b,
            parameters: vec![("y".into(), 3.0)],
        },
    ];
    let y_to_y = parse_connection("A.y=B.y", &participants).unwrap();
    let time_to_y = parse_connection("A.time=B.y", &participants).unwrap();
    // A value for a connected input would have no effect: refused, naming both ends.
    let err = run_jacobi(&participants, &[y_to_y], Options::new(0.0, 1.0, 0.1)).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("(participant B): variable \"y\": is a connected input (fed by A.y)"),
        "{text}"
    );
    let participants = [
        Participant {
            name: "A".into(),
            fmu: &a,
            parameters: Vec::new(),
        },
        Participant {
            name: "B".into(),
            fmu: &b,
            parameters: Vec::new(),
        },
    ];
    let err = run_jacobi(
        &participants,
        &[y_to_y, time_to_y],
        Options::new(0.0, 1.0, 0.1),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "connection \"A.time -> B.y\": B.y is connected twice: it is fed by A.y already"
    );
}

#[test]
fn a_library_that_cannot_be_loaded_says_why() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let not_elf = dir.path().join("junk.so");
    std::fs::write(&not_elf, b"junk").unwrap();
    let fmu = make_fmu(dir.path(), "junk.fmu", &model_xml("u", "y"), Some(&not_elf));
    let err = Fmu::load(&fmu).unwrap_err().to_string();
    // The loader's own reason, not only "dlopen failed".
    assert!(
        err.contains("cannot load binaries/linux64/lin.so: dlopen failed: ")
            && (err.contains("file too short") || err.contains("invalid ELF header")),
        "{err}"
    );
}
