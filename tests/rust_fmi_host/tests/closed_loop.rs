//! rust-fmi (the `fmi` crate, FMI 2.0 Co-Simulation importer) as the host of the exported
//! FMUs: it unzips `FSMC.fmu` and `Plant.fmu`, parses their modelDescription.xml with its own
//! (strict) schema, loads the binaries, instantiates both and runs the paper's closed loop.
//!
//! Paths: the FMUs in `<repo>/target/fmu` (`FSMC_FMU_DIR` overrides), the project's CLI in
//! `<repo>/target/release/fsmc` (`FSMC_CLI` overrides; tests/run.sh passes the one under
//! `$CARGO_TARGET_DIR`). Both come from `cargo build --release` and `fsmc export`.

use std::path::{Path, PathBuf};
use std::process::Command;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariable, ScalarVariableElement};
use fmi::traits::FmiImport;

const STOP: f64 = 10.0;
const STEP: f64 = 1e-3;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fmu_dir() -> PathBuf {
    std::env::var_os("FSMC_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("target/fmu"))
}

fn cli() -> PathBuf {
    std::env::var_os("FSMC_CLI")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("target/release/fsmc"))
}

fn fmu(name: &str) -> PathBuf {
    let path = fmu_dir().join(format!("{name}.fmu"));
    assert!(
        path.exists(),
        "{} is missing: run `cargo build --release` and `fsmc export` first",
        path.display()
    );
    path
}

/// One FMU loaded by rust-fmi: the import (owns the unzipped directory) and an instance.
/// `InstanceCS` is not `Send`: everything stays on the test's thread.
struct Participant {
    name: &'static str,
    import: Fmi2Import,
    instance: InstanceCS,
    /// The Real outputs, modelDescription order (the master's column order).
    outputs: Vec<(String, u32)>,
    values: Vec<f64>,
}

impl Participant {
    fn load(name: &'static str) -> Self {
        let import: Fmi2Import = fmi::import::from_path(fmu(name))
            .unwrap_or_else(|e| panic!("rust-fmi cannot import {name}.fmu: {e}"));
        let instance = import
            .instantiate_cs(name, false, false)
            .unwrap_or_else(|e| panic!("rust-fmi cannot instantiate {name}: {e}"));
        let outputs: Vec<(String, u32)> = import
            .model_description()
            .get_model_variables()
            .filter(|v| v.causality == Causality::Output && is_real(v))
            .map(|v| (v.name.clone(), v.value_reference))
            .collect();
        let values = vec![0.0; outputs.len()];
        Participant {
            name,
            import,
            instance,
            outputs,
            values,
        }
    }

    fn vr(&self, name: &str) -> u32 {
        self.import
            .model_description()
            .model_variable_by_name(name)
            .unwrap_or_else(|e| panic!("{}: {e}", self.name))
            .value_reference
    }

    fn output(&self, name: &str) -> f64 {
        let at = self
            .outputs
            .iter()
            .position(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{}.{name} is not a Real output", self.name));
        self.values[at]
    }

    fn read_outputs(&mut self) {
        let vrs: Vec<u32> = self.outputs.iter().map(|(_, vr)| *vr).collect();
        self.instance
            .get_real(&vrs, &mut self.values)
            .unwrap_or_else(|e| panic!("{}: fmi2GetReal: {e}", self.name));
    }

    fn set(&mut self, vrs: &[u32], values: &[f64]) {
        self.instance
            .set_real(vrs, values)
            .unwrap_or_else(|e| panic!("{}: fmi2SetReal: {e}", self.name));
    }

    fn initialize(&mut self) {
        // As the project's master: no tolerance, start 0, no stop time.
        Common::setup_experiment(&mut self.instance, None, 0.0, None).expect("setupExperiment");
        Common::enter_initialization_mode(&mut self.instance).expect("enterInitializationMode");
        Common::exit_initialization_mode(&mut self.instance).expect("exitInitializationMode");
    }
}

fn is_real(v: &ScalarVariable) -> bool {
    matches!(v.elem, ScalarVariableElement::Real(_))
}

/// The recorded trajectory: column names ("time" first) and rows.
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn column(&self, name: &str) -> Vec<f64> {
        let at = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name:?} in {:?}", self.names));
        self.rows.iter().map(|r| r[at]).collect()
    }
}

/// The paper's closed loop, Jacobi, h = 1 ms, 10 s, hosted by rust-fmi: at each t_k read the
/// outputs of both, set FSMC.x[i] = Plant.x[i] and Plant.u = FSMC.u, read again (what both hold
/// over the step, the row recorded), then step both from t_k.
fn run_closed_loop() -> Table {
    let mut fsmc = Participant::load("FSMC");
    let mut plant = Participant::load("Plant");
    fsmc.initialize();
    plant.initialize();
    let to_fsmc = [fsmc.vr("x[1]"), fsmc.vr("x[2]")];
    let to_plant = [plant.vr("u")];

    let mut names = vec!["time".to_string()];
    for p in [&fsmc, &plant] {
        names.extend(p.outputs.iter().map(|(n, _)| format!("{}.{n}", p.name)));
    }
    let steps = (STOP / STEP).round() as u64;
    let mut rows = Vec::with_capacity(steps as usize + 1);
    for k in 0..=steps {
        let t = k as f64 * STEP;
        fsmc.read_outputs();
        plant.read_outputs();
        let x = [plant.output("x[1]"), plant.output("x[2]")];
        let u = fsmc.output("u");
        fsmc.set(&to_fsmc, &x);
        plant.set(&to_plant, &[u]);
        fsmc.read_outputs();
        plant.read_outputs();
        // Plant.x and FSMC.u are states (no direct feedthrough from the inputs just set), so the
        // second read gives the same x and u and the exchange is complete; the other outputs
        // (FSMC.sigma_hat, FSMC.d_hat, ...) now belong to the inputs of t_k.
        assert_eq!(
            (fsmc.output("u").to_bits(), plant.output("x[1]").to_bits()),
            (u.to_bits(), x[0].to_bits()),
            "t = {t}: a coupled output changed when the inputs were set"
        );
        let mut row = vec![t];
        row.extend_from_slice(&fsmc.values);
        row.extend_from_slice(&plant.values);
        rows.push(row);
        if k == steps {
            break;
        }
        fsmc.instance.do_step(t, STEP, true).expect("FSMC doStep");
        plant.instance.do_step(t, STEP, true).expect("Plant doStep");
    }
    Common::terminate(&mut fsmc.instance).expect("FSMC terminate");
    Common::terminate(&mut plant.instance).expect("Plant terminate");
    Table { names, rows }
}

/// The project's master on the same FMUs (`fsmc cosim ... --out`).
fn master_trajectory() -> Table {
    let out = std::env::temp_dir().join(format!("fsmc-rust-fmi-host-{}.csv", std::process::id()));
    let status = Command::new(cli())
        .arg("cosim")
        .arg(fmu("FSMC"))
        .arg(fmu("Plant"))
        .args(["--stop", "10", "--step", "0.001", "--no-plot", "--out"])
        .arg(&out)
        .status()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", cli().display()));
    assert!(status.success(), "fsmc cosim failed: {status}");
    let text = std::fs::read_to_string(&out).expect("the master's CSV");
    let _ = std::fs::remove_file(&out);
    let mut lines = text.lines();
    let names = lines
        .next()
        .expect("a header")
        .split(',')
        .map(|n| n.trim_matches('"').to_string())
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect())
        .collect();
    Table { names, rows }
}

#[test]
fn rust_fmi_imports_both_fmus() {
    for name in ["FSMC", "Plant"] {
        let p = Participant::load(name);
        let md = p.import.model_description();
        assert_eq!(md.fmi_version, "2.0");
        assert!(md.co_simulation.is_some(), "{name}: no CoSimulation");
        assert_eq!(Common::get_version(&p.instance), "2.0");
        assert_eq!(Common::get_types_platform(&p.instance), "default");
    }
}

#[test]
fn rust_fmi_closed_loop_converges_and_equals_the_master() {
    let ours = run_closed_loop();
    let master = master_trajectory();
    assert_eq!(
        ours.names,
        [
            "time",
            "FSMC.u",
            "FSMC.omega",
            "FSMC.sigma_hat",
            "FSMC.d_hat",
            "Plant.x[1]",
            "Plant.x[2]",
            "Plant.d"
        ]
    );
    assert_eq!(ours.names, master.names, "the master's columns");
    assert_eq!(ours.rows.len(), 10_001);
    assert_eq!(master.rows.len(), ours.rows.len());

    // (a) convergence: |x| < 0.05 from 6 s on.
    let time = ours.column("time");
    for name in ["Plant.x[1]", "Plant.x[2]"] {
        let x = ours.column(name);
        let worst = time
            .iter()
            .zip(&x)
            .filter(|(t, _)| **t >= 6.0)
            .map(|(_, x)| x.abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.05, "{name}: max |x| = {worst} for t >= 6 s");
        assert!(x.iter().all(|v| v.is_finite()));
    }

    // (b) the same trajectory as the project's master, every column, to 1e-12.
    let mut worst = 0.0f64;
    for (k, (a, b)) in ours.rows.iter().zip(&master.rows).enumerate() {
        for ((name, a), b) in ours.names.iter().zip(a).zip(b) {
            let tolerance = 1e-12 * b.abs().max(1.0);
            assert!(
                (a - b).abs() <= tolerance,
                "row {k}, {name}: rust-fmi {a} vs master {b}"
            );
            worst = worst.max((a - b).abs());
        }
    }
    eprintln!("rust-fmi vs the project's master: max |difference| = {worst:e}");
}
