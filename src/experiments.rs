//! The runs the command line offers, as library calls: a closed loop of FMU files, and the
//! paper's example end to end (export, co-simulate, measure, plot).

use crate::export::{Exported, export_shipped};
use crate::master::{
    ExtractionLimits, LoadOptions, LogLevel, LogOutput, NonFinite, System, Trajectory,
};
use crate::metrics;
use crate::models::DesignFile;
use crate::plot::{Panel, time_panels};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// What a user asks of `cosim`.
pub struct CosimRequest {
    /// FMU files, or one SSP file (`.ssp`: its components, connections, parameter values and
    /// DefaultExperiment).
    pub fmus: Vec<PathBuf>,
    /// `None`: the first FMU's DefaultExperiment, else 0.
    pub start: Option<f64>,
    /// `None`: the first FMU's DefaultExperiment, else 10 s.
    pub stop: Option<f64>,
    /// `None`: the first FMU's DefaultExperiment, else 1 ms.
    pub step: Option<f64>,
    /// `Name.var=Name.var`; empty: outputs to inputs of the same name.
    pub connections: Vec<String>,
    /// `Name.var=value`: a number, or the name of an item for an Enumeration variable.
    pub parameters: Vec<String>,
    pub progress: bool,
    /// NaN and infinite outputs: an error (default) or let through with a warning.
    pub non_finite: NonFinite,
    /// fmi2Warning from an FMI function fails the run (default: reported, the run goes on).
    pub warnings_are_errors: bool,
    /// Which log messages are written (default: warnings and errors).
    pub log_level: LogLevel,
    /// Where they go (default: stderr).
    pub log_file: Option<PathBuf>,
    /// How much an FMU may unpack to.
    pub limits: ExtractionLimits,
    /// Set by a signal handler: the run stops before its next step, keeping its rows.
    pub cancel: Option<Arc<AtomicBool>>,
    /// `Participant.variable`s to record; `None`: every Real, Integer, Enumeration and
    /// Boolean output.
    pub record: Option<Vec<String>>,
    /// Record every this many seconds (a multiple of the step); `None`: every step.
    pub output_interval: Option<f64>,
}

impl CosimRequest {
    /// A run of `fmus` with every default (the DefaultExperiment, connections by name).
    pub fn new(fmus: Vec<PathBuf>) -> CosimRequest {
        CosimRequest {
            fmus,
            start: None,
            stop: None,
            step: None,
            connections: Vec::new(),
            parameters: Vec::new(),
            progress: false,
            non_finite: NonFinite::Error,
            warnings_are_errors: false,
            log_level: LogLevel::Warning,
            log_file: None,
            limits: ExtractionLimits::default(),
            cancel: None,
            record: None,
            output_interval: None,
        }
    }
}

/// A `cosim` that failed: why, and the rows it computed before (none if it failed before the
/// first communication point).
#[derive(Debug)]
pub struct CosimFailure {
    pub message: String,
    pub partial: Option<Trajectory>,
    /// Every communication point was computed (the failure came at fmi2Terminate).
    pub completed: bool,
}

impl std::fmt::Display for CosimFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl From<String> for CosimFailure {
    fn from(message: String) -> CosimFailure {
        CosimFailure {
            message,
            partial: None,
            completed: false,
        }
    }
}

impl From<CosimFailure> for String {
    fn from(failure: CosimFailure) -> String {
        failure.message
    }
}

/// Whether this file is an SSP (by its extension, as SSP tools tell them apart).
pub fn is_ssp(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp"))
}

/// Loads the system of a request: one SSP file, or FMU files wired by `connections` (by
/// name without any), with the `parameters` set on top.
pub fn load_system(request: &CosimRequest) -> Result<System, String> {
    let load = LoadOptions {
        limits: request.limits,
    };
    let mut system = match request.fmus.as_slice() {
        [] => return Err("no FMU given".to_string()),
        [ssp] if is_ssp(ssp) => System::from_ssp(ssp, &load).map_err(|e| e.to_string())?,
        files => {
            if let Some(ssp) = files.iter().find(|f| is_ssp(f)) {
                return Err(format!(
                    "{}: an SSP file is a whole system and is given alone, not with other files",
                    ssp.display()
                ));
            }
            System::from_fmus(files, &load).map_err(|e| e.to_string())?
        }
    };
    if !request.connections.is_empty() {
        system
            .connect(&request.connections)
            .map_err(|e| e.to_string())?;
    }
    for spec in &request.parameters {
        let (target, value) = spec
            .split_once('=')
            .ok_or_else(|| format!("--param {spec}: expected Name.variable=value"))?;
        let (who, variable) = target
            .split_once('.')
            .ok_or_else(|| format!("--param {spec}: expected Name.variable=value"))?;
        if !system.names().iter().any(|n| n == who) {
            return Err(format!("--param {spec}: no participant named {who}"));
        }
        system
            .set_parameter(who, variable, value)
            .map_err(|e| format!("--param {spec}: {e}"))?;
    }
    Ok(system)
}

/// Loads the FMUs (or the SSP), wires them and runs the Jacobi loop.
pub fn cosim(request: &CosimRequest) -> Result<Trajectory, CosimFailure> {
    let system = load_system(request)?;
    let progress = request.progress.then(|| {
        let bar = ProgressBar::new(1000);
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {percent}% {elapsed}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        bar.set_message("co-simulating");
        bar
    });
    let log = match &request.log_file {
        Some(path) => LogOutput::file(request.log_level, path)
            .map_err(|e| format!("--log-file {}: cannot create: {e}", path.display()))?,
        None => {
            let bar = progress.clone();
            LogOutput::new(
                request.log_level,
                Box::new(move |line| match &bar {
                    // Printed above the bar, which is drawn again below.
                    Some(bar) => bar.suspend(|| crate::errln!("{line}")),
                    None => crate::errln!("{line}"),
                }),
            )
        }
    };
    let callback = progress.clone().map(|bar| {
        Box::new(move |fraction: f64| {
            let position = (fraction * 1000.0) as u64;
            if position != bar.position() {
                bar.set_position(position);
            }
        }) as Box<dyn FnMut(f64)>
    });
    let mut options = system.options(request.start, request.stop, request.step);
    options.record = request.record.clone();
    options.output_interval = request.output_interval;
    options.progress = callback;
    options.non_finite = request.non_finite;
    options.warnings_are_errors = request.warnings_are_errors;
    options.log = Arc::new(log);
    options.cancel = request.cancel.clone();
    let result = system.run(options).map_err(|e| CosimFailure {
        message: e.error.to_string(),
        completed: e.completed,
        partial: (!e.partial.is_empty()).then_some(e.partial),
    });
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    result
}

/// Writes the CSV and, if asked, an SVG of every column beside it (each to a temporary name,
/// renamed into place when complete).
pub fn write_outputs(
    trajectory: &Trajectory,
    csv: &Path,
    plot: Option<&Path>,
) -> Result<(), String> {
    write_outputs_titled(trajectory, csv, plot, "co-simulation")
}

/// [`write_outputs`] with the figure's title.
pub fn write_outputs_titled(
    trajectory: &Trajectory,
    csv: &Path,
    plot: Option<&Path>,
    title: &str,
) -> Result<(), String> {
    if let Some(dir) = csv.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    trajectory
        .write_csv(csv)
        .map_err(|e| format!("cannot write {}: {e}", csv.display()))?;
    if let Some(svg) = plot {
        let columns: Vec<(String, Vec<f64>)> = trajectory
            .names()
            .iter()
            .map(|n| (n.clone(), trajectory.column(n).unwrap_or_default()))
            .collect();
        let panels: Vec<Panel> = columns
            .iter()
            .map(|(name, values)| Panel::new(name, vec![(name.as_str(), values.as_slice())]))
            .collect();
        time_panels(svg, title, trajectory.time(), &panels)?;
    }
    Ok(())
}

/// The numbers the main job prints.
#[derive(Debug, Clone)]
pub struct PaperSummary {
    pub reaching_time: Option<f64>,
    pub settle_001: Option<f64>,
    pub settle_005: Option<f64>,
    pub max_abs_u: f64,
    pub tv_per_second: Option<f64>,
    /// The switching gain `δ` of the exported FSMC design: in a sliding mode TV(u)/s is about
    /// `δ/|CB|` (docs/maths.md, "Sampled time").
    pub delta: f64,
    pub csv: PathBuf,
    pub svg: PathBuf,
    pub exported: Vec<Exported>,
    /// `ClosedLoop.ssp`, written with the FMUs.
    pub ssp: PathBuf,
}

/// The main job: export the shipped FMUs and ClosedLoop.ssp from `fmu/` (as `export` does), co-simulate the paper's example
/// (h = 1 ms, 10 s) with the project's master, measure, write CSV and SVG under `out_dir`.
pub fn paper_example(
    library: &Path,
    design_dir: &Path,
    fmu_dir: &Path,
    out_dir: &Path,
) -> Result<PaperSummary, String> {
    // Everything `export` writes, so that the FMUs and ClosedLoop.ssp in `fmu_dir` stay one
    // consistent set whichever command wrote them last.
    let shipped = export_shipped(library, design_dir, fmu_dir)?;
    let fsmc_design = design_dir.join("FSMC.toml");
    let design = DesignFile::load(&fsmc_design).map_err(|e| e.to_string())?;
    let delta = design
        .as_fsmc()
        .ok_or_else(|| format!("{}: kind: not an fsmc design", fsmc_design.display()))?
        .controller_design()
        .map_err(|(field, reason)| format!("{}: {field}: {reason}", fsmc_design.display()))?
        .gains()
        .delta;
    let pair = ["FSMC", "Plant"].map(|id| {
        shipped
            .fmus
            .iter()
            .find(|e| e.model_identifier == id)
            .map(|e| e.path.clone())
            .ok_or_else(|| format!("{id} is not among the shipped designs"))
    });
    let [fsmc, plant] = pair;
    let request = CosimRequest {
        start: Some(0.0),
        stop: Some(10.0),
        step: Some(1e-3),
        progress: true,
        ..CosimRequest::new(vec![fsmc?, plant?])
    };
    let run = cosim(&request)?;
    let column = |name: &str| {
        run.column(name)
            .ok_or_else(|| format!("the run has no column {name}"))
    };
    let (sigma, u, omega) = (
        column("FSMC.sigma_hat")?,
        column("FSMC.u")?,
        column("FSMC.omega")?,
    );
    let (x1, x2) = (column("Plant.x[1]")?, column("Plant.x[2]")?);
    let (d, d_hat) = (column("Plant.d")?, column("FSMC.d_hat")?);
    let t = run.time();
    let norm = metrics::norm_per_sample(&[&x1, &x2]);
    let csv = out_dir.join("paper_example.csv");
    let svg = out_dir.join("paper_example.svg");
    write_outputs(&run, &csv, None)?;
    let error: Vec<f64> = d.iter().zip(&d_hat).map(|(a, b)| a - b).collect();
    let surface: Vec<f64> = x1.iter().zip(&x2).map(|(a, b)| a + b).collect();
    time_panels(
        &svg,
        "FSMC on the paper's plant: x0 = (1, 1), d = cos 2t, h = 1 ms",
        t,
        &[
            Panel::new(
                "plant state",
                vec![("x[1]", &x1), ("x[2]", &x2), ("z = Cx", &surface)],
            ),
            Panel::new("control u (to the plant)", vec![("u", &u)]),
            Panel::new("switching signal omega = du/dt", vec![("omega", &omega)]),
            Panel::new("estimated sliding variable", vec![("sigma_hat", &sigma)]),
            Panel::new(
                "disturbance and estimate",
                vec![("d", &d), ("d_hat", &d_hat), ("d - d_hat", &error)],
            ),
        ],
    )?;
    Ok(PaperSummary {
        reaching_time: metrics::reaching_time(t, &sigma),
        settle_001: metrics::settling_time(t, &norm, 0.01),
        settle_005: metrics::settling_time(t, &norm, 0.05),
        max_abs_u: metrics::max_abs(&u),
        tv_per_second: metrics::total_variation_per_second(t, &u, 5.0, 10.0),
        delta,
        csv,
        svg,
        exported: shipped.fmus,
        ssp: shipped.ssp,
    })
}
