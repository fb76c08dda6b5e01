//! Tests of the connection helpers and the trajectory, and end-to-end tests with a tiny FMI 2.0
//! CS model written in C, compiled with `cc` (skipped with a note when `cc` is missing).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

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
            Connection {
                from: (0, 1),
                to: (1, 10)
            },
            Connection {
                from: (0, 2),
                to: (1, 11)
            },
            Connection {
                from: (1, 13),
                to: (0, 0)
            },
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
        Connection {
            from: (0, 1),
            to: (1, 10)
        }
    );
    assert_eq!(
        parse_connection_between(" FSMC.u = Plant.u ", &table).unwrap(),
        Connection {
            from: (1, 13),
            to: (0, 0)
        }
    );
    for (spec, expected) in [
        ("Plant.x[1]", "expected"),
        ("Plnt.x[1]=FSMC.x[1]", "no participant named \"Plnt\""),
        ("Plant.x[3]=FSMC.x[1]", "no variable \"x[3]\""),
        ("Plant.n=FSMC.n", "only Real"),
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
fn a_variable_name_may_contain_dots_and_equals() {
    let a = description("A", &[("b.c='=d'", 0, "output", "Real")]);
    let b = description("B", &[("in.x", 1, "input", "Real")]);
    let table = [("A", &a), ("B", &b)];
    assert_eq!(
        parse_connection_between("A.b.c='=d'=B.in.x", &table).unwrap(),
        Connection {
            from: (0, 0),
            to: (1, 1)
        }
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

const MODEL_C: &str = r#"
#include <stddef.h>
#include <string.h>
#include <math.h>
typedef void* fmi2Component;
typedef void* fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef const char* fmi2String;
typedef int fmi2Status;
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void* (*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void*);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

enum { VR_U, VR_Y, VR_A, VR_B, VR_X0, VR_TIME, VR_FAIL_AT, VR_LIVE, NVR };
/* Global on purpose: shows whether two loads of an FMU share one copy of the library. */
static int live_instances = 0;
typedef struct {
    fmi2CallbackFunctions cb;
    char name[64];
    double v[NVR];
    double x, time;
    int steps;
} Inst;

#define LOG(c, status, category, msg) \
    do { if ((c)->cb.logger) (c)->cb.logger((c)->cb.componentEnvironment, (c)->name, status, category, msg); } while (0)

static void defaults(Inst* c) {
    c->v[VR_U] = 0; c->v[VR_A] = 1; c->v[VR_B] = 0; c->v[VR_X0] = 0; c->v[VR_FAIL_AT] = 1e300;
    c->x = 0; c->time = 0; c->steps = 0;
}

fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions* f, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != 1 || strcmp(guid, "{lin-guid}") != 0 || strncmp(resources, "file:///", 8) != 0
        || visible != 0) {
        f->logger(f->componentEnvironment, name, 3, "logError", "refusing: bad type, GUID, resource URI or visible");
        return NULL;
    }
    Inst* c = f->allocateMemory(1, sizeof(Inst));
    if (!c) return NULL;
    c->cb = *f;
    strncpy(c->name, name, sizeof c->name - 1);
    defaults(c);
    (void)logging;
    live_instances++;
    return c;
}
void fmi2FreeInstance(fmi2Component c) { Inst* i = c; live_instances--; i->cb.freeMemory(i); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, double tol, double start,
                               fmi2Boolean stopDef, double stop) {
    Inst* i = c; (void)tol; (void)stop;
    if (tolDef || stopDef) { LOG(i, 3, "logError", "expected no tolerance and no stop time"); return 3; }
    i->time = start;
    return 0;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { Inst* i = c; i->x = i->v[VR_X0]; return 0; }
fmi2Status fmi2Terminate(fmi2Component c) { Inst* i = c; LOG(i, 0, "logAll", "terminated"); return 0; }
fmi2Status fmi2Reset(fmi2Component c) { defaults((Inst*)c); return 0; }
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference* vr, size_t n, const double* v) {
    Inst* i = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NVR || vr[k] == VR_Y || vr[k] == VR_TIME || vr[k] == VR_LIVE) { LOG(i, 3, "logError", "cannot set this vr"); return 3; }
        i->v[vr[k]] = v[k];
    }
    return 0;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference* vr, size_t n, double* v) {
    Inst* i = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NVR) { LOG(i, 3, "logError", "bad vr"); return 3; }
        v[k] = vr[k] == VR_Y ? i->x : vr[k] == VR_TIME ? i->time
             : vr[k] == VR_LIVE ? (double)live_instances : i->v[vr[k]];
    }
    return 0;
}
#ifndef OMIT_DO_STEP
fmi2Status fmi2DoStep(fmi2Component c, double t, double h, fmi2Boolean noSetPrior) {
    Inst* i = c;
    if (!noSetPrior) { LOG(i, 3, "logError", "expected noSetFMUStatePriorToCurrentPoint"); return 3; }
    if (fabs(t - i->time) > 1e-9) { LOG(i, 3, "logError", "communication point mismatch"); return 3; }
    if (t >= i->v[VR_FAIL_AT]) { LOG(i, 3, "logError", "failing as asked"); return 3; }
    i->x = i->v[VR_A] * i->x + i->v[VR_B] * i->v[VR_U];
    i->time = t + h;
    i->steps++;
    if (i->steps == 1) { LOG(i, 1, "logStatusWarning", "first step: 100%% fine"); return 1; }
    return 0;
}
#endif
"#;

/// modelDescription.xml of the C model with the input named `input` and the output `output`.
fn model_xml(input: &str, output: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Lin" guid="{{lin-guid}}">
  <CoSimulation modelIdentifier="lin"/>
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
  </ModelVariables>
</fmiModelDescription>
"#
    )
}

/// Compiles the C model into `dir/<name>.so`; None (with a note) when there is no `cc`.
fn compile(dir: &Path, name: &str, defines: &[&str]) -> Option<PathBuf> {
    let source = dir.join(format!("{name}.c"));
    std::fs::write(&source, MODEL_C).unwrap();
    let library = dir.join(format!("{name}.so"));
    let result = Command::new("cc")
        .args(["-shared", "-fPIC", "-O2", "-ffp-contract=off", "-o"])
        .arg(&library)
        .arg(&source)
        .args(defines)
        .arg("-lm")
        .output();
    match result {
        Ok(output) if output.status.success() => Some(library),
        Ok(output) => panic!("cc failed: {}", String::from_utf8_lossy(&output.stderr)),
        Err(e) => {
            eprintln!("note: skipping the end-to-end FMU test, cannot run cc: {e}");
            None
        }
    }
}

/// Zips an FMU with this description and, if given, the library as binaries/linux64/lin.so.
fn make_fmu(dir: &Path, file: &str, xml: &str, library: Option<&Path>) -> PathBuf {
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

#[test]
fn end_to_end_jacobi_with_a_c_model() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let Some(library) = compile(dir.path(), "lin", &[]) else {
        return;
    };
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
            Connection {
                from: (0, 1),
                to: (1, 0)
            },
            Connection {
                from: (1, 1),
                to: (0, 0)
            }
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
            start,
            stop,
            step,
            progress: Some(Box::new(move |f| seen.borrow_mut().push(f))),
        },
    )
    .unwrap();
    assert_eq!(trajectory.names(), ["A.y", "A.time", "B.u", "B.time"]);
    assert_eq!(trajectory.len(), 101);
    assert_eq!(fractions.borrow().len(), 101);
    assert_eq!(fractions.borrow().last(), Some(&1.0));

    // The Jacobi recurrence: both read the other's value from the previous point.
    let (mut xa, mut xb) = (xa0, xb0);
    for k in 0..=100 {
        assert_eq!(trajectory.time()[k], start + k as f64 * step);
        let row = trajectory.row(k);
        assert_eq!(row[0], xa, "A.y at k={k}");
        assert_eq!(row[2], xb, "B.u at k={k}");
        assert!((row[1] - trajectory.time()[k]).abs() < 1e-12);
        assert!((row[3] - trajectory.time()[k]).abs() < 1e-12);
        (xa, xb) = (aa * xa + ba * xb, ab * xb + bb * xa);
    }

    let csv = dir.path().join("out.csv");
    trajectory.write_csv(&csv).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("\"time\",\"A.y\",\"A.time\",\"B.u\",\"B.time\"")
    );
    assert_eq!(lines.next(), Some("0.5,1,0.5,-2,0.5"));
    assert_eq!(text.lines().count(), 102);
}

#[test]
fn end_to_end_instance_calls_and_errors() {
    let dir = TempDir::new("fsmc-e2e-test-").unwrap();
    let Some(library) = compile(dir.path(), "lin", &[]) else {
        return;
    };
    let fmu_path = make_fmu(dir.path(), "lin.fmu", &model_xml("u", "y"), Some(&library));
    let fmu = Fmu::load(&fmu_path).unwrap();

    // Direct use of an instance; a warning passes and its message is kept with %% -> %.
    {
        let mut instance = fmu.instantiate("direct", false).unwrap();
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
        // A stop time is refused by this model, which checks what the master passes.
        let err = instance.setup_experiment(0.0, Some(1.0)).unwrap_err();
        assert!(err.to_string().contains("fmi2SetupExperiment"), "{err}");
    }

    // Two loads of the same FMU file are separate copies of the library (own statics).
    {
        let again = Fmu::load(&fmu_path).unwrap();
        assert_ne!(again.directory(), fmu.directory());
        let mut first = fmu.instantiate("one", false).unwrap();
        let _second = fmu.instantiate("two", false).unwrap();
        let mut other = again.instantiate("three", false).unwrap();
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
    let err = run_jacobi(
        &participants,
        &[],
        Options {
            start: 0.0,
            stop: 1.0,
            step: 0.1,
            progress: None,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("fmi2DoStep returned fmi2Error at t=0.30000000000000004")
            && err.contains("failing as asked")
            && err.contains("100% fine"),
        "{err}"
    );

    // Unknown and non-Real parameters.
    for (name, expected) in [("nope", "no such variable"), ("flag", "only Real")] {
        let participants = [Participant {
            name: "P".into(),
            fmu: &fmu,
            parameters: vec![(name.into(), 1.0)],
        }];
        let options = Options {
            start: 0.0,
            stop: 1.0,
            step: 0.1,
            progress: None,
        };
        let err = run_jacobi(&participants, &[], options)
            .unwrap_err()
            .to_string();
        assert!(err.contains(name) && err.contains(expected), "{err}");
    }

    // Bad options.
    let err = run_jacobi(
        &participants,
        &[],
        Options {
            start: 0.0,
            stop: 1.0,
            step: 0.0,
            progress: None,
        },
    )
    .unwrap_err();
    assert!(matches!(err, MasterError::Options { .. }), "{err}");

    // A run whose trajectory would not fit in memory is refused with its size, not aborted
    // by a failed allocation.
    let err = run_jacobi(
        &participants,
        &[],
        Options {
            start: 0.0,
            stop: 4e9,
            step: 1.0,
            progress: None,
        },
    )
    .unwrap_err();
    let message = err.to_string();
    assert!(
        matches!(err, MasterError::Options { .. })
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
    let err = fmu.instantiate("x", false).unwrap_err().to_string();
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
    let Some(library) = compile(dir.path(), "nostep", &["-DOMIT_DO_STEP"]) else {
        return;
    };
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
