//! `fsmc cosim X.ssp`: the project's closed loop (FSMC + Plant) as an SSP 1.0 archive written
//! here from the exported FMUs, with parameter values inline, in an `.ssv` file and on the
//! system, runs exactly as the same FMUs wired with `--connect` and `--param` (to 1e-12; the
//! same FMI calls give the same numbers). Bad archives get a message naming the archive, the
//! file in it, the line, the element and the reason.

use fsmc::master::{LoadOptions, System};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const FSMC: &str = env!("CARGO_BIN_EXE_fsmc");

struct Scratch {
    dir: PathBuf,
}

impl Scratch {
    /// A fresh directory with FSMC.fmu, Plant.fmu and ClosedLoop.ssp exported into `fmu/`.
    fn new(name: &str) -> Scratch {
        let base =
            option_env!("CARGO_TARGET_TMPDIR").map_or_else(std::env::temp_dir, PathBuf::from);
        let dir = base.join(format!("master-ssp-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("tmp")).unwrap();
        let output = Command::new(FSMC)
            .args(["export", "--out-dir"])
            .arg(dir.join("fmu"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(output.status.success(), "{}", text(&output));
        Scratch { dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    fn fmu(&self, name: &str) -> PathBuf {
        self.dir.join("fmu").join(format!("{name}.fmu"))
    }

    /// Writes an SSP of `ssd` and the `files` (name, content), with FSMC.fmu and Plant.fmu
    /// as resources/FSMC.fmu and resources/Plant.fmu.
    fn ssp(&self, file: &str, ssd: &str, files: &[(&str, &str)]) -> PathBuf {
        let path = self.path(file);
        let mut writer = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let options = zip::write::SimpleFileOptions::default();
        writer.start_file("SystemStructure.ssd", options).unwrap();
        writer.write_all(ssd.as_bytes()).unwrap();
        for name in ["FSMC", "Plant"] {
            writer
                .start_file(format!("resources/{name}.fmu"), options)
                .unwrap();
            writer
                .write_all(&std::fs::read(self.fmu(name)).unwrap())
                .unwrap();
        }
        for (name, content) in files {
            writer.start_file(*name, options).unwrap();
            writer.write_all(content.as_bytes()).unwrap();
        }
        writer.finish().unwrap();
        path
    }

    fn cosim(&self, args: &[&str], out: &str) -> Output {
        Command::new(FSMC)
            .arg("cosim")
            .args(args)
            .args(["--no-plot", "-o"])
            .arg(self.path(out))
            .current_dir(&self.dir)
            .env("TMPDIR", self.path("tmp"))
            .output()
            .unwrap()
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

fn read(path: &Path) -> fsmc::master::Trajectory {
    fsmc::regression::read_csv(path).unwrap()
}

/// The largest |a - b| over every column and row; the columns and times must be the same.
fn largest_difference(a: &Path, b: &Path) -> f64 {
    let (a, b) = (read(a), read(b));
    assert_eq!(a.names(), b.names());
    assert_eq!(a.time(), b.time());
    a.rows()
        .zip(b.rows())
        .flat_map(|(x, y)| x.iter().zip(y).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max)
}

/// The closed loop with the Plant's d_ext left unconnected, connectors for what is
/// connected, values for FSMC inline, for the Plant in resources/plant.ssv and one on the
/// system, and a DefaultExperiment of 3 s.
const CLOSED_LOOP: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="Loop">
  <ssd:System name="Loop">
    <ssd:Elements>
      <ssd:Component name="Controller" type="application/x-fmu-sharedlibrary" source="resources/FSMC.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="x[1]" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="x[2]" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="gains">
                <ssv:Parameters>
                  <ssv:Parameter name="gamma"><ssv:Real value="3.5"/></ssv:Parameter>
                  <ssv:Parameter name="law"><ssv:Enumeration value="fsmc"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="Plant" source="resources/Plant.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x[1]" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="x[2]" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/plant.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="Controller" startConnector="u" endElement="Plant" endConnector="u"/>
      <ssd:Connection startElement="Plant" startConnector="x[1]" endElement="Controller" endConnector="x[1]"/>
      <ssd:Connection startElement="Plant" startConnector="x[2]" endElement="Controller" endConnector="x[2]"/>
    </ssd:Connections>
    <ssd:ParameterBindings>
      <ssd:ParameterBinding>
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="disturbance">
            <ssv:Parameters>
              <ssv:Parameter name="Plant.d_amplitude"><ssv:Real value="0.5"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="3"/>
</ssd:SystemStructureDescription>
"#;

const PLANT_SSV: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="plant">
  <ssv:Parameters>
    <ssv:Parameter name="x0[1]"><ssv:Real value="0.5"/></ssv:Parameter>
    <ssv:Parameter name="x0[2]"><ssv:Real value="-0.25"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"#;

#[test]
fn the_closed_loop_from_an_ssp_equals_the_connect_run() {
    let s = Scratch::new("equal");
    let ssp = s.ssp(
        "Loop.ssp",
        CLOSED_LOOP,
        &[("resources/plant.ssv", PLANT_SSV)],
    );
    let output = s.cosim(&[ssp.to_str().unwrap()], "ssp.csv");
    assert!(output.status.success(), "{}", text(&output));
    let (fsmc_fmu, plant_fmu) = (s.fmu("FSMC"), s.fmu("Plant"));
    // The same system by hand; FSMC's participant is named FSMC here, so the columns are
    // compared after renaming.
    let output = s.cosim(
        &[
            fsmc_fmu.to_str().unwrap(),
            plant_fmu.to_str().unwrap(),
            "--connect",
            "FSMC.u=Plant.u",
            "--connect",
            "Plant.x[1]=FSMC.x[1]",
            "--connect",
            "Plant.x[2]=FSMC.x[2]",
            "--param",
            "FSMC.gamma=3.5",
            "--param",
            "FSMC.law=fsmc",
            "--param",
            "Plant.x0[1]=0.5",
            "--param",
            "Plant.x0[2]=-0.25",
            "--param",
            "Plant.d_amplitude=0.5",
            "--stop",
            "3",
        ],
        "connect.csv",
    );
    assert!(output.status.success(), "{}", text(&output));
    let renamed = std::fs::read_to_string(s.path("connect.csv"))
        .unwrap()
        .replacen("\"FSMC.", "\"Controller.", 4);
    std::fs::write(s.path("connect.csv"), renamed).unwrap();
    let difference = largest_difference(&s.path("ssp.csv"), &s.path("connect.csv"));
    assert!(difference <= 1e-12, "largest difference {difference:e}");

    // The values of the SSP took effect: the Plant starts at x0 = (0.5, -0.25), and the run
    // ends at the SSP's stop time.
    let run = read(&s.path("ssp.csv"));
    assert_eq!(run.column("Plant.x[1]").unwrap()[0], 0.5);
    assert_eq!(run.column("Plant.x[2]").unwrap()[0], -0.25);
    assert_eq!(*run.time().last().unwrap(), 3.0);
    assert_eq!(run.len(), 3001);

    // The exported ClosedLoop.ssp (connected by name) equals the FMUs connected by name.
    let exported = s.dir.join("fmu").join("ClosedLoop.ssp");
    let output = s.cosim(&[exported.to_str().unwrap(), "--stop", "1"], "exported.csv");
    assert!(output.status.success(), "{}", text(&output));
    let output = s.cosim(
        &[
            fsmc_fmu.to_str().unwrap(),
            plant_fmu.to_str().unwrap(),
            "--stop",
            "1",
        ],
        "by_name.csv",
    );
    assert!(output.status.success(), "{}", text(&output));
    let difference = largest_difference(&s.path("exported.csv"), &s.path("by_name.csv"));
    assert!(difference <= 1e-12, "largest difference {difference:e}");

    // The unpacked SSP and FMUs are gone after the runs.
    let left: Vec<_> = std::fs::read_dir(s.path("tmp"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "left in TMPDIR: {left:?}");

    // The library: System::from_ssp gives the participants, connections and values.
    let system = System::from_ssp(&ssp, &LoadOptions::default()).unwrap();
    assert_eq!(system.names(), ["Controller", "Plant"]);
    assert_eq!(system.connections().len(), 3);
    assert_eq!(
        (system.start_time, system.stop_time),
        (Some(0.0), Some(3.0))
    );
    assert_eq!(
        system.parameters(1),
        [
            ("x0[1]".to_string(), 0.5),
            ("x0[2]".to_string(), -0.25),
            ("d_amplitude".to_string(), 0.5)
        ]
    );
}

#[test]
fn bad_ssps_name_the_file_the_element_and_the_reason() {
    let s = Scratch::new("bad");
    let ssv = ("resources/plant.ssv", PLANT_SSV);
    let unknown_ssv = PLANT_SSV.replace("x0[2]", "x0[3]");
    // (name, SystemStructure.ssd, other files, what the message says)
    type Case<'a> = (&'a str, String, Vec<(&'a str, &'a str)>, Vec<&'a str>);
    let cases: Vec<Case> = vec![
        (
            "missing_fmu",
            CLOSED_LOOP.replace("resources/Plant.fmu", "resources/Nope.fmu"),
            vec![ssv],
            vec![
                "missing_fmu.ssp!SystemStructure.ssd:",
                "<Component name=\"Plant\">: its FMU \"resources/Nope.fmu\" is not in the archive",
            ],
        ),
        (
            "unknown_connector",
            CLOSED_LOOP.replace(
                r#"<ssd:Connector name="u" kind="input">"#,
                r#"<ssd:Connector name="force" kind="input">"#,
            ),
            vec![ssv],
            vec![
                "unknown_connector.ssp!SystemStructure.ssd:",
                "<Connector name=\"force\"> of component \"Plant\": unknown connector: resources/Plant.fmu has no variable of that name",
            ],
        ),
        (
            "undeclared_connector",
            CLOSED_LOOP.replace(
                r#"endElement="Plant" endConnector="u""#,
                r#"endElement="Plant" endConnector="d_ext""#,
            ),
            vec![ssv],
            vec![
                "undeclared_connector.ssp!SystemStructure.ssd:",
                "<Connection Controller.u -> Plant.d_ext>: component \"Plant\" declares no connector \"d_ext\"",
            ],
        ),
        (
            "input_twice",
            CLOSED_LOOP.replace(
                r#"startElement="Plant" startConnector="x[2]" endElement="Controller" endConnector="x[2]""#,
                r#"startElement="Plant" startConnector="x[2]" endElement="Controller" endConnector="x[1]""#,
            ),
            vec![ssv],
            vec![
                "input_twice.ssp!SystemStructure.ssd:",
                "<Connection Plant.x[2] -> Controller.x[1]>: the input Controller.x[1] is connected twice (also by the connection of line",
            ],
        ),
        (
            "kind",
            CLOSED_LOOP.replace(
                r#"<ssd:Connector name="u" kind="output">"#,
                r#"<ssd:Connector name="u" kind="input">"#,
            ),
            vec![ssv],
            vec!["<Connector name=\"u\"> of component \"Controller\": its kind \"input\" differs from the variable's causality \"output\""],
        ),
        (
            "parameter_connection",
            CLOSED_LOOP
                .replace(
                    r#"<ssd:Connector name="u" kind="output"><ssc:Real/></ssd:Connector>"#,
                    r#"<ssd:Connector name="u" kind="output"><ssc:Real/></ssd:Connector><ssd:Connector name="gamma" kind="parameter"><ssc:Real/></ssd:Connector>"#,
                )
                .replace(
                    r#"startElement="Controller" startConnector="u""#,
                    r#"startElement="Controller" startConnector="gamma""#,
                ),
            vec![ssv],
            vec!["<Connection Controller.gamma -> Plant.u>: connector Controller.gamma is of kind \"parameter\", expected \"output\" (this master connects outputs to inputs only)"],
        ),
        (
            "transformation",
            CLOSED_LOOP.replace(
                r#"endElement="Plant" endConnector="u"/>"#,
                r#"endElement="Plant" endConnector="u"><ssc:LinearTransformation factor="2"/></ssd:Connection>"#,
            ),
            vec![ssv],
            vec!["<LinearTransformation>: a transformation of a connection's value is not supported by this master"],
        ),
        (
            "nested",
            CLOSED_LOOP.replace(
                "<ssd:Elements>",
                r#"<ssd:Elements><ssd:System name="Inner"/>"#,
            ),
            vec![ssv],
            vec!["<System>: a nested system is not supported by this master"],
        ),
        (
            "version",
            CLOSED_LOOP.replace(r#"version="1.0" name="Loop""#, r#"version="2.0" name="Loop""#),
            vec![ssv],
            vec!["version \"2.0\" is not supported (SSP 1.0 only)"],
        ),
        (
            "missing_ssv",
            CLOSED_LOOP.to_string(),
            vec![],
            vec!["<ParameterBinding>: its source \"resources/plant.ssv\" is not in the archive"],
        ),
        (
            "unknown_parameter",
            CLOSED_LOOP.to_string(),
            vec![("resources/plant.ssv", unknown_ssv.as_str())],
            vec![
                "unknown_parameter.ssp!resources/plant.ssv:5: parameter Plant.x0[3] = \"-0.25\"",
                "no such variable in the model description",
            ],
        ),
        (
            "bad_value",
            CLOSED_LOOP.replace(r#"<ssv:Enumeration value="fsmc"/>"#, r#"<ssv:Enumeration value="pid"/>"#),
            vec![ssv],
            vec![
                "bad_value.ssp!SystemStructure.ssd:",
                "parameter Controller.law = \"pid\"",
                "\"pid\" is not an item of",
            ],
        ),
        (
            "broken_fmu",
            CLOSED_LOOP.replace("resources/Plant.fmu", "resources/Broken.fmu"),
            vec![ssv, ("resources/Broken.fmu", "not a zip archive")],
            vec![
                "broken_fmu.ssp!SystemStructure.ssd:",
                "<Component name=\"Plant\">: its FMU resources/Broken.fmu cannot be loaded:",
                "broken_fmu.ssp!resources/Broken.fmu: not a readable zip archive",
            ],
        ),
        (
            "not_xml",
            CLOSED_LOOP.replace("</ssd:Elements>", "</ssd:Element>"),
            vec![ssv],
            vec!["not_xml.ssp!SystemStructure.ssd:", "not well-formed XML"],
        ),
    ];
    for (name, ssd, files, expected) in &cases {
        let ssp = s.ssp(&format!("{name}.ssp"), ssd, files);
        let output = s.cosim(&[ssp.to_str().unwrap()], &format!("{name}.csv"));
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            !output.status.success() && expected.iter().all(|e| stderr.contains(e)),
            "{name}: expected {expected:?} in\n{}",
            text(&output)
        );
        assert!(!s.path(&format!("{name}.csv")).exists(), "{name}");
    }

    // An FMU's error during a run names it by its place in the SSP.
    let ssp = s.ssp("run_error.ssp", CLOSED_LOOP, &[ssv]);
    let output = s.cosim(
        &[ssp.to_str().unwrap(), "--param", "Plant.x0[1]=nan"],
        "run_error.csv",
    );
    assert!(
        String::from_utf8_lossy(&output.stderr).contains(
            "run_error.ssp!resources/Plant.fmu: instance \"Plant\": fmi2SetReal returned fmi2Error"
        ),
        "{}",
        text(&output)
    );

    // No SystemStructure.ssd; an SSP given with other files.
    let empty = s.path("empty.ssp");
    let mut writer = zip::ZipWriter::new(std::fs::File::create(&empty).unwrap());
    writer
        .start_file("readme.txt", zip::write::SimpleFileOptions::default())
        .unwrap();
    writer.finish().unwrap();
    let output = s.cosim(&[empty.to_str().unwrap()], "empty.csv");
    assert!(
        String::from_utf8_lossy(&output.stderr).contains(
            "empty.ssp!SystemStructure.ssd: the archive has no SystemStructure.ssd at its root"
        ),
        "{}",
        text(&output)
    );
    let plant = s.fmu("Plant");
    let output = s.cosim(
        &[empty.to_str().unwrap(), plant.to_str().unwrap()],
        "mixed.csv",
    );
    assert!(
        String::from_utf8_lossy(&output.stderr)
            .contains("an SSP file is a whole system and is given alone"),
        "{}",
        text(&output)
    );
}

/// Two REMUS steering plants, an output of the first (`source`) feeding the second's rudder (unit
/// `rad`): `x[3]` (rad) is accepted, `x[2]` (rad/s) refused with the line and both units, in
/// the FMI 2.0 and the FMI 3.0 export (whose units come through declared types).
const TWO_PLANTS: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="Two">
  <ssd:System name="Two">
    <ssd:Elements>
      <ssd:Component name="A" source="resources/RemusSteering.fmu">
        <ssd:Connectors>
          <ssd:Connector name="source" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="B" source="resources/RemusSteering.fmu">
        <ssd:Connectors>
          <ssd:Connector name="rudder" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="A" startConnector="source" endElement="B" endConnector="rudder"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#;

#[test]
fn a_connection_between_different_units_is_refused_with_the_line_and_both_units() {
    let s = Scratch::new("units");
    for (version, fmu) in [
        ("2.0", s.fmu("RemusSteering")),
        ("3.0", s.dir.join("fmu/fmi3/RemusSteering.fmu")),
    ] {
        let write = |file: &str, source: &str| {
            let path = s.path(file);
            let mut writer = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
            let options = zip::write::SimpleFileOptions::default();
            writer.start_file("SystemStructure.ssd", options).unwrap();
            writer
                .write_all(TWO_PLANTS.replace("\"source\"", source).as_bytes())
                .unwrap();
            writer
                .start_file("resources/RemusSteering.fmu", options)
                .unwrap();
            writer.write_all(&std::fs::read(&fmu).unwrap()).unwrap();
            writer.finish().unwrap();
            path
        };
        let same = write(&format!("same{version}.ssp"), "\"x[3]\"");
        System::from_ssp(&same, &LoadOptions::default())
            .unwrap_or_else(|e| panic!("FMI {version}: rad to rad: {e}"));
        let different = write(&format!("different{version}.ssp"), "\"x[2]\"");
        let error = System::from_ssp(&different, &LoadOptions::default())
            .unwrap_err()
            .to_string();
        for needed in [
            &format!("different{version}.ssp!SystemStructure.ssd:18"),
            "<Connection A.x[2] -> B.rudder>",
            "A.x[2] is in \"rad/s\", B.rudder in \"rad\"",
            "does not convert units",
        ] {
            assert!(
                error.contains(needed),
                "FMI {version}: {needed:?} in {error}"
            );
        }
    }
}
