//! `fsmc design` end to end: identification through FMI against analytic linearisations, the
//! design file, the exported controller, the verification run in the project's master, and
//! the refusals. Plants: the project's RemusSteering.fmu and Plant.fmu (exported here), and
//! three FMUs the project does not ship, built here by another tool (pythonfmu, from
//! tests/plants/*.py, in the venv that tests/run.sh makes).
//!
//! pythonfmu's binary does not link libpython: loaded into a process that is not Python (the
//! `fsmc` master), it needs the venv's libpython preloaded and the venv's site-packages on
//! PYTHONPATH; [`Python::env`] computes both.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const FSMC: &str = env!("CARGO_BIN_EXE_fsmc");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn scratch(name: &str) -> PathBuf {
    let base = option_env!("CARGO_TARGET_TMPDIR").map_or_else(std::env::temp_dir, PathBuf::from);
    let dir = base.join(format!("design-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn fsmc(dir: &Path, args: &[&str], env: &[(String, String)]) -> Output {
    let mut command = Command::new(FSMC);
    command.current_dir(ROOT).args(args).env("TMPDIR", dir);
    for (k, v) in env {
        command.env(k, v);
    }
    command.output().unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The matrices and `C` of a design file.
struct DesignValues {
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    c: Vec<f64>,
}

fn read_design(path: &Path) -> DesignValues {
    let value: toml::Value = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let list = |v: &toml::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().unwrap())
            .collect()
    };
    DesignValues {
        a: value["plant"]["A"]
            .as_array()
            .unwrap()
            .iter()
            .map(list)
            .collect(),
        b: list(&value["plant"]["B"]),
        c: list(&value["controller"]["C"]),
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn assert_matrix_close(what: &str, got: &[Vec<f64>], expected: &[&[f64]], tolerance: f64) {
    for (i, (g, e)) in got.iter().zip(expected).enumerate() {
        let d = max_abs_diff(g, e);
        assert!(
            d <= tolerance,
            "{what} row {}: {g:?} vs {e:?} (difference {d:e} > {tolerance:e})",
            i + 1
        );
    }
}

/// A column of a CSV the command wrote.
fn csv_column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|s| s.trim_matches('"').to_string())
        .collect();
    let k = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("{}: no column {name} in {header:?}", path.display()));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

/// The largest |value| at t >= from.
fn max_after(time: &[f64], values: &[f64], from: f64) -> f64 {
    time.iter()
        .zip(values)
        .filter(|(t, _)| **t >= from)
        .fold(0.0, |m, (_, v)| m.max(v.abs()))
}

/// The test venv's Python (made by tests/run.sh with tests/python/requirements.txt).
struct Python {
    exe: PathBuf,
}

impl Python {
    fn venv() -> Python {
        let exe = Path::new(ROOT).join(".venv/bin/python");
        assert!(
            exe.is_file(),
            "{} is missing: tests/run.sh creates it (with pythonfmu from tests/python/requirements.txt)",
            exe.display()
        );
        Python { exe }
    }

    fn eval(&self, code: &str) -> String {
        let o = Command::new(&self.exe).args(["-c", code]).output().unwrap();
        assert!(o.status.success(), "{}", text(&o));
        String::from_utf8(o.stdout).unwrap().trim().to_string()
    }

    /// LD_PRELOAD (the shared libpython) and PYTHONPATH (the venv's site-packages).
    fn env(&self) -> Vec<(String, String)> {
        let lib = self.eval(
            "import os, sysconfig; print(os.path.join(sysconfig.get_config_var('LIBDIR'), sysconfig.get_config_var('INSTSONAME')))",
        );
        assert!(
            Path::new(&lib).is_file(),
            "{lib}: this Python has no shared libpython, which the pythonfmu plants need inside the Rust master (build Python with --enable-shared)"
        );
        let site = self.eval("import site; print(site.getsitepackages()[0])");
        vec![("LD_PRELOAD".into(), lib), ("PYTHONPATH".into(), site)]
    }

    /// Builds tests/plants/<source> into `dir` with pythonfmu; returns the FMU.
    fn build(&self, source: &str, dir: &Path, model: &str) -> PathBuf {
        let o = Command::new(&self.exe)
            .args(["-m", "pythonfmu", "build", "-f"])
            .arg(Path::new(ROOT).join("tests/plants").join(source))
            .arg("-d")
            .arg(dir)
            .args(["--handle-state", "--no-external-tool"])
            .output()
            .unwrap();
        assert!(o.status.success(), "pythonfmu build {source}: {}", text(&o));
        let fmu = dir.join(format!("{model}.fmu"));
        assert!(fmu.is_file(), "{} was not built", fmu.display());
        fmu
    }
}

/// One of the project's FMUs, exported from fmu/<name>.toml into `dir`.
fn shipped(dir: &Path, name: &str) -> PathBuf {
    let out = dir.join(format!("{name}.fmu"));
    let design = format!("fmu/{name}.toml");
    let o = fsmc(
        dir,
        &["export", "--design", &design, "-o", out.to_str().unwrap()],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    out
}

#[test]
fn paper_plant_as_matrices_gives_the_papers_surface() {
    let dir = scratch("paper-matrices");
    let out = dir.join("paper.toml");
    let o = fsmc(
        &dir,
        &[
            "design",
            "--A",
            "[[2, 0], [1, 0]]",
            "--B",
            "[1, 0]",
            "--zeros=-1",
            "--disturbance-bound",
            "1",
            "--disturbance-rate-bound",
            "2",
            "--sample-period",
            "0.001",
            "-o",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    let d = read_design(&out);
    assert!(max_abs_diff(&d.c, &[1.0, 1.0]) < 1e-14, "C = {:?}", d.c);
    // Every gain carries its reason; the file is an ordinary design file for `fsmc export`.
    let file = std::fs::read_to_string(&out).unwrap();
    for line in [
        "lambda = ",
        "gamma = ",
        "delta = ",
        "beta = ",
        "rho = ",
        "epsilon = ",
    ] {
        let k = file
            .find(line)
            .unwrap_or_else(|| panic!("no {line} in\n{file}"));
        let before = &file[..k];
        assert!(
            before.trim_end().lines().last().unwrap().starts_with('#'),
            "{line} has no comment above it"
        );
    }
    assert!(dir.join("paper.fmu").is_file());
    let again = dir.join("again.fmu");
    let o = fsmc(
        &dir,
        &[
            "export",
            "--design",
            out.to_str().unwrap(),
            "-o",
            again.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn remus_through_fmi_matches_the_analytic_linearisation_and_steers() {
    let dir = scratch("remus");
    let plant = shipped(&dir, "RemusSteering");
    let out = dir.join("remus.toml");
    let deg = std::f64::consts::PI / 180.0;
    let (limit, rate, psi0, band) = (30.0 * deg, 40.0 * deg, 20.0 * deg, 0.5 * deg);
    let o = fsmc(
        &dir,
        &[
            "design",
            "--plant",
            plant.to_str().unwrap(),
            "--input",
            "rudder",
            "--states",
            "x[1],x[2],x[3]",
            "--param",
            "psi0=0",
            "--state-start",
            "x[1]=v0,x[2]=r0,x[3]=psi0",
            "--step-param",
            &format!("psi0={psi0}"),
            &format!("--u-min={}", -limit),
            &format!("--u-max={limit}"),
            &format!("--u-rate-limit={rate}"),
            "--band",
            &format!("x[3]={band}"),
            "--settle-by",
            "20",
            "--duration",
            "30",
            "--sample-period",
            "0.01",
            "-o",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    // The second method, start values perturbed by +-h, agrees (and is written down).
    assert!(
        String::from_utf8_lossy(&o.stdout)
            .contains("cross-check by start-value perturbation: agrees"),
        "{}",
        text(&o)
    );
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("Cross-checked by re-initialising")
    );
    // The analytic linearisation at v = r = 0, rudder 0, U = 1.5 m/s (the [plant] of
    // fmu/FSMC_Heading.toml, derived from the equations of motion): eigenvalues +0.995270,
    // -2.273745, 0. Tolerances: the rudder's rate limiter makes the fit's error proportional
    // to the amplitude, found down to 5e-9 rad: A to 2e-3, B to 1e-5.
    let d = read_design(&out);
    assert_matrix_close(
        "A",
        &d.a,
        &[
            &[-0.781912423507731, -0.5887900184744687, 0.0],
            &[-4.502892074114036, -0.49656239323598134, 0.0],
            &[0.0, 1.0, 0.0],
        ],
        2e-3,
    );
    assert!(
        max_abs_diff(&d.b, &[0.28205636315841054, -1.595814071921281, 0.0]) < 1e-5,
        "B = {:?}",
        d.b
    );
    let a = nalgebra::DMatrix::from_fn(3, 3, |i, j| d.a[i][j]);
    let mut eig: Vec<f64> = a.complex_eigenvalues().iter().map(|z| z.re).collect();
    eig.sort_by(f64::total_cmp);
    assert!(
        max_abs_diff(&eig, &[-2.273745, 0.0, 0.995270]) < 1e-3,
        "eigenvalues {eig:?}"
    );
    // The shipped autopilot's test, from the CSV: 20 deg -> below 0.5 deg by 20 s, rudder
    // within 30 deg.
    let csv = dir.join("remus_calm.csv");
    let time = csv_column(&csv, "time");
    let psi = csv_column(&csv, "plant.x[3]");
    let u = csv_column(&csv, "controller.u");
    assert!((psi[0] - psi0).abs() < 1e-12);
    assert!(max_after(&time, &psi, 20.0) < band, "heading after 20 s");
    assert!(
        max_after(&time, &u, 0.0) <= limit + 1e-12,
        "rudder beyond 30 deg"
    );
    assert!(dir.join("remus_calm.svg").is_file());
}

#[test]
fn own_plant_fmu_gives_the_papers_surface_and_converges() {
    let dir = scratch("plant-fmu");
    let plant = shipped(&dir, "Plant");
    let out = dir.join("paper.toml");
    let o = fsmc(
        &dir,
        &[
            "design",
            "--plant",
            plant.to_str().unwrap(),
            "--input",
            "u",
            "--states",
            "x[1],x[2]",
            "--disturbance",
            "d_ext",
            "--param",
            "d_amplitude=0",
            "--param",
            "x0[1]=0",
            "--param",
            "x0[2]=0",
            "--step-param",
            "x0[1]=1",
            "--step-param",
            "x0[2]=1",
            "--zeros=-1",
            "--disturbance-bound",
            "1",
            "--disturbance-rate-bound",
            "2",
            "--sample-period",
            "0.001",
            "-o",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    let d = read_design(&out);
    // Identified to rounding (an LTI plant integrated by RK4 on 1 ms steps).
    assert_matrix_close("A", &d.a, &[&[2.0, 0.0], &[1.0, 0.0]], 1e-7);
    assert!(max_abs_diff(&d.c, &[1.0, 1.0]) < 1e-6, "C = {:?}", d.c);
    // The command prints the `fsmc cosim` run that repeats the calm run in the master's
    // co-simulation loop (run_jacobi): it gives the same numbers.
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("fsmc cosim "))
        .unwrap_or_else(|| panic!("no fsmc cosim command in\n{stdout}"));
    let words = shell_words(line.trim());
    let again = fsmc(
        &dir,
        &words[1..].iter().map(String::as_str).collect::<Vec<_>>(),
        &[],
    );
    assert!(again.status.success(), "{line}: {}", text(&again));
    let ours = dir.join("paper_calm.csv");
    let theirs = dir.join("paper_calm_cosim.csv");
    for (a, b) in [
        ("plant.x[1]", "Plant.x[1]"),
        ("plant.x[2]", "Plant.x[2]"),
        ("controller.u", "FSMC_paper.u"),
    ] {
        let (x, y) = (csv_column(&ours, a), csv_column(&theirs, b));
        assert_eq!(x.len(), y.len());
        assert!(
            max_abs_diff(&x, &y) <= 1e-12,
            "{a} differs from fsmc cosim's {b}"
        );
    }
    // As the paper's loop does (|x| < 0.05 from about 5 s): here under d = sin(2t), |x| small
    // at the end of the run.
    for run in ["calm", "disturbed"] {
        let csv = dir.join(format!("paper_{run}.csv"));
        let time = csv_column(&csv, "time");
        for s in ["plant.x[1]", "plant.x[2]"] {
            let x = csv_column(&csv, s);
            assert!(max_after(&time, &x, 8.0) < 0.02, "{run}: {s} after 8 s");
        }
    }
}

/// Splits a command line the way a POSIX shell does for plain and single-quoted words.
fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let (mut quoted, mut started) = (false, false);
    for c in line.chars() {
        match c {
            '\'' => {
                quoted = !quoted;
                started = true;
            }
            ' ' if !quoted => {
                if started {
                    words.push(std::mem::take(&mut word));
                    started = false;
                }
            }
            _ => {
                word.push(c);
                started = true;
            }
        }
    }
    if started {
        words.push(word);
    }
    words
}

struct ThirdParty {
    source: &'static str,
    model: &'static str,
    states: &'static str,
    a: &'static [&'static [f64]],
    b: &'static [f64],
    a_tolerance: f64,
    args: &'static [&'static str],
    /// The state that starts off the operating point, and its step.
    stepped: (&'static str, f64),
}

#[test]
fn third_party_plants_are_identified_designed_and_verified() {
    let python = Python::venv();
    let env = python.env();
    let dir = scratch("third-party");
    let plants = [
        ThirdParty {
            source: "mass_spring_damper.py",
            model: "MassSpringDamper",
            states: "x[1],x[2]",
            // m = 1, k = 4, c = 0.4.
            a: &[&[0.0, 1.0], &[-4.0, -0.4]],
            b: &[0.0, 1.0],
            a_tolerance: 1e-8,
            args: &[
                "--disturbance-bound",
                "1",
                "--disturbance-rate-bound",
                "2",
                "--u-min=-10",
                "--u-max=10",
                "--step-param",
                "x0[1]=0.5",
            ],
            stepped: ("plant.x[1]", 0.5),
        },
        ThirdParty {
            source: "dc_motor.py",
            model: "DcMotor",
            states: "x[1],x[2],x[3]",
            // J = 0.01, b = 0.1, K = 0.01, R = 1, L = 0.5.
            a: &[&[0.0, 1.0, 0.0], &[0.0, -10.0, 1.0], &[0.0, -0.02, -2.0]],
            b: &[0.0, 0.0, 2.0],
            a_tolerance: 1e-7,
            args: &[
                "--disturbance-bound",
                "0.5",
                "--disturbance-rate-bound",
                "5",
                "--u-min=-48",
                "--u-max=48",
                "--step-param",
                "x0[1]=1",
            ],
            stepped: ("plant.x[1]", 1.0),
        },
        ThirdParty {
            source: "cart_pole.py",
            model: "CartPole",
            states: "x[1],x[2],x[3],x[4]",
            // Upright, M = 1, m = 0.1, l = 0.5, g = 9.81 (the FMU is the non-linear model):
            // open-loop eigenvalues 0, 0, +-4.6456.
            a: &[
                &[0.0, 1.0, 0.0, 0.0],
                &[0.0, 0.0, -0.981, 0.0],
                &[0.0, 0.0, 0.0, 1.0],
                &[0.0, 0.0, 21.582, 0.0],
            ],
            b: &[0.0, 1.0, 0.0, -2.0],
            // The non-linear terms are of second order in the amplitude.
            a_tolerance: 1e-4,
            args: &[
                "--disturbance-bound",
                "0.5",
                "--disturbance-rate-bound",
                "2.5",
                "--u-min=-20",
                "--u-max=20",
                "--step-param",
                "x0[3]=0.1",
            ],
            stepped: ("plant.x[3]", 0.1),
        },
    ];
    for p in &plants {
        let fmu = python.build(p.source, &dir, p.model);
        // Not beside the plant: the controller FMU would be named as the plant FMU.
        let out = dir.join(format!("designs/{}.toml", p.model));
        let mut args = vec![
            "design",
            "--plant",
            fmu.to_str().unwrap(),
            "--input",
            "u",
            "--states",
            p.states,
            "--disturbance",
            "d",
            "--sample-period",
            "0.001",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(p.args);
        let o = fsmc(&dir, &args, &env);
        assert!(o.status.success(), "{}: {}", p.model, text(&o));
        let d = read_design(&out);
        assert_matrix_close(&format!("{} A", p.model), &d.a, p.a, p.a_tolerance);
        assert!(max_abs_diff(&d.b, p.b) < 1e-8, "{} B = {:?}", p.model, d.b);
        // Independently of the command's own verdict: every state back within 2 % of the step
        // by the end of each run (the calm one and the one under the bounding disturbance),
        // and u within the actuator limits.
        for run in ["calm", "disturbed"] {
            let csv = dir.join(format!("designs/{}_{run}.csv", p.model));
            let time = csv_column(&csv, "time");
            let end = *time.last().unwrap();
            let first = csv_column(&csv, p.stepped.0)[0];
            assert!(
                (first - p.stepped.1).abs() < 1e-12,
                "{} {run}: start {first}",
                p.model
            );
            for i in 1..=p.a.len() {
                let x = csv_column(&csv, &format!("plant.x[{i}]"));
                let last = max_after(&time, &x, 0.8 * end);
                assert!(
                    last < 0.02 * p.stepped.1,
                    "{} {run}: x[{i}] = {last:e} over the last 20 % of the run",
                    p.model
                );
            }
            let u = csv_column(&csv, "controller.u");
            let limit: f64 = p.args[5].trim_start_matches("--u-max=").parse().unwrap();
            assert!(
                max_after(&time, &u, 0.0) <= limit,
                "{} {run}: u beyond its limit",
                p.model
            );
        }
    }
    // Beyond what the linear design and a 20 N actuator can catch: the cart-pole from 0.5 rad
    // saturates and falls; the verification says so and exits with status 1.
    let fmu = dir.join("CartPole.fmu");
    let out = dir.join("designs/fall.toml");
    let o = fsmc(
        &dir,
        &[
            "design",
            "--plant",
            fmu.to_str().unwrap(),
            "--input",
            "u",
            "--states",
            "x[1],x[2],x[3],x[4]",
            "--u-min=-20",
            "--u-max=20",
            "--step-param",
            "x0[3]=0.5",
            "--sample-period",
            "0.001",
            "-o",
            out.to_str().unwrap(),
        ],
        &env,
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    for words in [
        "does not meet the specification",
        "calm run: not settled (|x[1] - 0| <=",
        "u is at an actuator limit in 100 % of the samples",
    ] {
        assert!(stderr.contains(words), "no '{words}' in\n{stderr}");
    }
    assert!(out.is_file() && dir.join("designs/fall_calm.csv").is_file());
}

/// Runs `fsmc design` expecting refusal (exit status 2) with every one of `words`.
fn refused(dir: &Path, args: &[&str], env: &[(String, String)], words: &[&str]) {
    let o = fsmc(dir, args, env);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
    for w in words {
        assert!(stderr.contains(w), "{args:?}: no '{w}' in\n{stderr}");
    }
}

#[test]
fn bad_inputs_are_refused_with_their_reason() {
    let python = Python::venv();
    let env = python.env();
    let dir = scratch("bad");
    let out = dir.join("out.toml");
    let o = out.to_str().unwrap();
    let msd = python.build("mass_spring_damper.py", &dir, "MassSpringDamper");
    let msd = msd.to_str().unwrap();
    let no_outputs = python.build("bad/no_outputs.py", &dir, "NoOutputs");
    refused(
        &dir,
        &[
            "design",
            "--plant",
            no_outputs.to_str().unwrap(),
            "--input",
            "u",
            "--states",
            "x",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &env,
        &[
            "NoOutputs.fmu",
            "has no Real outputs",
            "full state as outputs",
        ],
    );
    refused(
        &dir,
        &[
            "design",
            "--plant",
            msd,
            "--input",
            "force",
            "--states",
            "x[1],x[2]",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &env,
        &[
            "--input: 'force' is not a variable of the FMU",
            "Real inputs are: u, d",
        ],
    );
    refused(
        &dir,
        &[
            "design",
            "--plant",
            msd,
            "--input",
            "u",
            "--states",
            "x[1],k",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &env,
        &["--states: 'k'", "not a Real output"],
    );
    // Dry friction: not linear at any amplitude.
    refused(
        &dir,
        &[
            "design",
            "--plant",
            msd,
            "--input",
            "u",
            "--states",
            "x[1],x[2]",
            "--param",
            "coulomb=0.5",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &env,
        &[
            "MassSpringDamper.fmu",
            "identification",
            "not linear in the input at any amplitude",
        ],
    );
    // Start parameters that do not set the states they are named for.
    refused(
        &dir,
        &[
            "design",
            "--plant",
            msd,
            "--input",
            "u",
            "--states",
            "x[1],x[2]",
            "--state-start",
            "x[1]=x0[2],x[2]=x0[1]",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &env,
        &[
            "MassSpringDamper.fmu: --state-start",
            "check that each named parameter sets the start value of its state",
        ],
    );
    // The project's own plant with its built-in disturbance d = cos 2t left on.
    let own = shipped(&dir, "Plant");
    refused(
        &dir,
        &[
            "design",
            "--plant",
            own.to_str().unwrap(),
            "--input",
            "u",
            "--states",
            "x[1],x[2]",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &[],
        &[
            "Plant.fmu",
            "not linear in the input",
            "built-in disturbance",
        ],
    );
    // A verification run too long to record, and a band for a state that is not one: refused
    // before anything is written.
    let own = own.to_str().unwrap();
    refused(
        &dir,
        &[
            "design",
            "--plant",
            own,
            "--input",
            "u",
            "--states",
            "x[1],x[2]",
            "--param",
            "d_amplitude=0",
            "--duration",
            "1e9",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &[],
        &[
            "--duration/--settle-by",
            "would take 1e12 samples, more than 1e7",
        ],
    );
    refused(
        &dir,
        &[
            "design",
            "--plant",
            own,
            "--input",
            "u",
            "--states",
            "x[1],x[2]",
            "--param",
            "d_amplitude=0",
            "--band",
            "y=0.1",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &[],
        &["--band y=0.1: 'y' is not one of --states (x[1], x[2])"],
    );
    let hidden = python.build("bad/position_only.py", &dir, "PositionOnly");
    refused(
        &dir,
        &[
            "design",
            "--plant",
            hidden.to_str().unwrap(),
            "--input",
            "u",
            "--states",
            "y",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &env,
        &[
            "identification",
            "do not predict the next state",
            "not among --states",
        ],
    );
    let tanks = python.build("bad/two_tanks_uncontrollable.py", &dir, "TwoTanks");
    refused(
        &dir,
        &[
            "design",
            "--plant",
            tanks.to_str().unwrap(),
            "--input",
            "u",
            "--states",
            "x[1],x[2]",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &env,
        &["TwoTanks.fmu", "'x[2]' did not move", "not controllable"],
    );
    refused(
        &dir,
        &[
            "design",
            "--A",
            "[[-1, 0], [0, -0.5]]",
            "--B",
            "[1, 0]",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &[],
        &["not controllable", "dimension 1 < n = 2"],
    );
    refused(
        &dir,
        &[
            "design",
            "--A",
            "[[2, 0], [1, 0]]",
            "--B",
            "[1, 0]",
            "--zeros",
            "0.5",
            "--sample-period",
            "0.001",
            "-o",
            o,
        ],
        &[],
        &["--zeros", "0.5 not in the open left half plane"],
    );
    refused(
        &dir,
        &[
            "design",
            "--A",
            "[[2, 0], [1, 0]]",
            "--B",
            "[1, 0]",
            "--zeros=-1",
            "--disturbance-bound",
            "1",
            "--disturbance-rate-bound",
            "100",
            "--sample-period",
            "0.01",
            "-o",
            o,
        ],
        &[],
        &[
            "--sample-period",
            "too long for the estimator",
            "use Ts <= 0.0005 s",
        ],
    );
    assert!(!out.exists(), "a refused design wrote {o}");
}

#[test]
fn design_never_overwrites_its_inputs() {
    let dir = scratch("overwrite");
    let plant = shipped(&dir, "Plant");
    let before = std::fs::read(&plant).unwrap();
    let p = plant.to_str().unwrap();
    for (flag, target) in [("-o", p.to_string()), ("--fmu", p.to_string())] {
        let mut args = vec![
            "design",
            "--plant",
            p,
            "--input",
            "u",
            "--states",
            "x[1],x[2]",
            "--sample-period",
            "0.001",
        ];
        let design = dir.join("d.toml");
        if flag == "--fmu" {
            args.extend(["-o", design.to_str().unwrap()]);
        }
        args.extend([flag, target.as_str()]);
        refused(&dir, &args, &[], &["refusing to overwrite an input"]);
    }
    assert_eq!(std::fs::read(&plant).unwrap(), before);
}
