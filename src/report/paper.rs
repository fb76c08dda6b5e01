//! The paper's claims as numbers: every law of the controller FMU against the plant FMU for the
//! paper's three disturbances and two communication steps, and a grid of initial conditions,
//! all through the project's master. Writes a markdown table of the metrics and SVG figures.
//!
//! The FMUs may be the user's own exports: the controller needs the `law` enumeration and the
//! outputs `u`, `omega`, `sigma_hat`, `d_hat` and inputs `x[i]`; the plant outputs `x[i]` and
//! `d` and takes the input `u`. The disturbance sweep sets the plant's `d_amplitude`,
//! `d_frequency` and `d_phase` (when the plant has them; otherwise its own disturbance is
//! used once), the grid sets `x0[1]` and `x0[2]`.

use super::auv::{AuvRequest, AuvResult, auv_cases, auv_figures, auv_markdown, run_auv};
use crate::control::Law;
use crate::master::{Fmu, Options, Participant, Trajectory, connect_by_name, run_jacobi};
use crate::metrics::{self, LoopMetrics, LoopSignals};
use crate::plot::{Panel, Segment, XyPanel, time_panels, xy_panels};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A matched disturbance `d = amplitude · sin(frequency · t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    /// For file names.
    pub key: &'static str,
    /// For tables and figures.
    pub label: &'static str,
    pub amplitude: f64,
    pub frequency: f64,
    pub phase: f64,
}

impl Disturbance {
    /// `max |Δp| = max |(CAB + λCB) d + CB ḋ|` for the paper's numbers (`CAB + λCB = 5`,
    /// `CB = 1`): the FSMC slides only while it is below `δ`.
    pub fn paper_perturbation_bound(&self) -> f64 {
        self.amplitude * (25.0 + self.frequency * self.frequency).sqrt()
    }
}

/// The paper's three cases.
pub const DISTURBANCES: [Disturbance; 3] = [
    Disturbance {
        key: "d0",
        label: "d = 0",
        amplitude: 0.0,
        frequency: 0.0,
        phase: 0.0,
    },
    Disturbance {
        key: "cos2t",
        label: "d = cos 2t",
        amplitude: 1.0,
        frequency: 2.0,
        phase: std::f64::consts::FRAC_PI_2,
    },
    Disturbance {
        key: "sin628t",
        label: "d = 0.9 sin 628t",
        amplitude: 0.9,
        frequency: 628.0,
        phase: 0.0,
    },
];

/// What `report` runs.
#[derive(Clone, Debug)]
pub struct ReportRequest {
    pub controller: PathBuf,
    pub plant: PathBuf,
    pub out_dir: PathBuf,
    /// Communication steps of the law comparison.
    pub steps: Vec<f64>,
    pub laws: Vec<Law>,
    pub stop: f64,
    /// `n` for an `n × n` grid of starts on `[−2, 2]²` (0: no grid).
    pub grid: usize,
    pub progress: bool,
    /// The AUV section (heading autopilot on the REMUS 100 plant); `None`: left out.
    pub auv: Option<AuvRequest>,
}

impl ReportRequest {
    /// The full report on the given FMUs, written to `out_dir`.
    pub fn full(controller: PathBuf, plant: PathBuf, out_dir: PathBuf) -> ReportRequest {
        ReportRequest {
            controller,
            plant,
            out_dir,
            steps: vec![1e-3, 1e-2],
            laws: Law::ALL.to_vec(),
            stop: 10.0,
            grid: 9,
            progress: true,
            auv: None,
        }
    }
}

/// One co-simulation of the report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Case {
    pub law: Law,
    /// `None`: the plant's own disturbance.
    pub disturbance: Option<Disturbance>,
    pub step: f64,
    pub x0: Option<(f64, f64)>,
}

/// The signals of one run the report keeps.
#[derive(Clone, Debug, Default)]
pub struct CaseSignals {
    pub time: Vec<f64>,
    pub states: Vec<Vec<f64>>,
    pub u: Vec<f64>,
    pub omega: Vec<f64>,
    pub sigma: Vec<f64>,
    pub d: Vec<f64>,
    pub d_hat: Vec<f64>,
}

impl CaseSignals {
    fn from_trajectory(run: &Trajectory) -> Result<CaseSignals, String> {
        let column = |name: &str| {
            run.column(name)
                .ok_or_else(|| format!("the run has no column {name}"))
        };
        let mut states = Vec::new();
        while let Some(x) = run.column(&format!("Plant.x[{}]", states.len() + 1)) {
            states.push(x);
        }
        if states.is_empty() {
            return Err("the plant has no outputs x[1], x[2], ...".into());
        }
        Ok(CaseSignals {
            time: run.time().to_vec(),
            states,
            u: column("Controller.u")?,
            omega: column("Controller.omega")?,
            sigma: column("Controller.sigma_hat")?,
            d: column("Plant.d")?,
            d_hat: column("Controller.d_hat")?,
        })
    }

    pub fn metrics(&self, law: Law) -> LoopMetrics {
        metrics::loop_metrics(&LoopSignals {
            time: &self.time,
            sigma: &self.sigma,
            states: self.states.iter().map(|s| s.as_slice()).collect(),
            u: &self.u,
            d: Some(&self.d),
            // The static laws have no estimator: their d_hat output is 0.
            d_hat: law.has_estimator().then_some(self.d_hat.as_slice()),
        })
    }
}

/// A case, its signals and its metrics.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub case: Case,
    pub signals: CaseSignals,
    pub metrics: LoopMetrics,
}

/// Runs one case: the controller (participant `Controller`) against the plant
/// (participant `Plant`), connected by name, from 0 to `stop`.
pub fn run_case(
    controller: &Path,
    plant: &Path,
    case: &Case,
    stop: f64,
) -> Result<Trajectory, String> {
    let controller_fmu = Fmu::load(controller).map_err(|e| e.to_string())?;
    let plant_fmu = Fmu::load(plant).map_err(|e| e.to_string())?;
    let mut plant_parameters = Vec::new();
    if let Some(d) = case.disturbance {
        plant_parameters.extend([
            ("d_amplitude".to_string(), d.amplitude),
            ("d_frequency".to_string(), d.frequency),
            ("d_phase".to_string(), d.phase),
        ]);
    }
    if let Some((a, b)) = case.x0 {
        plant_parameters.extend([("x0[1]".to_string(), a), ("x0[2]".to_string(), b)]);
    }
    let mut controller_parameters = vec![("law".into(), case.law.value() as f64)];
    // The implicit FSMC runs with its own surface and reaching gains (docs/implicit.md).
    if case.law == Law::ImplicitFsmc {
        let (lambda, gamma) = crate::control::implicit::BENCHMARK_SURFACE;
        controller_parameters.extend([("lambda".into(), lambda), ("gamma".into(), gamma)]);
    }
    // The case's step is the controller's sample period (the report compares sampled laws
    // at two sample periods), if the controller has a clock of its own.
    if controller_fmu
        .description()
        .variable("sample_period")
        .is_some()
    {
        controller_parameters.push(("sample_period".into(), case.step));
    }
    let participants = [
        Participant {
            name: "Controller".into(),
            fmu: &controller_fmu,
            parameters: controller_parameters,
        },
        Participant {
            name: "Plant".into(),
            fmu: &plant_fmu,
            parameters: plant_parameters,
        },
    ];
    let connections = connect_by_name(&participants);
    run_jacobi(
        &participants,
        &connections,
        Options::new(0.0, stop, case.step),
    )
    .map_err(|e| e.to_string())
}

/// Runs cases in parallel (rayon), with a progress bar if asked; results in input order.
pub fn run_cases(
    controller: &Path,
    plant: &Path,
    cases: &[Case],
    stop: f64,
    progress: bool,
) -> Result<Vec<CaseResult>, String> {
    let bar = if progress {
        let bar = ProgressBar::new(cases.len() as u64);
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} {elapsed}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        bar.set_message("co-simulating");
        bar
    } else {
        ProgressBar::hidden()
    };
    let results = cases
        .par_iter()
        .map(|case| {
            let run = run_case(controller, plant, case, stop)
                .map_err(|e| format!("{}: {e}", describe(case)))?;
            let signals = CaseSignals::from_trajectory(&run)?;
            let metrics = signals.metrics(case.law);
            bar.inc(1);
            Ok(CaseResult {
                case: *case,
                signals,
                metrics,
            })
        })
        .collect::<Result<Vec<_>, String>>();
    bar.finish_and_clear();
    results
}

fn describe(case: &Case) -> String {
    let mut s = format!(
        "law {}, {}, h = {} s",
        case.law,
        case.disturbance.map_or("plant's own d", |d| d.label),
        case.step
    );
    if let Some((a, b)) = case.x0 {
        let _ = write!(s, ", x0 = ({a}, {b})");
    }
    s
}

/// The `n × n` starts on `[−2, 2]²`, the origin left out.
pub fn grid_starts(n: usize) -> Vec<(f64, f64)> {
    let at = |i: usize| {
        if n <= 1 {
            0.0
        } else {
            -2.0 + 4.0 * i as f64 / (n - 1) as f64
        }
    };
    (0..n)
        .flat_map(|i| (0..n).map(move |j| (at(i), at(j))))
        .filter(|&(a, b)| !(a == 0.0 && b == 0.0))
        .collect()
}

/// Does the plant FMU take the disturbance parameters?
fn plant_has_disturbance_parameters(plant: &Path) -> Result<bool, String> {
    let fmu = Fmu::load(plant).map_err(|e| e.to_string())?;
    let d = fmu.description();
    Ok(["d_amplitude", "d_frequency", "d_phase"]
        .iter()
        .all(|n| d.variable(n).is_some()))
}

/// `C[1]`, `C[2]` of the controller (the surface in the phase plane), if it has them.
fn surface_row(controller: &Path) -> Option<(f64, f64)> {
    let fmu = Fmu::load(controller).ok()?;
    let d = fmu.description();
    let get = |n: &str| d.variable(n)?.start.as_ref()?.parse::<f64>().ok();
    Some((get("C[1]")?, get("C[2]")?))
}

/// All results and the files written.
pub struct Report {
    pub cases: Vec<CaseResult>,
    pub grid: Vec<CaseResult>,
    pub table: PathBuf,
    pub figures: Vec<PathBuf>,
    /// The AUV runs (empty without [`ReportRequest::auv`]) and their figures.
    pub auv: Vec<AuvResult>,
    pub auv_figures: Vec<PathBuf>,
}

impl Report {
    /// The case with this law, disturbance key and step.
    pub fn find(&self, law: Law, key: &str, step: f64) -> Option<&CaseResult> {
        self.cases.iter().find(|c| {
            c.case.law == law
                && c.case.step == step
                && c.case.disturbance.map_or("own", |d| d.key) == key
        })
    }
}

/// Runs the report and writes its table and figures under `request.out_dir`.
pub fn run_report(request: &ReportRequest) -> Result<Report, String> {
    std::fs::create_dir_all(&request.out_dir)
        .map_err(|e| format!("cannot create {}: {e}", request.out_dir.display()))?;
    let disturbances: Vec<Option<Disturbance>> =
        if plant_has_disturbance_parameters(&request.plant)? {
            DISTURBANCES.iter().copied().map(Some).collect()
        } else {
            vec![None]
        };
    let mut cases = Vec::new();
    for d in &disturbances {
        for &step in &request.steps {
            for &law in &request.laws {
                cases.push(Case {
                    law,
                    disturbance: *d,
                    step,
                    x0: None,
                });
            }
        }
    }
    let grid_disturbance = disturbances
        .iter()
        .copied()
        .find(|d| d.is_some_and(|d| d.key == "cos2t"))
        .unwrap_or(disturbances[0]);
    let grid_cases: Vec<Case> = grid_starts(request.grid)
        .into_iter()
        .map(|x0| Case {
            law: Law::Fsmc,
            disturbance: grid_disturbance,
            step: 1e-3,
            x0: Some(x0),
        })
        .collect();
    let n_cases = cases.len();
    let all: Vec<Case> = cases.into_iter().chain(grid_cases).collect();
    let mut results = run_cases(
        &request.controller,
        &request.plant,
        &all,
        request.stop,
        request.progress,
    )?;
    let grid = results.split_off(n_cases);
    let mut report = Report {
        cases: results,
        grid,
        table: request.out_dir.join("report.md"),
        figures: Vec::new(),
        auv: Vec::new(),
        auv_figures: Vec::new(),
    };
    report.figures = write_figures(&report, request)?;
    if let Some(auv) = &request.auv {
        report.auv = run_auv(auv, &auv_cases())?;
        report.auv_figures = auv_figures(&report.auv, auv, &request.out_dir)?;
    }
    let markdown = markdown(&report, request);
    crate::files::write_text(&report.table, &markdown)
        .map_err(|e| format!("cannot write {}: {e}", report.table.display()))?;
    Ok(report)
}

pub(super) fn time_or_dash(t: Option<f64>) -> String {
    t.map_or("never".into(), |t| format!("{t:.3}"))
}

pub(super) fn number_or_dash(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| {
        if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e4) {
            format!("{v:.3e}")
        } else {
            format!("{v:.4}")
        }
    })
}

/// The metrics table of the law comparison (markdown).
pub fn metrics_table(cases: &[CaseResult]) -> String {
    let mut s = String::from(
        "| d | law | h [s] | σ first sign change [s] | \\|x\\| < 0.05 from [s] | \\|x\\| < 0.01 from [s] | max \\|u\\| | max \\|x\\| last 1 s | TV(u)/s | HF RMS(u) > 20 Hz | max \\|Δu\\|/Ts | RMS(d − d̂) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in cases {
        let m = &c.metrics;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.case.disturbance.map_or("plant's own", |d| d.label),
            c.case.law,
            c.case.step,
            time_or_dash(m.reaching_time),
            time_or_dash(m.settle_005),
            time_or_dash(m.settle_001),
            number_or_dash(Some(m.max_abs_u)),
            number_or_dash(m.residual),
            number_or_dash(m.tv_per_second),
            number_or_dash(m.hf_rms),
            number_or_dash(m.max_rate),
            number_or_dash(m.estimation_rms),
        );
    }
    s
}

fn markdown(report: &Report, request: &ReportRequest) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# FSMC report\n\nController `{}`, plant `{}`, co-simulated with the project's master \
         (Jacobi, fixed step), 0 to {} s. Chattering metrics on {} s to {} s; high-frequency RMS \
         above {} Hz after a linear detrend and a Hann window. σ is the controller's sliding \
         variable: σ̂ for `fsmc`, s = Cx for the other laws (which have no estimator, hence no \
         RMS(d − d̂)).\n",
        request.controller.display(),
        request.plant.display(),
        request.stop,
        metrics::WINDOW.0,
        metrics::WINDOW.1,
        metrics::HF_CUTOFF
    );
    let _ = writeln!(s, "## All laws\n\n{}", metrics_table(&report.cases));
    // Chattering ratio per disturbance and step.
    let _ = writeln!(
        s,
        "## Chattering: TV(u)/s of each law over that of the FSMC\n\n| d | h [s] | smc | boundary_layer | super_twisting |\n|---|---|---|---|---|"
    );
    for fsmc in report.cases.iter().filter(|c| c.case.law == Law::Fsmc) {
        let key = fsmc.case.disturbance.map_or("own", |d| d.key);
        let ratio = |law| {
            let other = report.find(law, key, fsmc.case.step)?;
            Some(other.metrics.tv_per_second? / fsmc.metrics.tv_per_second?)
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            fsmc.case.disturbance.map_or("plant's own", |d| d.label),
            fsmc.case.step,
            number_or_dash(ratio(Law::Smc)),
            number_or_dash(ratio(Law::BoundaryLayer)),
            number_or_dash(ratio(Law::SuperTwisting)),
        );
    }
    if !report.grid.is_empty() {
        let reached = report
            .grid
            .iter()
            .filter(|c| c.metrics.settle_005.is_some())
            .count();
        let worst = |f: fn(&LoopMetrics) -> Option<f64>| {
            report
                .grid
                .iter()
                .map(|c| f(&c.metrics).unwrap_or(f64::INFINITY))
                .fold(0.0, f64::max)
        };
        let _ = writeln!(
            s,
            "\n## Grid of initial conditions\n\n{} starts on [−2, 2]² (origin left out), law \
             fsmc, {}, h = 1 ms: {} of {} reach and keep |x| < 0.05; latest |x| < 0.05 at {:.3} s, \
             latest |x| < 0.01 at {:.3} s, latest σ̂ sign change at {:.3} s, largest max |u| {:.3}.\n",
            report.grid.len(),
            report.grid[0]
                .case
                .disturbance
                .map_or("plant's own d", |d| d.label),
            reached,
            report.grid.len(),
            worst(|m| m.settle_005),
            worst(|m| m.settle_001),
            worst(|m| m.reaching_time),
            report
                .grid
                .iter()
                .map(|c| c.metrics.max_abs_u)
                .fold(0.0, f64::max),
        );
    }
    let _ = writeln!(s, "## Figures\n");
    for f in &report.figures {
        let name = f.file_name().unwrap_or_default().to_string_lossy();
        let _ = writeln!(s, "![{name}]({name})\n");
    }
    if let Some(auv) = &request.auv {
        s.push_str(&auv_markdown(&report.auv, auv, &report.auv_figures));
    }
    s
}

fn write_figures(report: &Report, request: &ReportRequest) -> Result<Vec<PathBuf>, String> {
    let dir = &request.out_dir;
    let mut figures = Vec::new();
    let fine = request.steps.iter().copied().fold(f64::INFINITY, f64::min);
    let surface = surface_row(&request.controller);
    let surface_line = |lo: f64, hi: f64| -> Vec<Segment> {
        match surface {
            Some((c1, c2)) if c2 != 0.0 => vec![(
                "z = C x = 0".into(),
                (lo, -c1 * lo / c2),
                (hi, -c1 * hi / c2),
            )],
            _ => Vec::new(),
        }
    };
    let fsmc_cases: Vec<&CaseResult> = report
        .cases
        .iter()
        .filter(|c| c.case.law == Law::Fsmc && c.case.step == fine)
        .collect();
    // Phase plane of the FSMC for each disturbance.
    if fsmc_cases.iter().all(|c| c.signals.states.len() >= 2) && !fsmc_cases.is_empty() {
        let path = dir.join("phase_plane.svg");
        let panels: Vec<XyPanel> = fsmc_cases
            .iter()
            .map(|c| XyPanel {
                title: c.case.disturbance.map_or("plant's own d", |d| d.label),
                x_label: "x[1]",
                y_label: "x[2]",
                curves: vec![(
                    "fsmc".into(),
                    c.signals.states[0].as_slice(),
                    c.signals.states[1].as_slice(),
                )],
                lines: surface_line(-1.0, 1.5),
                stride: 1,
            })
            .collect();
        xy_panels(
            &path,
            &format!("FSMC phase plane, h = {fine} s"),
            &panels,
            3,
        )?;
        figures.push(path);
    }
    // Time histories of the FSMC for each disturbance.
    for c in &fsmc_cases {
        let key = c.case.disturbance.map_or("own", |d| d.key);
        let label = c.case.disturbance.map_or("plant's own d", |d| d.label);
        let path = dir.join(format!("fsmc_{key}.svg"));
        let s = &c.signals;
        let error: Vec<f64> = s.d.iter().zip(&s.d_hat).map(|(a, b)| a - b).collect();
        let mut states: Vec<(&str, &[f64])> = Vec::new();
        let names = ["x[1]", "x[2]", "x[3]", "x[4]"];
        for (name, x) in names.iter().zip(&s.states) {
            states.push((name, x));
        }
        let (z0, z1) = (5.0, 5.2);
        let panels = vec![
            Panel::new("plant state", states),
            Panel::new("control u", vec![("u", &s.u)]),
            Panel::new("control u", vec![("u", &s.u)]).zoom(z0, z1),
            Panel::new("switching signal omega = du/dt", vec![("omega", &s.omega)]),
            Panel::new("switching signal omega", vec![("omega", &s.omega)]).zoom(z0, z1),
            Panel::new(
                "estimated sliding variable (log scale)",
                vec![("sigma_hat", &s.sigma)],
            )
            .log_abs(),
            Panel::new(
                "disturbance estimate error",
                vec![("d", &s.d), ("d - d_hat", &error)],
            ),
        ];
        time_panels(
            &path,
            &format!("FSMC, {label}, h = {} s", c.case.step),
            &s.time,
            &panels,
        )?;
        figures.push(path);
    }
    // The four laws' u side by side, per step, for d = cos 2t (or the first disturbance).
    let key = report
        .cases
        .iter()
        .find_map(|c| c.case.disturbance.filter(|d| d.key == "cos2t"))
        .map_or_else(
            || {
                report
                    .cases
                    .first()
                    .and_then(|c| c.case.disturbance)
                    .map_or("own", |d| d.key)
            },
            |d| d.key,
        );
    for &step in &request.steps {
        let laws: Vec<&CaseResult> = request
            .laws
            .iter()
            .filter_map(|&law| report.find(law, key, step))
            .collect();
        if laws.is_empty() {
            continue;
        }
        let path = dir.join(format!("laws_u_{}ms.svg", (step * 1e3).round()));
        let titles: Vec<String> = laws
            .iter()
            .map(|c| format!("u, law {}", c.case.law))
            .collect();
        let mut panels = Vec::new();
        for (c, title) in laws.iter().zip(&titles) {
            panels.push(Panel::new(title, vec![("u", c.signals.u.as_slice())]));
            panels.push(Panel::new(title, vec![("u", c.signals.u.as_slice())]).zoom(5.0, 5.2));
        }
        let time = &laws[0].signals.time;
        time_panels(
            &path,
            &format!(
                "the four laws' u, {}, h = {step} s",
                laws[0]
                    .case
                    .disturbance
                    .map_or("plant's own d", |d| d.label)
            ),
            time,
            &panels,
        )?;
        figures.push(path);
        // And their phase planes.
        if laws.iter().all(|c| c.signals.states.len() >= 2) {
            let path = dir.join(format!("laws_phase_{}ms.svg", (step * 1e3).round()));
            let panel = XyPanel {
                title: "x[2] over x[1]",
                x_label: "x[1]",
                y_label: "x[2]",
                curves: laws
                    .iter()
                    .map(|c| {
                        (
                            c.case.law.name().to_string(),
                            c.signals.states[0].as_slice(),
                            c.signals.states[1].as_slice(),
                        )
                    })
                    .collect(),
                lines: surface_line(-1.0, 1.5),
                stride: 1,
            };
            xy_panels(&path, &format!("the four laws, h = {step} s"), &[panel], 1)?;
            figures.push(path);
        }
    }
    // The grid's phase portraits.
    if !report.grid.is_empty() && report.grid.iter().all(|c| c.signals.states.len() >= 2) {
        let path = dir.join("grid_phase.svg");
        let panel = XyPanel {
            title: "FSMC from every start of the grid",
            x_label: "x[1]",
            y_label: "x[2]",
            curves: report
                .grid
                .iter()
                .map(|c| {
                    (
                        String::new(),
                        c.signals.states[0].as_slice(),
                        c.signals.states[1].as_slice(),
                    )
                })
                .collect(),
            lines: surface_line(-2.5, 2.5),
            stride: 10,
        };
        xy_panels(
            &path,
            &format!(
                "{} starts on [-2, 2]^2, {}, h = 1 ms",
                report.grid.len(),
                report.grid[0]
                    .case
                    .disturbance
                    .map_or("plant's own d", |d| d.label)
            ),
            &[panel],
            1,
        )?;
        figures.push(path);
    }
    Ok(figures)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_has_80_starts_without_the_origin() {
        let g = grid_starts(9);
        assert_eq!(g.len(), 80);
        assert!(g.contains(&(-2.0, 2.0)) && g.contains(&(0.5, -1.5)));
        assert!(!g.contains(&(0.0, 0.0)));
    }

    #[test]
    fn perturbation_bounds_of_the_paper() {
        let b: Vec<f64> = DISTURBANCES
            .iter()
            .map(|d| d.paper_perturbation_bound())
            .collect();
        assert_eq!(b[0], 0.0);
        assert!((b[1] - 29f64.sqrt()).abs() < 1e-12); // 5.39 < δ
        assert!(b[2] > 565.0 && b[2] < 566.0); // > δ = 16.08
    }
}
