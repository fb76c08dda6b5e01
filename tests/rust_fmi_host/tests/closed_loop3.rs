//! rust-fmi (the `fmi` crate with its FMI 3 feature) as the host of the exported FMI 3.0 FMUs:
//! the closed loop FSMC + Plant with both FMUs in FMI 3.0 (array form and scalar form) and
//! with the 3.0 controller on the 2.0 plant, against the same host's loop of the FMI 2.0 FMUs.
//!
//! Every loop uses FMI 3.0's Step Mode order at each communication point t_k: read `u` and
//! the plant's `x`, then set `x` on the controller and `u` on the plant, then step both (FMI
//! 3.0 does not allow a read after a set without a step in between). `u` (the integrator state)
//! and `x` (the plant's state) do not depend on the inputs of the same point, so the order is
//! the 2.0 loop's too. rust-fmi passes `values.len()` as `nValues`: the array `x` is one value
//! reference with two values.
//!
//! Paths: the FMUs in `<repo>/target/fmu` (`FSMC_FMU_DIR` overrides), 3.0 ones in `fmi3/` and
//! `fmi3/scalar/` under it, as `fsmc export` writes them.

use std::path::{Path, PathBuf};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common as _};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation as _, Fmi3Model, GetSet as _};
use fmi::traits::{FmiImport, FmiInstance};

const STOP: f64 = 10.0;
const STEP: f64 = 1e-3;

fn fmu_dir() -> PathBuf {
    std::env::var_os("FSMC_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu"))
}

/// `<dir>/<sub>/<name>.fmu`, which must exist.
fn fmu(sub: &str, name: &str) -> PathBuf {
    let path = fmu_dir().join(sub).join(format!("{name}.fmu"));
    assert!(
        path.exists(),
        "{} is missing: run `cargo build --release` and `fsmc export` first",
        path.display()
    );
    path
}

/// How an FMU declares the vector `x`: one array variable or one scalar per element.
#[derive(Clone, Copy)]
enum Form {
    Fmi2,
    Arrays,
    Scalars,
}

impl Form {
    fn folder(self) -> &'static str {
        match self {
            Form::Fmi2 => "",
            Form::Arrays => "fmi3",
            Form::Scalars => "fmi3/scalar",
        }
    }

    /// The names under which `x` is read or written.
    fn x_names(self) -> &'static [&'static str] {
        match self {
            Form::Arrays => &["x"],
            _ => &["x[1]", "x[2]"],
        }
    }
}

/// One FMU hosted by rust-fmi: the import (owns the unzipped directory) and the instance.
// Two of these live on the test's stack: their sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Hosted {
    V2(Fmi2Import, fmi::fmi2::instance::InstanceCS),
    V3(Fmi3Import, fmi::fmi3::instance::InstanceCS),
}

impl Hosted {
    fn load(name: &str, form: Form) -> Hosted {
        let path = fmu(form.folder(), name);
        match form {
            Form::Fmi2 => {
                let import: Fmi2Import = fmi::import::from_path(&path)
                    .unwrap_or_else(|e| panic!("rust-fmi cannot import {}: {e}", path.display()));
                let mut instance = import.instantiate_cs(name, false, false).unwrap();
                FmiInstance::enter_initialization_mode(&mut instance, None, 0.0, None).unwrap();
                FmiInstance::exit_initialization_mode(&mut instance).unwrap();
                Hosted::V2(import, instance)
            }
            _ => {
                let import: Fmi3Import = fmi::import::from_path(&path)
                    .unwrap_or_else(|e| panic!("rust-fmi cannot import {}: {e}", path.display()));
                let md = import.model_description();
                assert_eq!(md.fmi_version, "3.0", "{}", path.display());
                // Co-Simulation without Event Mode, no early return, no intermediate variables.
                let mut instance = import
                    .instantiate_cs(name, false, false, false, false, &[])
                    .unwrap_or_else(|e| panic!("rust-fmi cannot instantiate {name}: {e}"));
                FmiInstance::enter_initialization_mode(&mut instance, None, 0.0, None).unwrap();
                FmiInstance::exit_initialization_mode(&mut instance).unwrap();
                Hosted::V3(import, instance)
            }
        }
    }

    fn vrs(&self, names: &[&str]) -> Vec<u32> {
        names
            .iter()
            .map(|name| match self {
                Hosted::V2(import, _) => {
                    import
                        .model_description()
                        .model_variable_by_name(name)
                        .unwrap_or_else(|e| panic!("{name}: {e}"))
                        .value_reference
                }
                Hosted::V3(import, _) => import
                    .model_description()
                    .model_variables
                    .find_by_name(name)
                    .unwrap_or_else(|| panic!("no FMI 3.0 variable {name}"))
                    .value_reference(),
            })
            .collect()
    }

    fn get(&mut self, vrs: &[u32], values: &mut [f64]) {
        match self {
            Hosted::V2(_, instance) => instance.get_real(vrs, values).map(|_| ()).unwrap(),
            Hosted::V3(_, instance) => instance.get_float64(vrs, values).map(|_| ()).unwrap(),
        }
    }

    fn set(&mut self, vrs: &[u32], values: &[f64]) {
        match self {
            Hosted::V2(_, instance) => instance.set_real(vrs, values).map(|_| ()).unwrap(),
            Hosted::V3(_, instance) => instance.set_float64(vrs, values).map(|_| ()).unwrap(),
        }
    }

    fn step(&mut self, t: f64, h: f64) {
        match self {
            Hosted::V2(_, instance) => {
                instance.do_step(t, h, true).unwrap();
            }
            Hosted::V3(_, instance) => {
                let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
                instance
                    .do_step(
                        t,
                        h,
                        true,
                        &mut event,
                        &mut terminate,
                        &mut early,
                        &mut last,
                    )
                    .unwrap();
                assert!(
                    !event && !terminate && !early && last == t + h,
                    "fmi3DoStep at t = {t}: eventHandlingNeeded {event}, terminateSimulation {terminate}, earlyReturn {early}, lastSuccessfulTime {last}"
                );
            }
        }
    }

    fn terminate(&mut self) {
        match self {
            Hosted::V2(_, instance) => {
                FmiInstance::terminate(instance).unwrap();
            }
            Hosted::V3(_, instance) => {
                FmiInstance::terminate(instance).unwrap();
            }
        }
    }
}

/// The rows `[t, x1, x2, u]` of the loop of these two.
fn closed_loop(controller: Form, plant: Form) -> Vec<[f64; 4]> {
    let mut fsmc = Hosted::load("FSMC", controller);
    let mut p = Hosted::load("Plant", plant);
    let (fsmc_x, fsmc_u) = (fsmc.vrs(controller.x_names()), fsmc.vrs(&["u"]));
    let (plant_x, plant_u) = (p.vrs(plant.x_names()), p.vrs(&["u"]));
    let steps = (STOP / STEP).round() as u64;
    let mut rows = Vec::with_capacity(steps as usize + 1);
    for k in 0..=steps {
        let t = k as f64 * STEP;
        let (mut x, mut u) = ([0.0; 2], [0.0]);
        fsmc.get(&fsmc_u, &mut u);
        p.get(&plant_x, &mut x);
        fsmc.set(&fsmc_x, &x);
        p.set(&plant_u, &u);
        rows.push([t, x[0], x[1], u[0]]);
        if k == steps {
            break;
        }
        fsmc.step(t, STEP);
        p.step(t, STEP);
    }
    fsmc.terminate();
    p.terminate();
    rows
}

fn assert_equals_the_fmi2_loop(controller: Form, plant: Form, what: &str) {
    let reference = closed_loop(Form::Fmi2, Form::Fmi2);
    let rows = closed_loop(controller, plant);
    assert_eq!(rows.len(), 10_001);
    // The loop converges: |x| < 0.05 from 6 s on.
    let late = reference.iter().filter(|r| r[0] >= 6.0);
    assert!(late.clone().all(|r| r[1].abs() < 0.05 && r[2].abs() < 0.05));
    let mut worst = 0.0f64;
    for (a, b) in reference.iter().zip(&rows) {
        assert_eq!(a[0], b[0]);
        for c in 1..4 {
            worst = worst.max((a[c] - b[c]).abs());
        }
    }
    eprintln!("{what}: max |x, u (2.0 loop) - x, u| = {worst:e}");
    assert!(worst <= 1e-12, "{what}: {worst:e}");
}

#[test]
fn rust_fmi_hosts_fmi3_fmus_with_arrays_in_the_closed_loop() {
    assert_equals_the_fmi2_loop(Form::Arrays, Form::Arrays, "FSMC 3.0 + Plant 3.0, arrays");
}

#[test]
fn rust_fmi_hosts_fmi3_fmus_with_scalars_in_the_closed_loop() {
    assert_equals_the_fmi2_loop(
        Form::Scalars,
        Form::Scalars,
        "FSMC 3.0 + Plant 3.0, scalars",
    );
}

#[test]
fn rust_fmi_hosts_an_fmi3_controller_on_the_fmi2_plant() {
    assert_equals_the_fmi2_loop(Form::Arrays, Form::Fmi2, "FSMC 3.0 + Plant 2.0");
}
